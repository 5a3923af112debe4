"""The GPS L1 C/A software receiver: acquisition (and, to come, tracking, navigation, observables)."""
