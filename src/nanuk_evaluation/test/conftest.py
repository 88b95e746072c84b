"""Fixtures of nanuk_evaluation's tests: a real cost-map bundle made by preprocess_dem from an SRTM tile of
../shared/data/dem (the tests that need it skip with a message when the folder is absent)."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
WARSAW_TILE = ROOT.parent / "shared" / "data" / "dem" / "N52E021.hgt"


@pytest.fixture(scope="session")
def warsaw_bundle(tmp_path_factory) -> Path:
    """A 400 m-radius bundle at 2 m over the Warsaw plain tile (flat: every point near the centre is traversable)."""
    if not WARSAW_TILE.is_file():
        pytest.skip(f"real DEM tiles not available: {WARSAW_TILE} is absent (see shared/data/README.md)")
    from dem_global_planner.cli import main_preprocess
    out = tmp_path_factory.mktemp("bundle") / "warsaw"
    assert main_preprocess(["--dem", str(WARSAW_TILE), "--center", "52.5,21.5", "--radius", "400", "--resolution",
                            "2", "--no-quicklook", "--out", str(out)]) == 0
    return out
