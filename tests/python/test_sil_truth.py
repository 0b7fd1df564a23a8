"""Truth hazard maps: analytic terrain (flat plane, 40 cm box rock, 15 degree
ramp) against a slow independent implementation of the criteria and against
hand-derived facts; truth DEM averaging; metrics."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sil.sim import hazards as hz  # noqa: E402
from sil.score import metrics as mt  # noqa: E402
from sil.sim.grid import Grid  # noqa: E402
from sil.score import demeval as de  # noqa: E402
from sil.sim.terrain import HeightField  # noqa: E402

CELL = 0.1
R = 1.5


def brute_force(dem, hits, cell, radius=1.5, h_tol=0.3, slope_deg=10.0, c_req=1, margin=0.0):
    """Direct per-node loop over the criteria of design brief section 4."""
    rows, cols = dem.shape
    offs = [(di, dj) for di in range(-40, 41) for dj in range(-40, 41)
            if (di * di + dj * dj) * cell * cell <= radius * radius + 1e-9]
    m = max(abs(di) for di, _ in offs)
    offs_m = [(di, dj) for di in range(-60, 61) for dj in range(-60, 61)
              if (di * di + dj * dj) * cell * cell <= (radius + margin) ** 2 + 1e-9]

    def plane(ci, cj):
        pts = [(dj * cell, di * cell, dem[ci + di, cj + dj]) for di, dj in offs
               if np.isfinite(dem[ci + di, cj + dj])]
        if len(pts) < 3:
            return None
        p = np.array(pts)
        A = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
        if np.linalg.matrix_rank(A) < 3:
            return None
        return np.linalg.lstsq(A, p[:, 2], rcond=None)[0]

    planes = {}
    for i in range(m, rows - m):
        for j in range(m, cols - m):
            planes[i, j] = plane(i, j)
    cls = np.zeros((rows, cols), np.uint8)
    for i in range(rows):
        for j in range(cols):
            fits = m <= i <= rows - 1 - m and m <= j <= cols - 1 - m
            ci, cj = min(max(i, m), rows - 1 - m), min(max(j, m), cols - 1 - m)
            pl = planes[ci, cj]
            if pl is not None and np.isfinite(dem[i, j]):
                h = dem[i, j] - (pl[0] * (j - cj) * cell + pl[1] * (i - ci) * cell + pl[2])
                if h > h_tol:
                    cls[i, j] |= 1
                if h < -h_tol:
                    cls[i, j] |= 2
            if fits and pl is not None and math.atan(math.hypot(pl[0], pl[1])) > math.radians(slope_deg):
                cls[i, j] |= 4
            if not np.isfinite(dem[i, j]) or (hits is not None and hits[i, j] < c_req):
                cls[i, j] |= 8
            if not fits:
                cls[i, j] |= 16
    safe = np.full((rows, cols), 255, np.uint8)
    for i in range(m, rows - m):
        for j in range(m, cols - m):
            pl = planes[i, j]
            ok = pl is not None and math.atan(math.hypot(pl[0], pl[1])) <= math.radians(slope_deg)
            if ok:
                for di, dj in offs_m:
                    a, b = i + di, j + dj
                    if 0 <= a < rows and 0 <= b < cols and cls[a, b] & (1 | 2 | 8):
                        ok = False
                        break
            safe[i, j] = 1 if ok else 0
    return cls, safe


def analytic_terrain(rows=60, cols=110):
    """Flat plane z = 0, a 40 cm box rock (0.6 m x 0.6 m, cells [30..35] x
    [20..25]) and a 15 degree ramp rising eastward from x = 6.0 m to the east
    edge (x measured from the grid's west edge)."""
    g = Grid(0.0, 0.0, CELL, rows, cols)
    xc, yc = g.xc(), g.yc()
    dem = np.zeros((rows, cols))
    dem[30:36, 20:26] = 0.40
    ramp0 = 6.0
    g15 = math.tan(math.radians(15.0))
    dem += np.where(xc[None, :] > ramp0, g15 * (xc[None, :] - ramp0), 0.0)
    return g, dem, ramp0


def test_analytic_terrain_matches_brute_force_and_facts():
    g, dem, ramp0 = analytic_terrain()
    cls, safe, extra = hz.classify(dem, None, CELL, R, 0.30, 10.0)
    bcls, bsafe = brute_force(dem, None, CELL)
    assert np.array_equal(cls, bcls)
    assert np.array_equal(safe, bsafe)
    m = extra["m"]
    assert m == 15
    rows, cols = dem.shape
    # edge rule
    assert np.all(safe[:m] == 255) and np.all(safe[rows - m:] == 255)
    assert np.all(safe[:, :m] == 255) and np.all(safe[:, cols - m:] == 255)
    assert np.all((cls[:m] & hz.CLASS_OUTSIDE) != 0)
    assert np.all((cls[m:rows - m, m:cols - m] & hz.CLASS_OUTSIDE) == 0)
    # every box cell is a rock (0.40 m against a plane raised by < 0.1 m)
    assert np.all((cls[30:36, 20:26] & hz.CLASS_ROCK) != 0)
    rock = (cls & hz.CLASS_ROCK) != 0
    assert not rock[:, 40:].any()         # no rock on the ramp side
    # nodes whose footprint covers a box cell are unsafe; flat nodes far from it are safe
    di, dj, _ = hz.footprint_offsets(R, CELL)
    near = np.zeros_like(rock)
    for a, b in zip(di, dj):
        near |= np.roll(np.roll(rock, a, 0), b, 1)
    fits = safe != 255
    assert np.all(safe[near & fits] == 0)
    xc = g.xc()
    flat_far = fits & ~near & (xc[None, :] + R < ramp0 - 0.05)
    assert flat_far.sum() > 100 and np.all(safe[flat_far] == 1)
    # footprints wholly on the ramp: slope exactly 15 degrees, SLOPE, unsafe
    on_ramp = fits & (xc[None, :] - R > ramp0 + 0.05)
    assert on_ramp.sum() > 100
    assert np.allclose(extra["slope_deg"][on_ramp], 15.0, atol=1e-9)
    assert np.all((cls[on_ramp] & hz.CLASS_SLOPE) != 0) and np.all(safe[on_ramp] == 0)
    # flat footprints: slope 0, not SLOPE
    assert np.all((cls[flat_far] & hz.CLASS_SLOPE) == 0)


def test_nodata_confidence_margin_vs_brute_force():
    rng = np.random.default_rng(5)
    g, dem, _ = analytic_terrain(48, 70)
    dem = dem + rng.normal(0, 0.05, dem.shape)
    dem[rng.random(dem.shape) < 0.01] = np.nan
    dem[10:14, 50:60] = np.nan                       # a no-data patch
    hits = rng.integers(0, 6, dem.shape)
    for margin, c_req in ((0.0, 1), (0.3, 2)):
        cls, safe, _ = hz.classify(dem, hits, CELL, R, 0.30, 10.0, c_req=c_req, margin=margin)
        bcls, bsafe = brute_force(dem, hits, CELL, c_req=c_req, margin=margin)
        assert np.array_equal(cls, bcls)
        assert np.array_equal(safe, bsafe)
    # no-data cells are low confidence even with hits None
    cls, _, _ = hz.classify(dem, None, CELL)
    assert np.all((cls[np.isnan(dem)] & hz.CLASS_LOWCONF) != 0)


def test_truth_dem_block_mean_and_area_weights():
    rng = np.random.default_rng(6)
    z = rng.normal(0, 1, (60, 90))
    hf = HeightField(-1.5, -1.0, 0.05, z.astype(np.float32))
    g = Grid(-1.5, -1.0, 0.15, 20, 30)            # ratio 3, aligned
    dem = hz.truth_dem(hf, g)
    bm = hf.z.reshape(20, 3, 30, 3).mean(axis=(1, 3))
    assert np.allclose(dem, bm, atol=1e-12)
    # non-integer ratio: compare with a direct area-weighted sum of one cell
    g2 = Grid(-1.42, -0.93, 0.07, 30, 40)
    dem2 = hz.truth_dem(hf, g2)
    i, j = 7, 11
    cx0, cy0 = g2.x0 + j * 0.07, g2.y0 + i * 0.07
    num = 0.0
    for a in range(60):
        for b in range(90):
            fx0, fy0 = -1.5 + b * 0.05, -1.0 + a * 0.05
            ox = max(0.0, min(cx0 + 0.07, fx0 + 0.05) - max(cx0, fx0))
            oy = max(0.0, min(cy0 + 0.07, fy0 + 0.05) - max(cy0, fy0))
            num += ox * oy * hf.z[a, b]
    assert dem2[i, j] == pytest.approx(num / 0.07 ** 2, abs=1e-9)
    # cells beyond the fine samples are NaN
    g3 = Grid(-2.0, -1.0, 0.1, 10, 10)
    assert np.isnan(hz.truth_dem(hf, g3)[:, 0]).all()


def test_metrics_definitions():
    truth = np.array([[255, 1, 1, 1, 0], [0, 0, 1, 0, 255]], np.uint8)
    est = np.array([[1, 1, 0, 255, 0], [1, 0, 1, 0, 0]], np.uint8)
    m = mt.metrics(est, truth)
    # scored 8: truth safe 4 (est 1,0,255,1 -> 2 safe), truth hazardous 4 (est 0,1,0,0 -> 3 detected)
    assert m["scored"] == 8 and m["truth_safe"] == 4 and m["truth_hazardous"] == 4
    assert m["hazards_detected_pct"] == pytest.approx(75.0)
    assert m["safe_identified_pct"] == pytest.approx(50.0)
    assert m["false_positive_pct"] == pytest.approx(100.0 * 2 / 8)
    assert m["false_negative_pct"] == pytest.approx(100.0 * 1 / 8)


def test_site_pose_dem_helpers():
    g = Grid(0.0, 0.0, 1.0, 4, 4)
    ts = np.zeros((4, 4), np.uint8)
    ts[2, 1] = 1
    assert list(mt.site_truly_safe([[1.5, 2.5], [2.5, 1.5], [9.0, 9.0]], ts, g)) == [True, False, False]
    q = np.array([1.0, 0, 0, 0])
    dp, da = mt.pose_error([1.0, 2.0, 3.0], q, [1.0, 2.0, 4.0], q)
    assert dp == pytest.approx(1.0) and da == pytest.approx(0.0)
    dirs = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 0.995]])
    assert mt.ground_error([0.3, 0.4, 0.0], q, [0.0, 0.0, 0.0], q, dirs, np.array([100.0, 100.0])) == pytest.approx(0.5)
    # the one DEM RMS error (sil/score/demeval.py): cells of the mask where the truth is defined
    e = de.rms_error(np.array([1.0, 2.0, 7.0, np.nan]), np.array([1.5, 2.5, np.nan, 0.0]),
                     np.array([True, True, True, False]))
    assert e == pytest.approx(0.5)


def test_fn_split_by_excess_over_the_limit():
    """Two box rocks on a flat plane, one 0.32 m (just over the limit) and one 0.50 m high, and a
    10.3 degree ramp: an estimate that calls everything safe misses them all; fn_split must put each
    node with the right reason, checked against the footprint geometry computed here."""
    rows, cols, cell = 120, 200, CELL
    dem = np.zeros((rows, cols))
    dem[28:32, 28:32] = 0.32            # small rock, 0.4 m box
    dem[28:32, 88:92] = 0.50            # large rock
    jj = np.arange(cols)
    ramp = np.tan(math.radians(10.3)) * (jj - 140) * cell
    dem += np.where(jj >= 140, ramp, 0.0)[None, :]  # a 10.3 degree band in the east, away from the rocks
    cls, safe, extra = hz.classify(dem, None, cell)
    est = np.where(safe == hz.SAFE_UNSCORED, hz.SAFE_UNSCORED, hz.SAFE_YES).astype(np.uint8)
    fs = mt.fn_split(est, safe, extra, cell)
    fn = (safe == 0)
    assert fs["false_negative"] == int(fn.sum())
    # rock reasons: nodes whose footprint reaches a rock cell (feature height relative to the plane
    # slightly below the rock's own height: the plane rises by the rock's volume over the footprint)
    odi, odj, _ = hz.footprint_offsets(R, cell)
    near_rock = np.zeros_like(fn)
    large_rock = np.zeros_like(fn)
    rock_cells = (cls & hz.CLASS_ROCK) != 0
    for di, dj in zip(odi.tolist(), odj.tolist()):
        sh = np.roll(np.roll(rock_cells, -di, 0), -dj, 1)
        near_rock |= sh & (np.arange(cols)[None, :] < 60)
        large_rock |= sh & (np.arange(cols)[None, :] >= 60) & (np.arange(cols)[None, :] < 120)
    assert fs["fn_rock_near"] == int((near_rock & fn).sum()) > 0
    assert fs["fn_rock_large"] == int((large_rock & fn).sum()) > 0
    assert 0.30 < fs["max_missed_height_m"] <= 0.50
    # slope reasons: every steep node is just over the limit (10.3 < 10.5)
    steep = fn & np.isfinite(extra["slope_deg"]) & (np.nan_to_num(extra["slope_deg"]) > 10.0)
    assert fs["fn_slope_near"] == int(steep.sum()) > 0
    assert fs["fn_slope_steep"] == 0
    assert 10.0 < fs["max_missed_slope_deg"] < 10.5
    # large = any large reason
    assert fs["fn_large"] == int((large_rock & fn).sum())
    assert fs["fn_near"] + fs["fn_large"] + fs["fn_other"] == fs["false_negative"]
    # a correct estimate has no FN at all
    fs0 = mt.fn_split(safe, safe, extra, cell)
    assert fs0["false_negative"] == 0 and fs0["fn_large"] == 0 and fs0["max_missed_height_m"] == 0.0
