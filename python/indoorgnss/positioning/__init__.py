"""Positioning from GPS observations: the thesis' weighting models (``weighting``), weighted least
squares for position, velocity and clock (``wls``), epoch-by-epoch solutions over an observation table
(``epochs``) and evaluation against a reference trajectory (``evaluate``)."""
