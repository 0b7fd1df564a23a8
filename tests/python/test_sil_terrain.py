"""Ray casting against analytic surfaces (issue 3)."""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sil.sim.terrain import HeightField, Terrain

MM = 1e-3


def _grid(n, cell):
    x0 = -0.5 * n * cell
    xs = x0 + (np.arange(n) + 0.5) * cell
    return x0, xs


def _rays(rng, n, origin_spread, h, target_half, zt=0.0):
    o = np.column_stack([rng.uniform(-origin_spread, origin_spread, n),
                         rng.uniform(-origin_spread, origin_spread, n), np.full(n, h)])
    tgt = np.column_stack([rng.uniform(-target_half, target_half, n),
                           rng.uniform(-target_half, target_half, n), np.full(n, zt)])
    d = tgt - o
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def test_tilted_plane_exact():
    rng = np.random.default_rng(1)
    x0, xs = _grid(600, 0.05)
    a, b, c = np.tan(np.radians(12.0)), -0.07, 0.4
    hf = HeightField(x0, x0, 0.05, a * xs[None, :] + b * xs[:, None] + c)
    for h, spread in ((500.0, 300.0), (30.0, 5.0), (6.0, 12.0)):   # incl. rays 75 deg off nadir
        o, d = _rays(rng, 5000, spread, h, 10.0)
        t = hf.cast(o, d)
        ta = (a * o[:, 0] + b * o[:, 1] + c - o[:, 2]) / (d[:, 2] - a * d[:, 0] - b * d[:, 1])
        pa = o + ta[:, None] * d
        ins = hf.inside(pa[:, 0], pa[:, 1])
        assert ins.mean() > 0.9
        assert not np.any(np.isnan(t[ins]))
        assert np.max(np.abs(t[ins] - ta[ins])) < MM


def test_box_rock_top_and_floor():
    rng = np.random.default_rng(2)
    cell = 0.02
    x0, xs = _grid(400, cell)
    z = np.zeros((400, 400))
    H = 0.4
    inbox = (np.abs(xs[None, :] - 0.5) <= 0.3) & (np.abs(xs[:, None] + 0.2) <= 0.3)
    z[inbox] = H
    hf = HeightField(x0, x0, cell, z)
    o, d = _rays(rng, 20000, 2.0, 20.0, 3.0)
    t = hf.cast(o, d)
    p = o + t[:, None] * d
    # top face interior (at least 2 cells from the box edge): exact plane z = H
    top = (np.abs(p[:, 0] - 0.5) < 0.3 - 2 * cell) & (np.abs(p[:, 1] + 0.2) < 0.3 - 2 * cell)
    assert top.sum() > 100
    t_top = (H - o[top, 2]) / d[top, 2]
    assert np.max(np.abs(t[top] - t_top)) < MM
    # floor hits away from the box (ray never passed over the box region)
    far = (np.abs(p[:, 0] - 0.5) > 0.3 + 3 * cell) | (np.abs(p[:, 1] + 0.2) > 0.3 + 3 * cell)
    t_floor = -o[:, 2] / d[:, 2]
    pf = o + t_floor[:, None] * d
    clear = far & ((np.abs(pf[:, 0] - 0.5) > 0.35 + 3 * cell) | (np.abs(pf[:, 1] + 0.2) > 0.35 + 3 * cell))
    # rays whose hit is on the floor, compare with the analytic floor
    assert clear.sum() > 1000
    on_floor = clear & (np.abs(p[:, 2]) < 1e-9 + 1e-6)
    assert on_floor.sum() > 1000
    assert np.max(np.abs(t[on_floor] - t_floor[on_floor])) < MM


def test_hemisphere_rock():
    """Bilinear samples of a hemisphere at 5 mm differ from the sphere by a few
    micrometres away from its rim: hits inside 0.9 R match the analytic sphere."""
    rng = np.random.default_rng(3)
    cell, R = 0.005, 0.5
    n = 300
    x0, xs = _grid(n, cell)
    r2 = xs[None, :] ** 2 + xs[:, None] ** 2
    z = np.sqrt(np.maximum(R * R - r2, 0.0))
    hf = HeightField(x0, x0, cell, z)
    o, d = _rays(rng, 20000, 1.0, 10.0, 0.5)
    t = hf.cast(o, d)
    # analytic sphere |o + t d|^2 = R^2 (centre at origin), first root
    bq = np.sum(o * d, axis=1)
    cq = np.sum(o * o, axis=1) - R * R
    disc = bq * bq - cq
    ts = -bq - np.sqrt(np.maximum(disc, 0.0))
    ps = o + ts[:, None] * d
    ok = (disc > 0) & (np.hypot(ps[:, 0], ps[:, 1]) < 0.9 * R)
    assert ok.sum() > 5000
    assert np.max(np.abs(t[ok] - ts[ok])) < MM


def test_first_hit_on_rough_surface():
    """On a rough surface the reported t is on the bilinear surface (to 1 mm)
    and no earlier point of the ray is below it (dense sampling)."""
    rng = np.random.default_rng(4)
    cell = 0.05
    n = 200
    x0, xs = _grid(n, cell)
    z = rng.normal(0, 0.3, (n, n))
    hf = HeightField(x0, x0, cell, z)
    o, d = _rays(rng, 3000, 8.0, 3.0, 3.0)       # oblique rays, up to ~70 deg
    t = hf.cast(o, d)
    ok = ~np.isnan(t)
    assert ok.mean() > 0.95
    p = o[ok] + t[ok, None] * d[ok]
    assert np.max(np.abs(p[:, 2] - hf.height(p[:, 0], p[:, 1]))) < MM
    s = np.linspace(0.0, 1.0, 800)[None, :] * (t[ok, None] - 2e-4)
    q = o[ok, None, :] + s[..., None] * d[ok, None, :]
    inside = hf.inside(q[..., 0], q[..., 1])
    below = (q[..., 2] < hf.height(q[..., 0], q[..., 1]) - 1e-9) & inside
    assert not below.any()


def test_miss_and_composite():
    cell = 0.1
    x0, xs = _grid(100, cell)               # 10 m fine patch at z = 0.2
    fine = HeightField(x0, x0, cell, np.full((100, 100), 0.2))
    cx0, cxs = _grid(100, 1.0)              # 100 m coarse at z = 0
    coarse = HeightField(cx0, cx0, 1.0, np.zeros((100, 100)))
    o = np.array([[0.0, 0.0, 10.0], [20.0, 0.0, 10.0], [0.0, 0.0, 10.0]])
    d = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    t_f = fine.cast(o, d)
    assert t_f[0] == pytest.approx(9.8, abs=1e-9) and np.isnan(t_f[1]) and np.isnan(t_f[2])
    t = Terrain(fine, coarse).cast(o, d)
    assert t[0] == pytest.approx(9.8, abs=1e-9)
    assert t[1] == pytest.approx(10.0, abs=1e-9)
    assert np.isnan(t[2])
