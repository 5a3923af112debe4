"""Test oracles: independent reference implementations that the tests (and the benchmarks, as baselines)
check the product against. They are not part of the package: the tests import them as ``oracles`` (the
tests folder is on the path under pytest), the benchmarks by adding the tests folder to the path."""
