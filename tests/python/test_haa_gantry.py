"""Gantry scenario, truth DEM in: the C HAA (through sil/flight/haa.py)
agrees 100% per pixel with the SIL truth maps (sil/sim/hazards.py, written
independently), and every chosen site is truly safe."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="module")
def gantry():
    subprocess.run(["make", "-s", "build/host/libhda.so"], cwd=ROOT, check=True)
    from sil.sim import scenario
    # the terrain has its own random stream: the truth DEM does not depend on the frames
    return scenario.generate("gantry", 1, max_frames=2)


@pytest.mark.parametrize("step", [1, 4])
def test_gantry_truth_dem_agrees_with_truth_maps(gantry, step):
    from sil.flight import haa as haa_binding
    from sil.score import metrics as mt
    sc = gantry
    g, h = sc.grid, sc.haa
    cls, safe, res = haa_binding.run_haa(sc.truth_dem, None, g, radius_m=h["radius"], h_tol_m=h["h_tol"],
                                         slope_deg=h["slope_deg"], step=step, vehicle_pos=(0.0, 0.0, 10.0),
                                         vehicle_att=(0.0, 1.0, 0.0, 0.0), divert_max_m=100.0,
                                         n_sites=8)
    n = cls.size
    agree_cls = int((cls == sc.truth_class).sum())
    ts = sc.truth_safe
    if step == 1:
        agree_safe = int((safe == ts).sum())
    else:  # off-lattice nodes are not evaluated by the C code
        on = safe != 255
        agree_safe = int((safe[on] == ts[on]).sum())
        n_on = int(on.sum())
    print(f"gantry step {step}: class {agree_cls}/{n}, safe "
          f"{agree_safe}/{n if step == 1 else n_on}, truth-safe nodes {int((ts == 1).sum())}, "
          f"sites {res['n_sites']}")
    assert agree_cls == n
    assert agree_safe == (n if step == 1 else n_on)
    assert int((ts == 1).sum()) > 0 and int((ts == 0).sum()) > 0  # both kinds present
    assert res["n_sites"] >= 1
    xy = np.array([[s["x"], s["y"]] for s in res["sites"]])
    assert mt.site_truly_safe(xy, sc.truth_safe, g).all()
