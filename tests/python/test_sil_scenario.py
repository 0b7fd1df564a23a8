"""Scenario files: determinism (byte-identical), format, trajectories, CLI."""
import json
import math
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sil.sim import geometry as geo  # noqa: E402
from sil.sim import scenario as scn  # noqa: E402
from sil.sim import trajectory as traj  # noqa: E402
from sil.sim import hazards as hz  # noqa: E402
from sil.score import metrics as mt  # noqa: E402
from sil.sim.grid import Grid  # noqa: E402

SMALL_LUNAR = dict(fine_half=10.0, coarse_half=60.0, crater_d_max=15.0, grid_rows=200, grid_cols=200,
                   cols=32, rows=32, max_frames=3, stride=60)
SMALL_GANTRY = dict(half=6.0, grid_rows=256, grid_cols=256, cols=32, rows=32, max_frames=3, stride=20)


@pytest.fixture(scope="module")
def small_lunar(tmp_path_factory):
    d = tmp_path_factory.mktemp("scn")
    a, b = d / "a.npz", d / "b.npz"
    scn.save(scn.generate("lunar", 7, **SMALL_LUNAR), a)
    scn.save(scn.generate("lunar", 7, **SMALL_LUNAR), b)
    return a, b


def test_same_seed_byte_identical(small_lunar, tmp_path):
    a, b = small_lunar
    assert a.read_bytes() == b.read_bytes()
    c = tmp_path / "c.npz"
    scn.save(scn.generate("lunar", 8, **SMALL_LUNAR), c)
    assert c.read_bytes() != a.read_bytes()
    with zipfile.ZipFile(a) as z:
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in z.infolist())


def test_file_format(small_lunar):
    a, _ = small_lunar
    with np.load(a, allow_pickle=False) as z:
        dt = {k: (z[k].dtype, z[k].shape) for k in z.files}
        meta = json.loads(str(z["meta"][()]))
    n = meta["n_frames"]
    assert n == 3
    assert dt["range"] == (np.float32, (n, 32, 32)) and dt["flags"] == (np.uint8, (n, 32, 32))
    assert dt["t"] == (np.float64, (n,))
    for k in ("prior_pos", "truth_pos"):
        assert dt[k] == (np.float64, (n, 3))
    for k in ("prior_quat", "truth_quat"):
        assert dt[k] == (np.float64, (n, 4))
    assert dt["truth_dem"] == (np.float32, (200, 200))
    assert dt["truth_class"] == (np.uint8, (200, 200)) and dt["truth_safe"] == (np.uint8, (200, 200))
    assert dt["terrain"][0] == np.float32 and dt["rocks"][1][1] == 4 and dt["craters"][1][1] == 5
    for k in ("cols", "rows", "f", "cx", "cy", "beam_sigma_px", "range_noise_m", "range_max_m", "quant_m", "subrays"):
        assert k in meta["sensor"]
    assert set(meta["grid"]) >= {"x0", "y0", "cell", "rows", "cols"}
    assert set(meta["haa"]) == {"radius", "h_tol", "slope_deg"}
    assert meta["kind"] == "lunar" and meta["seed"] == 7 and meta["rate_hz"] == 30.0
    sc = scn.load(a)
    assert sc.grid == Grid(-7.0, -7.0, 0.07, 200, 200)
    # truth maps are exactly the criteria applied to the stored truth DEM
    cls, safe, _ = hz.classify(sc.truth_dem, None, sc.grid.cell, **sc.haa)
    assert np.array_equal(cls, sc.truth_class) and np.array_equal(safe, sc.truth_safe)
    # the stored terrain reproduces the noise-free ranges: mean |range - cast| small
    terr = sc.terrain_model()
    d = sc.pixel_dirs().reshape(-1, 3) @ geo.quat_to_rot(sc.truth_quat[-1]).T
    t = terr.cast(np.broadcast_to(sc.truth_pos[-1], d.shape), d)
    r = sc.range[-1].reshape(-1)
    ok = (r > 0) & np.isfinite(t)
    assert ok.sum() > 500 and ok.sum() > 0.95 * (r > 0).sum()
    assert np.all((r > 0) | (sc.flags[-1].reshape(-1) & 2 != 0))
    assert np.median(np.abs(r[ok] - t[ok])) < 0.1


def test_lunar_default_trajectory():
    p = traj.LunarTrajectoryParams()
    t, pos, quat = traj.lunar_trajectory(p, np.random.default_rng(0))
    assert t.size >= 100
    assert np.allclose(np.diff(t), p.stride / p.rate_hz)
    assert np.linalg.norm(pos[0]) > 1000.0 and pos[-1, 2] < 500.0
    bore = geo.quat_to_rot(quat)[:, :, 2]
    to_t = -pos / np.linalg.norm(pos, axis=1, keepdims=True)
    ang = np.degrees(np.arccos(np.clip(np.sum(bore * to_t, axis=1), -1, 1)))
    assert ang.max() < math.sqrt(3) * p.osc_amp_deg + 5 * p.jitter_deg and ang.max() > 0.05
    v = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(t)
    assert v[0] == pytest.approx(p.v_start, rel=0.05) and v[-1] == pytest.approx(p.v_end, rel=0.05)


def test_gantry_trajectory_and_nav_prior():
    t, pos, quat = traj.gantry_trajectory(traj.GantryTrajectoryParams(), np.random.default_rng(0))
    assert pos[0, 2] == pytest.approx(50.0) and pos[-1, 2] <= 25.0 + 2.5 * 2 / 30 + 1e-9
    assert np.all(np.diff(pos[:, 2]) < 0) and np.abs(pos[:, :2]).max() < 1.0
    nav = traj.NavErrorParams(pos_bias_m=5.0, pos_rw_m=0.0, att_bias_deg=1.0, att_rw_deg=0.0)
    pp, pq = traj.nav_prior(t, pos, quat, nav, np.random.default_rng(1))
    dp, da = mt.pose_error(pp, pq, pos, quat)
    assert np.allclose(dp, 5.0) and np.allclose(da, 1.0)


def test_cli_gantry_and_plot(tmp_path):
    from sil.__main__ import main
    out = tmp_path / "g.npz"
    args = ["scenario", "--kind", "gantry", "--seed", "3", "--out", str(out), "--quiet",
            "--frames", "2", "--cols", "32", "--rows", "32", "--set", "half=6.0", "--set", "grid_rows=256",
            "--set", "grid_cols=256"]
    assert main(args) == 0
    sc = scn.load(out)
    assert sc.kind == "gantry" and sc.n_frames == 2 and sc.sensor["cols"] == 32
    assert len(sc.rocks) == 12 and len(sc.craters) == 3
    assert sc.terrain_coarse is None
    assert main(["plot", str(out), "--out", str(tmp_path / "fig")]) == 0
    names = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert names == ["gantry_frame.png", "gantry_terrain.png", "gantry_trajectory.png", "gantry_truth.png"]


def test_unknown_option_rejected():
    with pytest.raises(ValueError):
        scn.generate("lunar", 1, no_such_option=3)
    with pytest.raises(ValueError):
        scn.generate("mars", 1)
