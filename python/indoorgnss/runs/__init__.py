"""Runs: one function per arrow of the data flow, each returning a run record that writes its outputs.

``receiver.run_receiver`` (IF samples to observations and positions: acquisition, tracking, navigation
message, observables, least squares) and ``reference_rover.run_reference_rover`` (a reference and a rover
stream on one clock to rover observations: the standard receiver on the reference, block processing of the
rover). The CLI and experiments call these, never the stages directly; a run may import every stage.
"""
