"""Shared fixtures: scenarios generated once and cached under build/test-scenarios/
(generation is deterministic, so a cached file is the same as a fresh one)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CACHE = ROOT / "build" / "test-scenarios"


def cached_scenario(name: str, kind: str, seed: int, **opts):
    from sil.sim import scenario as scn
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"{name}-{scn.generator_digest()}.npz"
    if not path.exists():
        sc = scn.generate(kind, seed, **opts)
        tmp = path.with_suffix(".tmp.npz")
        scn.save(sc, tmp)
        tmp.rename(path)
    return scn.load(path)


@pytest.fixture(scope="session")
def lunar_default():
    """The default lunar scenario, seed 1 (110 frames, 1024 x 1024 DEM at 7 cm)."""
    return cached_scenario("lunar-seed1", "lunar", 1)


@pytest.fixture(scope="session")
def lunar_small():
    """A small lunar scenario for link tests: every 50th frame of the descent (11 frames) of a
    48 x 48 FPA with a 3 degree field of view, 192 x 192 DEM at 0.1 m."""
    return cached_scenario("lunar-small-seed3", "lunar", 3, stride=50, cols=48, rows=48, fov_deg=3.0,
                           grid_rows=192, grid_cols=192, grid_cell=0.1)


@pytest.fixture(scope="session")
def gantry_default():
    """The default gantry scenario, seed 1 (101 frames lowered from 50 m to 25 m with lateral swing)."""
    return cached_scenario("gantry-seed1", "gantry", 1)
