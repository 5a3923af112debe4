"""Positioning from GPS observations: the thesis' weighting models (``weighting``), weighted least
squares for position, velocity and clock (``wls``) and evaluation against a reference (``evaluate``)."""
