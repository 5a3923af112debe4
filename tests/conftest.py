"""Shared fixtures: where the real recordings of ../shared/data are, and a simulated open-sky recording."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("INDOORGNSS_SHARED_DATA", PROJECT_ROOT.parent / "shared" / "data"))


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The folder of real recordings; skips the test where it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data folder {SHARED_DATA} is absent (set INDOORGNSS_SHARED_DATA)")
    return SHARED_DATA


def shared_file(shared_data: Path, relative: str) -> Path:
    """One file below the real data folder; skips the test where it is absent."""
    path = shared_data / relative
    if not path.exists():
        pytest.skip(f"real data file {path} is absent")
    return path


@pytest.fixture(scope="session")
def simulated(tmp_path_factory):
    """14 s of the open-sky preset (reference and rover 5 m apart, both outdoors): one complete subframe
    after bit synchronization (t = 6 to 12 s). (scenario, SimulationResult); shared by the receiver tests."""
    from indoorgnss.sim.presets import preset
    from indoorgnss.sim.scenario import with_overrides
    from indoorgnss.sim.simulate import simulate

    out = tmp_path_factory.mktemp("open_sky")
    scenario = with_overrides(preset("open-sky-static"), duration_s=14.0)
    return scenario, simulate(scenario, out)
