"""Crater and rock populations follow their models; lidar dead pixels,
dropouts, outliers, noise and geometry as configured."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sil.sim import geometry as geo  # noqa: E402
from sil.sim import lidar as lid  # noqa: E402
from sil.sim import terrain as ter  # noqa: E402


def test_crater_population_follows_power_law():
    """Over 2 km^2 with D in [1, 80] m: N(>D) within 4 Poisson sigma of
    A (D^-1.92 - 80^-1.92) per km^2 at D = 1, 2, 5, 10, 20 m."""
    rng = np.random.default_rng(10)
    area = 2e6
    d = ter.sample_craters(rng, area, 1.0, 80.0)
    assert d.min() >= 1.0 and d.max() <= 80.0
    for D in (1.0, 2.0, 5.0, 10.0, 20.0):
        expect = (ter.crater_cum_density(D) - ter.crater_cum_density(80.0)) * area
        n = (d > D).sum()
        assert abs(n - expect) < 4 * math.sqrt(expect) + 1, (D, n, expect)


def test_rock_population_follows_golombek_rapp():
    """Over 40000 m^2, k = 0.07: cumulative fractional area of rocks > D within
    10% of k exp(-q D) at D = 0.1, 0.3, 0.6; counts N(>D) within 4 Poisson sigma
    of an independent numerical integral of n(D) = 4 k q exp(-q D) / (pi D^2)."""
    rng = np.random.default_rng(11)
    k, area = 0.07, 4e4
    d = ter.sample_rocks(rng, area, k, 0.1)
    q = 1.79 + 0.152 / k
    for D in (0.1, 0.3, 0.6):
        fa = (math.pi / 4 * d[d > D] ** 2).sum() / area
        assert fa == pytest.approx(k * math.exp(-q * D), rel=0.10), D
        x = np.linspace(D, 15.0, 400001)
        dens = 4 * k * q * np.exp(-q * x) / (math.pi * x * x)
        expect = np.sum(0.5 * (dens[1:] + dens[:-1]) * np.diff(x)) * area
        n = (d > D).sum()
        assert abs(n - expect) < 4 * math.sqrt(expect) + 1, (D, n, expect)


def test_rendered_rocks_and_craters():
    p = ter.LunarTerrainParams(fine_half=6.0, coarse_half=20.0, crater_d_max=5.0, rock_k=0.1)
    terr, rocks, craters = ter.make_lunar_terrain(np.random.default_rng(3), p)
    assert rocks.shape[1] == 4 and craters.shape[1] == 5
    r = rocks[:, 3] / rocks[:, 2]
    assert r.min() >= 0.35 - 1e-12 and r.max() <= 0.65 + 1e-12
    assert 0.45 < r.mean() < 0.55
    dd = craters[:, 3] / craters[:, 2]
    assert dd.min() >= 0.1 - 1e-12 and dd.max() <= 0.2 + 1e-12
    assert np.allclose(craters[:, 4], 0.036 * craters[:, 2] * dd / 0.2)
    # the biggest rock inside the patch stands out of the terrain by about its height
    inside = (np.abs(rocks[:, 0]) < 5) & (np.abs(rocks[:, 1]) < 5)
    big = rocks[inside][np.argmax(rocks[inside, 2])]
    h = terr.fine.height(big[0], big[1])
    ring = terr.fine.height(big[0] + 0.75 * big[2] * np.cos(np.linspace(0, 6, 8)),
                            big[1] + 0.75 * big[2] * np.sin(np.linspace(0, 6, 8)))
    assert h - np.median(ring) > 0.5 * big[3]


def _flat(z=0.0, half=400.0, cell=2.0):
    n = int(2 * half / cell)
    return ter.Terrain(ter.HeightField(-half, -half, cell, np.full((n, n), z)))


NADIR = geo.rot_to_quat(np.diag([1.0, -1.0, -1.0]))


def test_dead_pixel_fraction_and_clusters():
    for frac, share in ((0.005, 0.5), (0.02, 0.0), (0.03, 1.0)):
        s = lid.SensorParams(dead_frac=frac, dead_cluster_share=share)
        dead = lid.make_dead_mask(s, np.random.default_rng(1))
        assert dead.sum() == round(frac * s.rows * s.cols)
        if share == 1.0:   # every dead pixel has a dead 4-neighbour
            p = np.pad(dead, 1)
            nb = p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
            assert np.all(nb[dead])


def test_dropouts_outliers_noise_flags():
    s = lid.SensorParams(cols=64, rows=64, dropout_rate=0.03, outlier_rate=0.01, dead_frac=0.01,
                         range_noise_m=0.05, quant_m=0.0, subrays=2)
    L = lid.FlashLidar(s, np.random.default_rng(2))
    terr = _flat()
    rng = np.random.default_rng(3)
    pos = np.array([0.0, 0.0, 100.0])
    truth = L.true_range(terr, pos, NADIR)
    drops = outs = live = 0
    res = []
    for _ in range(40):
        r, f = L.frame(terr, pos, NADIR, rng)
        assert r.dtype == np.float32 and f.dtype == np.uint8
        assert np.array_equal((f & lid.FLAG_DEAD) != 0, L.dead)
        assert np.all(r[L.dead] == 0)
        assert np.array_equal((f & lid.FLAG_NO_RETURN) != 0, r == 0)
        ok = ~L.dead
        live += ok.sum()
        drops += (ok & (r == 0)).sum()
        err = r - truth
        spike = ok & (r > 0) & (np.abs(err) > 1.0)
        outs += spike.sum()
        res.append(err[ok & (r > 0) & ~spike])
    for got, rate in ((drops, 0.03), (outs, 0.01 * (1 - 0.03))):
        assert abs(got - rate * live) < 4 * math.sqrt(rate * live), (got, rate * live)
    assert np.std(np.concatenate(res)) == pytest.approx(0.05, rel=0.03)


def test_pinhole_geometry_and_max_range():
    """Nadir view of a flat plane: pixel (u, v) sees the ground point
    R (r d) + t with d = normalize(((u-cx)/f, (v-cy)/f, 1))."""
    s = lid.SensorParams(cols=32, rows=24, subrays=1, range_noise_m=0.0, quant_m=0.0, dead_frac=0.0,
                         dropout_rate=0.0, outlier_rate=0.0, fov_deg=20.0)
    assert s.f == pytest.approx(16 / math.tan(math.radians(10.0)))
    assert (s.cx, s.cy) == (15.5, 11.5)
    L = lid.FlashLidar(s, np.random.default_rng(0))
    H = 50.0
    r, f = L.frame(_flat(), [1.0, 2.0, H], NADIR, np.random.default_rng(0))
    u, v = np.meshgrid(np.arange(32), np.arange(24))
    x, y = (u - s.cx) / s.f, (v - s.cy) / s.f
    assert np.allclose(r, H * np.sqrt(1 + x * x + y * y), atol=1e-4)
    d = lid.pixel_dirs(s)
    p = geo.pose_apply(NADIR, [1.0, 2.0, H], d * r[..., None].astype(float))
    assert np.allclose(p[..., 0], 1.0 + H * x, atol=1e-4)
    assert np.allclose(p[..., 1], 2.0 - H * y, atol=1e-4)
    assert np.allclose(p[..., 2], 0.0, atol=1e-4)
    s2 = lid.SensorParams(cols=8, rows=8, range_max_m=40.0, dead_frac=0.0, dropout_rate=0.0, outlier_rate=0.0)
    r2, f2 = lid.FlashLidar(s2, np.random.default_rng(0)).frame(_flat(), [0, 0, H], NADIR, np.random.default_rng(0))
    assert np.all(r2 == 0) and np.all(f2 == lid.FLAG_NO_RETURN)


def test_quaternion_helpers():
    rng = np.random.default_rng(4)
    w = rng.normal(0, 1, (50, 3))
    q = geo.quat_from_rotvec(w)
    R = geo.quat_to_rot(q)
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(geo.quat_to_rot(geo.rot_to_quat(R)), R, atol=1e-12)
    ang = np.linalg.norm(w, axis=1)
    small = ang < np.pi
    assert np.allclose(geo.quat_to_rotvec(q)[small], w[small], atol=1e-9)
    a, b = q[:10], q[10:20]
    assert np.allclose(geo.quat_to_rot(geo.quat_mul(a, b)), geo.quat_to_rot(a) @ geo.quat_to_rot(b), atol=1e-12)
    # Hamilton, active: rotating x by +90 deg about z gives y
    qz = geo.quat_from_rotvec([0, 0, np.pi / 2])
    assert np.allclose(geo.rotate(qz, [1.0, 0, 0]), [0, 1.0, 0], atol=1e-12)
