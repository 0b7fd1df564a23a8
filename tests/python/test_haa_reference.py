"""The C HAA (hda_haa_run through sil/flight/haa.py) against a brute-force
numpy reference of the hazard criteria written here, independently of the C
code and of sil/sim/hazards.py: every footprint fitted cell by cell with
np.linalg.lstsq on small random DEMs (rocks, holes, slopes, no-data holes,
low-confidence patches).

Agreement: the classification and safe maps are identical, or differ only at
cells within floating-point rounding of a threshold; a node safe in C is never
hazardous in the reference. The chosen sites follow the reference ranking."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

ROCK, HOLE, SLOPE, LOWCONF, OUTSIDE = 1, 2, 4, 8, 16
SAFE_NO, SAFE_YES, SAFE_NA = 0, 1, 255
EPS_H = 1e-7      # m: feature heights this close to +-h_tol may go either way
EPS_SLOPE = 1e-9  # rad


@pytest.fixture(scope="module")
def haa():
    subprocess.run(["make", "-s", "build/host/libhda.so"], cwd=ROOT, check=True)
    from sil.flight import haa, lib
    lib.load()
    return haa


# ------------------------------------------------------------------ reference
def offsets(radius, cell):
    m0 = int(radius / cell) + 2
    out = [(di, dj) for di in range(-m0, m0 + 1) for dj in range(-m0, m0 + 1)
           if (di * di + dj * dj) * cell * cell <= radius * radius + 1e-9]
    return out, max(abs(d[0]) for d in out)


def clearance_d2(safe, i, j):
    """Least di^2 + dj^2 (cells^2) from node (i, j) to a node the safe map marks unsafe; None: none."""
    ui, uj = np.nonzero(safe == SAFE_NO)
    if ui.size == 0:
        return None
    return int(np.min((ui - i) ** 2 + (uj - j) ** 2))


def reference(dem, hits, cell, radius, h_tol, slope_tol, c_req=1, step=1, margin=0.0, aim=(0.0, 0.0),
              x0=0.0, y0=0.0, divert=1e9, weights=(1, 1, 1, 1), n_sites=5, clear=0.0):
    rows, cols = dem.shape
    off, m = offsets(radius, cell)
    di = np.array([o[0] for o in off])
    dj = np.array([o[1] for o in off])
    valid = np.isfinite(dem)
    fits = np.zeros((rows, cols), bool)
    fits[m:rows - m, m:cols - m] = True
    plane = {}
    slope = np.full((rows, cols), np.nan)
    rough = np.full((rows, cols), np.nan)
    for i in range(m, rows - m):
        for j in range(m, cols - m):
            ii, jj = i + di, j + dj
            ok = valid[ii, jj]
            if ok.sum() < 3:
                continue
            A = np.stack([dj[ok] * cell, di[ok] * cell, np.ones(ok.sum())], axis=1)
            z = dem[ii[ok], jj[ok]]
            coef, _, rank, _ = np.linalg.lstsq(A, z, rcond=None)
            if rank < 3:
                continue
            plane[(i, j)] = coef
            slope[i, j] = math.atan(math.hypot(coef[0], coef[1]))
            r = z - A @ coef
            rough[i, j] = math.sqrt(np.mean(r * r))
    height = np.full((rows, cols), np.nan)
    for i in range(rows):
        for j in range(cols):
            ci = min(max(i, m), rows - 1 - m)
            cj = min(max(j, m), cols - 1 - m)
            if (ci, cj) in plane and valid[i, j]:
                a, b, d = plane[(ci, cj)]
                height[i, j] = dem[i, j] - (a * (j - cj) * cell + b * (i - ci) * cell + d)
    cls = np.zeros((rows, cols), np.uint8)
    with np.errstate(invalid="ignore"):
        cls[height > h_tol] |= ROCK
        cls[height < -h_tol] |= HOLE
        steep = fits & ~(slope <= slope_tol)  # invalid plane (NaN) counts as steep
    cls[steep] |= SLOPE
    low = ~valid if hits is None else (~valid | (hits < c_req))
    cls[low] |= LOWCONF
    cls[~fits] |= OUTSIDE
    haz = (cls & (ROCK | HOLE | LOWCONF)) != 0
    hoff, _ = offsets(radius + margin, cell) if margin > 0 else (off, m)
    safe = np.full((rows, cols), SAFE_NA, np.uint8)
    for i in range(m, rows - m, step):
        for j in range(m, cols - m, step):
            ok = (i, j) in plane and slope[i, j] <= slope_tol
            if ok:
                for a, b in hoff:
                    if 0 <= i + a < rows and 0 <= j + b < cols and haz[i + a, j + b]:
                        ok = False
                        break
            safe[i, j] = SAFE_YES if ok else SAFE_NO
    # ranking
    wr, ws, wm, wd = weights
    cand = []
    for i in range(m, rows - m, step):
        for j in range(m, cols - m, step):
            if safe[i, j] != SAFE_YES:
                continue
            x = x0 + (j + 0.5) * cell
            y = y0 + (i + 0.5) * cell
            dv = math.hypot(x - aim[0], y - aim[1])
            if dv > divert:
                continue
            mg = sum(1 for a in (-1, 0, 1) for b in (-1, 0, 1) if (a or b)
                     and 0 <= i + a * step < rows and 0 <= j + b * step < cols
                     and safe[i + a * step, j + b * step] == SAFE_YES)
            sc = wr * rough[i, j] / h_tol + ws * slope[i, j] / slope_tol + wm * (1 - mg / 8) + wd * dv / divert
            d2 = clearance_d2(safe, i, j)
            if clear > 0 and d2 is not None and d2 * cell * cell < clear * clear - 1e-9:
                continue  # an unsafe centre closer than the clearance: not a site
            cand.append((sc, i, j))
    cand.sort()
    chosen = []
    for sc, i, j in cand:
        if len(chosen) == n_sites:
            break
        if all(((i - a) ** 2 + (j - b) ** 2) * cell * cell >= 4 * radius * radius - 1e-9 for _, a, b in chosen):
            chosen.append((sc, i, j))
    return cls, safe, {"height": height, "slope": slope, "rough": rough, "m": m, "cand": cand,
                       "chosen": chosen, "plane": plane}


# ------------------------------------------------------------------ DEMs
def random_dem(seed, rows=96, cols=96, cell=0.1):
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:rows, 0:cols] * cell
    sx, sy = rng.uniform(-0.15, 0.15, 2)
    z = sx * x + sy * y + 0.02 * rng.standard_normal((rows, cols))
    z += 0.08 * np.sin(x * rng.uniform(0.5, 2)) * np.cos(y * rng.uniform(0.5, 2))
    for _ in range(rng.integers(4, 10)):  # rocks (boxes and domes) and holes
        ci, cj = rng.integers(0, rows), rng.integers(0, cols)
        r = rng.uniform(1.5, 5)
        h = rng.choice([-1, 1]) * rng.uniform(0.1, 0.8)
        d2 = (np.arange(rows)[:, None] - ci) ** 2 + (np.arange(cols)[None, :] - cj) ** 2
        if rng.random() < 0.5:
            z += np.where(d2 <= r * r, h, 0.0)
        else:
            z += h * np.clip(1 - d2 / (r * r), 0, None)
    for _ in range(rng.integers(0, 4)):  # no-data holes
        ci, cj = rng.integers(0, rows), rng.integers(0, cols)
        z[max(ci - 2, 0):ci + rng.integers(1, 5), max(cj - 2, 0):cj + rng.integers(1, 5)] = np.nan
    z[rng.random((rows, cols)) < 0.003] = np.nan  # scattered dropouts
    hits = rng.integers(2, 9, (rows, cols))
    for _ in range(rng.integers(0, 3)):  # low-confidence patches
        ci, cj = rng.integers(0, rows), rng.integers(0, cols)
        hits[max(ci - 3, 0):ci + 3, max(cj - 3, 0):cj + 3] = rng.integers(0, 2)
    hits[~np.isfinite(z)] = 0
    return z.astype(np.float32).astype(np.float64), hits


def near_threshold(ref_extra, h_tol, slope_tol):
    """Cells whose label may differ by rounding."""
    h = ref_extra["height"]
    with np.errstate(invalid="ignore"):
        nh = np.abs(np.abs(h) - h_tol) < EPS_H
        ns = np.abs(ref_extra["slope"] - slope_tol) < EPS_SLOPE
    return nh, ns


def compare(haa, dem, hits, cell, radius, h_tol, slope_deg, **kw):
    rows, cols = dem.shape
    kw.setdefault("clear_m", 0.6)
    st = math.radians(slope_deg)
    grid = (0.0, 0.0, cell, rows, cols)
    aim = kw.pop("aim", (rows * cell / 2, cols * cell / 2))
    divert = kw.pop("divert", 100.0)
    cls_c, safe_c, res = haa.run_haa(dem, hits, grid, radius_m=radius, h_tol_m=h_tol, slope_tol_rad=st,
                                     vehicle_pos=(aim[0], aim[1], 100.0), vehicle_att=(0, 1, 0, 0),
                                     divert_max_m=divert, n_sites=5, **kw)
    cls_r, safe_r, ex = reference(dem, hits, cell, radius, h_tol, st, aim=aim, divert=divert, n_sites=5,
                                  c_req=kw.get("c_req", 1), step=kw.get("step", 1), margin=kw.get("margin_m", 0.0),
                                  clear=kw["clear_m"])
    nh, ns = near_threshold(ex, h_tol, st)
    diff = cls_c != cls_r
    hb = ((cls_c ^ cls_r) & (ROCK | HOLE)) != 0
    sb = ((cls_c ^ cls_r) & SLOPE) != 0
    ob = ((cls_c ^ cls_r) & (LOWCONF | OUTSIDE)) != 0
    assert not ob.any(), "LOWCONF / OUTSIDE labels must agree exactly"
    assert not (hb & ~nh).any(), f"ROCK/HOLE differ away from the threshold at {np.argwhere(hb & ~nh)[:5]}"
    assert not (sb & ~ns).any(), f"SLOPE differs away from the threshold at {np.argwhere(sb & ~ns)[:5]}"
    sdiff = safe_c != safe_r
    assert not ((safe_c == SAFE_YES) & (safe_r != SAFE_YES)).any(), "C safe where the reference is hazardous"
    if sdiff.any():  # only explained by near-threshold cells in the footprint
        assert (nh | ns).any()
    # each site's clearance: to the nearest unsafe centre of the C safe map, searched within clear + radius
    clear, cap = kw["clear_m"], kw["clear_m"] + radius
    for s in res["sites"]:
        d2 = clearance_d2(safe_c, s["row"], s["col"])
        within = d2 is not None and d2 * cell * cell <= cap * cap + 1e-9
        assert s["clearance_m"] == (math.sqrt(d2) * cell if within else cap)
        assert s["clearance_m"] >= clear - 1e-12
    return cls_c, safe_c, res, cls_r, safe_r, ex, int(diff.sum()), int(sdiff.sum())


SEEDS = list(range(6))
AGREEMENT = {}


@pytest.mark.parametrize("seed", SEEDS)
def test_random_dems_match_reference(haa, seed):
    dem, hits = random_dem(seed)
    cell, radius, h_tol, slope_deg = 0.1, 0.8, 0.30, 10.0
    cls_c, safe_c, res, cls_r, safe_r, ex, nd, ns = compare(haa, dem, hits, cell, radius, h_tol, slope_deg,
                                                            c_req=2)
    AGREEMENT[seed] = (dem.size - nd, dem.size, int((safe_r != SAFE_NA).sum()) - ns, int((safe_r != SAFE_NA).sum()))
    print(f"seed {seed}: class agree {dem.size - nd}/{dem.size}, safe agree "
          f"{AGREEMENT[seed][2]}/{AGREEMENT[seed][3]}, rock {res['n_rock']} hole {res['n_hole']} "
          f"slope {res['n_slope']} lowconf {res['n_lowconf']} safe {res['n_safe']}")
    # every label present somewhere across the seeds is exercised: at least rocks and lowconf here
    assert res["n_rock"] + res["n_hole"] > 0
    assert res["n_lowconf"] > 0
    # ranking: the same sites in the same order as the reference greedy selection
    ref = [(i, j) for _, i, j in ex["chosen"]]
    got = [(s["row"], s["col"]) for s in res["sites"]]
    assert len(got) == len(ref)
    for k, (g, r) in enumerate(zip(got, ref)):
        if g != r:  # allowed only for a near tie of the scores
            sc = {(i, j): s for s, i, j in ex["cand"]}
            assert abs(sc[g] - sc[r]) < 1e-5, f"site {k}: C {g} vs reference {r}"
            break
    for s in res["sites"]:
        i, j = s["row"], s["col"]
        assert safe_r[i, j] == SAFE_YES
        assert abs(s["slope_rad"] - ex["slope"][i, j]) < 1e-6
        assert abs(s["roughness_m"] - ex["rough"][i, j]) < 1e-5
        assert abs(s["z"] - ex["plane"][(i, j)][2]) < 1e-4


@pytest.mark.parametrize("seed,step,margin", [(10, 4, 0.0), (11, 3, 0.25), (12, 1, 0.35)])
def test_step_and_margin_match_reference(haa, seed, step, margin):
    dem, hits = random_dem(seed)
    compare(haa, dem, hits, 0.1, 0.8, 0.30, 10.0, step=step, margin_m=margin, c_req=1)


@pytest.mark.parametrize("seed", [30, 31, 32])
def test_clearance_matches_reference(haa, seed):
    """The sites with the clearance requirement: the reference's greedy over the candidates whose nearest
    unsafe centre is at least clear away (0: none asked); a site closer than clear without it moves."""
    dem, hits = random_dem(seed)
    got = {}
    for clear in (0.0, 0.5, 1.2):
        _, _, res, _, _, ex, _, _ = compare(haa, dem, hits, 0.1, 0.8, 0.30, 10.0, c_req=1, clear_m=clear)
        got[clear] = [(s["row"], s["col"], s["clearance_m"]) for s in res["sites"]]
        assert [g[:2] for g in got[clear]] == [(i, j) for _, i, j in ex["chosen"]]
        assert all(g[2] >= clear - 1e-12 for g in got[clear])
    assert got[0.0] and got[0.5]
    if min(g[2] for g in got[0.0]) < 0.5:
        assert got[0.5] != got[0.0]


def test_agreement_summary():
    """Printed with -s: the agreement counts of the random-DEM runs."""
    for seed, (a, n, sa, sn) in sorted(AGREEMENT.items()):
        print(f"seed {seed}: class {a}/{n} safe {sa}/{sn}")
