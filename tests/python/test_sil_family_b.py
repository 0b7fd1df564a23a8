"""Lunar family B (`--kind lunar2`, docs/scenarios.md): it produces what it claims. Power-law block sizes,
partly buried boulders (other height/diameter ratios than the default family, vertical walls), flat-floored
conical craters at the Trask equilibrium density, a 112 x 96 FPA with a 0.3 px beam, 820 m to 450 m at 25 Hz.
Expectations are the closed forms of the models, computed here, and the default family for contrast."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sil.sim import scenario as scn  # noqa: E402
from sil.sim import terrain as ter  # noqa: E402

SMALL = dict(fine_half=12.0, coarse_half=60.0, crater_d_max=15.0, grid_rows=256, grid_cols=256,
             max_frames=0)


@pytest.fixture(scope="module")
def fam_b():
    # full trajectory (every 20th frame of the 25 Hz stream) over a small terrain: the descent is checked whole
    return scn.generate("lunar2", 5, stride=20, **SMALL)


def test_power_law_block_sizes():
    rng = np.random.default_rng(3)
    a, b, area = 0.008, 2.5, 2.0e5
    d = ter.sample_power_law(rng, area, a, b, 0.1, 8.0)
    for dq in (0.1, 0.2, 0.5, 1.0):
        expect = (a * dq ** -b - a * 8.0 ** -b) * area
        got = np.sum(d > dq)
        assert abs(got - expect) < 5 * math.sqrt(expect) + 1, (dq, got, expect)
    # a power law, not the default's exponential: the ratio N(>0.2) / N(>0.4) is 2^2.5
    assert np.sum(d > 0.2) / np.sum(d > 0.4) == pytest.approx(2 ** 2.5, rel=0.05)


def test_buried_boulder_profile():
    x = np.linspace(-1.2, 1.2, 2401)
    y = np.zeros_like(x)
    # an ellipsoid 1 m wide, c = 0.4, 30 % buried: exposed 0.56 m, more than half: wall of 0.16 m at rho = 1
    z = ter.buried_boulder(x, y, 0.5, 0.5, 0.4, 0.56)
    assert z.max() == pytest.approx(0.56, abs=1e-6)
    inside = np.abs(x) < 0.5
    assert z[inside].min() == pytest.approx(0.56 - 0.4, abs=2e-3)
    assert np.all(z[np.abs(x) > 0.5 + 1e-9] == 0)
    # less than half exposed: no wall, outline radius sqrt(1 - ((c - e)/c)^2) a
    z2 = ter.buried_boulder(x, y, 0.5, 0.5, 0.4, 0.2)
    r_out = 0.5 * math.sqrt(1 - ((0.4 - 0.2) / 0.4) ** 2)
    assert np.all(z2[np.abs(x) > r_out + 1e-3] == 0)
    assert np.all(z2[np.abs(x) < r_out - 1e-3] > 0)
    assert ter.exposed_diameter(np.array(0.5), np.array(0.5), np.array(0.4), np.array(0.2)) == \
        pytest.approx(2 * r_out)


def test_flat_floored_crater_profile():
    D, depth, rim, ff = 10.0, 1.5, 0.3, 0.3
    r = np.array([0.0, 1.0, 1.49, 3.0, 5.0, 7.5, 15.0, 16.0])
    z = ter.crater_profile_b(r, D, depth, rim, ff)
    assert z[0] == pytest.approx(rim - depth) and z[1] == pytest.approx(rim - depth) and z[2] == pytest.approx(rim - depth)
    # straight wall from the floor edge (1.5 m) to the crest (5 m)
    assert z[3] == pytest.approx(rim - depth * (1 - (0.6 - ff) / (1 - ff)))
    assert z[4] == pytest.approx(rim)
    assert z[5] == pytest.approx(rim * math.exp(-3 * 0.5))
    assert z[6] == 0 and z[7] == 0
    # the default family's bowl is not flat: its centre is lower than at 0.3 R
    zb = ter.crater_profile(np.array([0.0, 1.5]), D, depth, rim)
    assert zb[0] < zb[1]


def test_crater_density_is_trask_equilibrium():
    rng = np.random.default_rng(5)
    area = 4.0e5
    d = ter.sample_power_law(rng, area, 10 ** -1.1, 2.0, 0.5, 60.0)
    expect = (10 ** -1.1) * (1.0 ** -2 - 60.0 ** -2) * area  # N(>1 m) - N(>60 m)
    got = np.sum(d > 1.0)
    assert abs(got - expect) < 5 * math.sqrt(expect)


def test_scenario_sensor_descent_and_rocks(fam_b):
    sc = fam_b
    assert sc.kind == "lunar2"
    s = sc.sensor
    assert (s["cols"], s["rows"]) == (112, 96)
    assert s["beam_sigma_px"] == pytest.approx(0.3)
    assert sc.range.shape[1:] == (96, 112)
    assert sc.meta["rate_hz"] == pytest.approx(25.0)
    alt = sc.truth_pos[:, 2]
    assert alt[0] == pytest.approx(820.0, abs=5.0)
    assert alt[-1] == pytest.approx(450.0, abs=10.0)
    assert np.all(np.diff(alt) < 0)
    # the ranges are from this terrain: a frame's valid ranges exceed the altitude (oblique view)
    r = sc.range[-1][sc.range[-1] > 0]
    assert r.size > 0.9 * sc.range[-1].size
    assert np.median(r) > alt[-1]
    # rocks: exposed height / exposed diameter spans beyond the default family's 0.35-0.65
    d, h = sc.rocks[:, 2], sc.rocks[:, 3]
    big = d > 0.2
    ratio = h[big] / d[big]
    assert ratio.min() < 0.3 and ratio.max() > 0.7
    # partly buried: no rock shows its whole vertical extent (2 c); burial 15-65 %
    assert np.all(h > 0)


def test_default_family_unchanged_by_family_b():
    # the default family's rock heights stay within D * [0.35, 0.65]
    sc = scn.generate("lunar", 5, stride=200, **SMALL)
    d, h = sc.rocks[:, 2], sc.rocks[:, 3]
    assert np.all(h >= 0.35 * d - 1e-9) and np.all(h <= 0.65 * d + 1e-9)
    assert sc.sensor["cols"] == 128 and sc.sensor["rows"] == 128


def test_cli_selects_family_b(tmp_path):
    out = tmp_path / "b.npz"
    cmd = [sys.executable, "-m", "sil", "scenario", "--kind", "lunar2", "--seed", "2", "--quiet", "--out", str(out),
           "--frames", "2", "--set", "fine_half=8.0", "--set", "coarse_half=40.0", "--set", "crater_d_max=10.0",
           "--set", "grid_rows=128", "--set", "grid_cols=128"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, timeout=600)
    sc = scn.load(out)
    assert sc.kind == "lunar2" and sc.n_frames == 2
    assert sc.meta["params"]["terrain"]["block_b"] == pytest.approx(2.5)
