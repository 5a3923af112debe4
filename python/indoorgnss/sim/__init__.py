"""Signal synthesis: test signals now; the two-antenna indoor simulator grows here."""
