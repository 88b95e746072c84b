"""Fixtures of the dem_global_planner tests (helpers live in dem_testlib.py)."""
from pathlib import Path

import pytest

from dem_testlib import REAL_DEM


@pytest.fixture
def real_dem_dir() -> Path:
    if not REAL_DEM.is_dir():
        pytest.skip(f"real DEM tiles not available: {REAL_DEM} is absent (see shared/data/README.md)")
    return REAL_DEM
