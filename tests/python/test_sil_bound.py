"""The resolution bound (sil/bound.py): the band limit against analytic signals, the tolerance
search against a brute-force scan, and the bound of a one-rock field at a fine and a coarse pixel."""
from __future__ import annotations

import math
import types

import numpy as np
import pytest

from sil.score import bound
from sil.sim import hazards as hz
from sil.score import metrics as mt
from sil.sim.grid import Grid

CELL = 0.07


def test_band_limit_keeps_planes_and_low_frequencies_and_removes_high_ones():
    n = 256
    ii, jj = np.mgrid[0:n, 0:n].astype(float)
    x, y = jj * CELL, ii * CELL
    plane = 0.03 * x - 0.02 * y + 1.5
    assert np.allclose(bound.band_limit(plane, CELL, 1.0), plane, atol=1e-9)
    # cosines of the mirror extension's own basis (cos(pi m (j + 1/2) / n), m even: seamless when
    # mirrored and orthogonal to the plane, so the detrend does not see them)
    lo = 0.05 * np.cos(np.pi * 16 * (jj + 0.5) / n)  # 16 / (2 n cell) = 0.45 cycles/m, under 0.8 fc for fc = 1
    hi = 0.05 * np.cos(np.pi * 80 * (ii + 0.5) / n)  # 2.2 cycles/m, above fc
    out = bound.band_limit(plane + lo + hi, CELL, 1.0)
    assert np.max(np.abs(out - (plane + lo))) < 1e-9
    assert np.array_equal(bound.band_limit(lo, CELL, math.inf), lo)
    with pytest.raises(ValueError):
        bound.band_limit(lo, CELL, 0.0)


def test_band_limit_keeps_no_data_cells():
    z = np.zeros((64, 64))
    z[10:14, 20:30] = np.nan
    out = bound.band_limit(z, CELL, 2.0)
    assert np.array_equal(np.isnan(out), np.isnan(z)) and np.allclose(out[np.isfinite(out)], 0.0)


def _rock_field(n=160, h=0.40, d=0.60):
    """Flat ground with one flat-topped rock of height h and diameter d in the middle."""
    grid = Grid.centred(n, n, CELL)
    xc, yc = grid.xc()[None, :], grid.yc()[:, None]
    dem = np.where(np.hypot(xc, yc) <= d / 2, h, 0.0).astype(np.float32)
    haa = {"radius": 1.5, "h_tol": 0.30, "slope_deg": 10.0}
    _, safe, _ = hz.classify(dem, None, CELL, **haa)
    return dem, safe, grid, haa


def test_best_tolerance_matches_a_brute_force_scan():
    dem, safe, grid, haa = _rock_field(h=0.40, d=0.60)
    blurred = bound.band_limit(dem, CELL, 1.0)  # the rock comes out lower than 0.30 m
    fn_max = 0.0
    h, met = bound.best_tolerance(blurred, safe, CELL, haa, 0.0, fn_max)
    scan = []
    for hh in np.round(np.arange(0.05, 0.30 + 1e-9, 0.01), 6):
        _, s, _ = hz.classify(blurred, None, CELL, radius=1.5, h_tol=float(hh), slope_deg=10.0)
        if mt.metrics(s, safe)["false_negative_pct"] <= fn_max:
            scan.append(float(hh))
    assert scan and h == max(scan) and h < 0.30
    assert met["false_negative_pct"] <= fn_max


def test_bound_of_one_rock_fine_pixel_is_exact_coarse_pixel_is_not():
    dem, safe, grid, haa = _rock_field(h=0.40, d=0.60)
    sc = types.SimpleNamespace(grid=grid, haa=haa, truth_dem=dem, truth_safe=safe, kind="test", seed=0,
                               rocks=np.array([[0.0, 0.0, 0.60, 0.40]]), sensor={"f": 64.0 / math.tan(math.radians(4.0))},
                               truth_pos=np.array([[0.0, 0.0, 400.0]]))
    # 128 pixels over 8 degrees: 1.09 mrad, 0.437 m at 400 m
    assert bound.closest_footprint_m(sc) == pytest.approx(400.0 * math.tan(math.radians(4.0)) / 64.0)
    res = bound.bound(sc, [0.02, 1.2], margins=(0.0,), fn_max=0.0, rolloffs=(0.2,), log=lambda *a, **k: None)
    fine, coarse = [r["windows"][0] for r in res["rows"]]
    # a 2 cm pixel passes the rock: classification at the nominal tolerance is the truth's
    assert fine["nominal"]["false_negative_pct"] == 0.0 and fine["nominal"]["safe_identified_pct"] == 100.0
    assert res["rows"][0]["best_safe_identified_pct"] == 100.0 and fine["best"][0]["h_tol_m"] == pytest.approx(0.30)
    # a 1.2 m pixel flattens it below 0.30 m: missed at the nominal tolerance, found at a lower one
    assert coarse["nominal"]["false_negative_pct"] > 0.0
    assert coarse["best"][0]["h_tol_m"] is not None and coarse["best"][0]["h_tol_m"] < 0.30
    assert coarse["best"][0]["false_negative_pct"] == 0.0
    assert coarse["rms_vs_truth_m"] > fine["rms_vs_truth_m"]
    assert len([ln for ln in bound.table(res).splitlines() if ln.startswith("| 0.020 |") or
                ln.startswith("| 1.200 |")]) == 2


def test_reference_rock_keeps_its_peak_at_a_fine_footprint_and_loses_it_at_a_coarse_one():
    fine = bound.reference_rock_peaks(0.05)
    coarse = bound.reference_rock_peaks(1.2)
    for k in ("paraboloid", "dome_p2", "boxy_p4"):
        assert 0.9 < fine[k] < 1.25, (k, fine[k])  # a sharp cut may overshoot a block's edge
        assert coarse[k] < 0.5 * fine[k], (k, coarse[k])
    # blunter shapes keep more of their peak
    assert coarse["paraboloid"] < coarse["dome_p2"] < coarse["boxy_p4"]


def test_reference_ratio_is_the_flight_one_and_its_height_solves_the_lift_equation():
    import re
    from pathlib import Path
    h = (Path(__file__).resolve().parents[2] / "fsw/include/hda/hda_haa.h").read_text()
    assert float(re.search(r"#define HDA_HAA_REF_HD_RATIO ([0-9.]+)", h).group(1)) == bound.REF_HD_RATIO
    hr = bound.reference_height(0.30, 0.65, 1.5)
    # H - H^3 / (8 ratio^2 r^2) = h_tol: the feature height above the footprint plane the rock lifts
    assert hr - hr ** 3 / (8 * 0.65 ** 2 * 1.5 ** 2) == pytest.approx(0.30, abs=1e-12) and hr > 0.30


def test_requirement_point_flags_the_reference_rock_and_no_higher_tolerance_does():
    """A paraboloid of the reference shape, 5 % higher than the reference (so truth calls it a hazard), seen
    through a 0.6 m footprint: the requirement point's tolerance flags it (no false negative), one 3 cm higher
    misses it, and the tolerance is the band-limited reference peak minus the lift."""
    grid = Grid.centred(160, 160, CELL)
    haa = {"radius": 1.5, "h_tol": 0.30, "slope_deg": 10.0}
    hr = bound.reference_height(0.30, bound.REF_HD_RATIO, 1.5)
    rr = 0.5 * hr / bound.REF_HD_RATIO
    rho = np.hypot(grid.xc()[None, :], grid.yc()[:, None]) / rr
    dem = np.where(rho < 1, 1.05 * hr * (1 - rho ** 2), 0.0).astype(np.float32)
    _, safe, _ = hz.classify(dem, None, CELL, **haa)
    assert np.any(safe == 0)  # truth: the rock is a hazard
    sc = types.SimpleNamespace(grid=grid, haa=haa, truth_dem=dem, truth_safe=safe)
    rq = bound.requirement_point(sc, 0.6, rolloffs=(0.2,))
    frac = bound.reference_rock_peaks(0.6, diameter=2 * rr, height=hr, rolloffs=(0.2,))["paraboloid"]
    assert rq["ref_peak_frac"] == frac and 0.2 < frac < 0.9
    assert rq["h_tol_m"] == pytest.approx(frac * hr - 0.5 * hr * rr ** 2 / 1.5 ** 2)
    assert rq["false_negative_pct"] == 0.0 and rq["safe_identified_pct"] > 0.0
    d = bound.band_limit(dem.astype(np.float64), CELL, 1.0 / 0.6, 0.2)
    _, s_hi, _ = hz.classify(d, None, CELL, radius=1.5, h_tol=rq["h_tol_m"] + 0.03, slope_deg=10.0)
    assert mt.metrics(s_hi, safe)["false_negative_pct"] > 0.0
