"""The GPS L1 C/A software receiver, stage by stage: acquisition (``acquisition``), FLL/PLL/DLL tracking
with reacquisition (``tracking``), navigation-message synchronization and decoding (``navigation``),
observables at common receive times (``observables``), reference-assisted block processing of a rover
stream (``block_processing``: replica, correlation, block estimates and the window loop over two streams),
the reference-rover receiver's own logic (``reference_rover``: stream checks, replicas, the rover
observation table), and figures (``*_plot``). Runs that string the stages together are in
``indoorgnss.runs``; the receiver does not import positioning."""
