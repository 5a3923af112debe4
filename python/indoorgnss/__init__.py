"""indoorgnss: GNSS/INS navigation where GPS signals are weak.

Stages of the data flow live in sub-packages: ``gnss`` (time, frames, Earth model, attitude, orbits, LNAV,
constants), ``io`` (file formats), ``receiver`` (acquisition, tracking, navigation, observables, block
processing), ``sim`` (the two-antenna IF simulator), ``positioning`` (least squares, evaluation) and
``analysis`` (statistics and theory); ``config`` reads and writes every stage's configuration record as
TOML. ``runs`` strings the stages together, one function per arrow of the data flow, and ``cli`` is the
command line over the runs. The per-sample work runs in the Rust extension ``indoorgnss._core``.
"""

__version__ = "0.1.0"
