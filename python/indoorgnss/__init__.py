"""indoorgnss: GNSS/INS navigation where GPS signals are weak.

Stages of the data flow live in sub-packages: ``io`` (file formats), ``receiver`` (acquisition and
tracking), ``sim`` (signal synthesis), ``gnss`` (time, frames, orbits), ``positioning`` (least squares),
``analysis`` (statistics and theory). The per-sample work runs in the Rust extension ``indoorgnss._core``.
"""

__version__ = "0.1.0"
