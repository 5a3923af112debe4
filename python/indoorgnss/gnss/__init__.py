"""GPS models: time (``time``), frames (``frames``), the Earth model (``earth``: radii of curvature,
normal gravity, Earth and transport rates), attitude (``attitude``: R_b^l and roll, pitch, yaw), broadcast
ephemeris records and selection (``ephemeris``), satellite orbits and clocks (``orbits``), ionosphere and
troposphere (``atmosphere``), the LNAV message decoded and encoded (``lnav``, ``lnav_encode``,
``lnav_parity``) and the physical constants they share (``constants``). Pure Python and numpy; per-epoch
work."""
