"""Statistics and theory over the stages' results: acquisition detection and false-alarm probabilities in
closed form (``detection_theory``) and by Monte Carlo through the receiver's search
(``detection_monte_carlo``)."""
