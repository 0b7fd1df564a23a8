"""Hazard criteria (design brief section 4, shared with the flight code),
truth DEM and maps, and the scoring metrics (docs/accuracy.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import geometry as geo

CLASS_CLEAR = 0
CLASS_ROCK = 1
CLASS_HOLE = 2
CLASS_SLOPE = 4
CLASS_LOWCONF = 8
CLASS_OUTSIDE = 16

SAFE_NO = 0
SAFE_YES = 1
SAFE_UNSCORED = 255


@dataclass(frozen=True)
class Grid:
    """DEM grid: (x0, y0) the south-west corner, cell (i, j) centred at
    x0 + (j + 0.5) cell, y0 + (i + 0.5) cell, arrays indexed [row, col]."""
    x0: float
    y0: float
    cell: float
    rows: int
    cols: int

    @staticmethod
    def centred(rows, cols, cell, cx=0.0, cy=0.0):
        return Grid(round(cx - 0.5 * cols * cell, 12), round(cy - 0.5 * rows * cell, 12), cell, rows, cols)

    def xc(self):
        return self.x0 + (np.arange(self.cols) + 0.5) * self.cell

    def yc(self):
        return self.y0 + (np.arange(self.rows) + 0.5) * self.cell

    def ij(self, x, y):
        """Row, column of the cell containing (x, y) (may be out of range)."""
        j = np.floor((np.asarray(x, float) - self.x0) / self.cell).astype(np.int64)
        i = np.floor((np.asarray(y, float) - self.y0) / self.cell).astype(np.int64)
        return i, j

    def as_dict(self):
        return {"x0": self.x0, "y0": self.y0, "cell": self.cell, "rows": self.rows, "cols": self.cols}


# ------------------------------------------------------------------ footprint
def footprint_offsets(radius, cell):
    """Integer offsets (di, dj) with (di^2 + dj^2) cell^2 <= radius^2 + 1e-9,
    and m = max |di|."""
    m = int(math.floor(radius / cell)) + 1
    di, dj = np.mgrid[-m:m + 1, -m:m + 1]
    ok = (di * di + dj * dj) * cell * cell <= radius * radius + 1e-9
    di, dj = di[ok], dj[ok]
    return di, dj, int(np.max(np.abs(di)))


def _row_halfwidths(radius, cell):
    """For each di in [-m, m], the half-width w(di) of the disk row."""
    di, dj, m = footprint_offsets(radius, cell)
    w = np.full(2 * m + 1, -1, dtype=np.int64)
    for a, b in zip(di, dj):
        w[a + m] = max(w[a + m], b)
    return w, m


def _disk_sum(a, w, m):
    """S[i, j] = sum over the disk rows of a[i + di, j - w .. j + w] for the
    centres with m <= i < rows - m and mw <= j < cols - mw (mw = max w = m),
    computed with row prefix sums; other entries are 0."""
    rows, cols = a.shape
    cs = np.zeros((rows, cols + 1), dtype=a.dtype)
    np.cumsum(a, axis=1, out=cs[:, 1:])
    out = np.zeros((rows, cols), dtype=a.dtype)
    ci = slice(m, rows - m)
    for k, wk in enumerate(w):
        di = k - m
        rs = cs[m + di:rows - m + di]
        out[ci, m:cols - m] += rs[:, m + wk + 1:cols - m + wk + 1] - rs[:, m - wk:cols - m - wk]
    return out


def _disk_sum_clipped(a, w, m):
    """Disk sums for every node, cells outside the grid ignored (zero pad)."""
    rows, cols = a.shape
    p = np.zeros((rows + 2 * m, cols + 2 * m), dtype=a.dtype)
    p[m:m + rows, m:m + cols] = a
    return _disk_sum(p, w, m)[m:m + rows, m:m + cols]


def classify(dem, hits, cell, radius=1.5, h_tol=0.30, slope_deg=10.0, c_req=1, margin=0.0):
    """Apply the hazard criteria to a DEM (NaN = no data).

    Returns (class_map uint8 bitmask, safe_map uint8 {0, 1, 255}, extra) with
    extra = {a, b, d (plane coefficients per fitting node, NaN elsewhere),
    slope_deg (per fitting node), height (feature height per cell),
    plane_valid (bool per node), fits (bool per node), m}."""
    dem = np.asarray(dem, dtype=np.float64)
    rows, cols = dem.shape
    w, m = _row_halfwidths(radius, cell)
    valid = np.isfinite(dem)
    v = valid.astype(np.float64)
    zz = np.where(valid, dem, 0.0)
    fits = np.zeros((rows, cols), dtype=bool)
    if rows > 2 * m and cols > 2 * m:
        fits[m:rows - m, m:cols - m] = True
    # moments in cell-index units about the grid origin, then shifted to the node
    I, J = np.mgrid[0:rows, 0:cols].astype(np.float64)
    S1 = _disk_sum(v, w, m)
    Sx = _disk_sum(v * J, w, m)
    Sy = _disk_sum(v * I, w, m)
    Sxx = _disk_sum(v * J * J, w, m)
    Syy = _disk_sum(v * I * I, w, m)
    Sxy = _disk_sum(v * I * J, w, m)
    Sz = _disk_sum(zz, w, m)
    Sxz = _disk_sum(zz * J, w, m)
    Syz = _disk_sum(zz * I, w, m)
    # central moments (offsets dx = J - j, dy = I - i), index units
    mx = Sx - J * S1
    my = Sy - I * S1
    mxx = Sxx - 2 * J * Sx + J * J * S1
    myy = Syy - 2 * I * Sy + I * I * S1
    mxy = Sxy - I * Sx - J * Sy + I * J * S1
    mxz = Sxz - J * Sz
    myz = Syz - I * Sz
    # 3x3 normal equations [[mxx, mxy, mx], [mxy, myy, my], [mx, my, S1]] by Cramer's rule
    c00 = myy * S1 - my * my
    c01 = mxy * S1 - my * mx
    c02 = mxy * my - myy * mx
    det = mxx * c00 - mxy * c01 + mx * c02
    scale = np.maximum(S1, 1.0) ** 3 * (m * m + 1.0) ** 2
    pv = fits & (S1 >= 3) & (np.abs(det) > 1e-9 * scale)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(pv, 1.0 / np.where(pv, det, 1.0), np.nan)
        ca = (mxz * c00 - mxy * (myz * S1 - my * Sz) + mx * (myz * my - myy * Sz)) * inv
        cb = (mxx * (myz * S1 - my * Sz) - mxz * c01 + mx * (mxy * Sz - myz * mx)) * inv
        cd = (mxx * (myy * Sz - myz * my) - mxy * (mxy * Sz - myz * mx) + mxz * c02) * inv
    coef = np.stack([ca, cb, cd], axis=-1)
    a = coef[..., 0] / cell          # per metre
    b = coef[..., 1] / cell
    d = coef[..., 2]
    slope = np.degrees(np.arctan(np.hypot(a, b)))
    # reference plane per cell: footprint at the clamped centre
    ci = np.clip(np.arange(rows), m, max(rows - 1 - m, m))
    cj = np.clip(np.arange(cols), m, max(cols - 1 - m, m))
    CI, CJ = np.meshgrid(ci, cj, indexing="ij")
    if rows > 2 * m and cols > 2 * m:
        ar, br, dr = a[CI, CJ], b[CI, CJ], d[CI, CJ]
        plane = ar * (J - CJ) * cell + br * (I - CI) * cell + dr
    else:
        plane = np.full((rows, cols), np.nan)
    height = dem - plane
    cls = np.zeros((rows, cols), dtype=np.uint8)
    with np.errstate(invalid="ignore"):
        cls |= np.where(height > h_tol, CLASS_ROCK, 0).astype(np.uint8)
        cls |= np.where(height < -h_tol, CLASS_HOLE, 0).astype(np.uint8)
        steep = fits & pv & (np.arctan(np.hypot(a, b)) > math.radians(slope_deg))
    cls |= np.where(steep, CLASS_SLOPE, 0).astype(np.uint8)
    low = ~valid
    if hits is not None:
        low |= np.asarray(hits) < c_req
    cls |= np.where(low, CLASS_LOWCONF, 0).astype(np.uint8)
    cls |= np.where(~fits, CLASS_OUTSIDE, 0).astype(np.uint8)
    # safe footprints
    haz = ((cls & (CLASS_ROCK | CLASS_HOLE | CLASS_LOWCONF)) != 0).astype(np.int64)
    if margin > 0:
        w2, m2 = _row_halfwidths(radius + margin, cell)
        nh = _disk_sum_clipped(haz, w2, m2)
    else:
        nh = _disk_sum(haz, w, m)
    with np.errstate(invalid="ignore"):
        ok_slope = np.arctan(np.hypot(a, b)) <= math.radians(slope_deg)
    safe = np.where(fits, np.where(pv & ok_slope & (nh == 0), SAFE_YES, SAFE_NO), SAFE_UNSCORED).astype(np.uint8)
    extra = {"a": np.where(fits, a, np.nan), "b": np.where(fits, b, np.nan), "d": np.where(fits, d, np.nan),
             "slope_deg": np.where(fits, slope, np.nan), "height": height, "plane_valid": pv,
             "fits": fits, "m": m}
    return cls, safe, extra


# ------------------------------------------------------------------ truth DEM
def _overlap_matrix(e_fine, e_dem):
    """Overlap lengths between fine intervals [e_fine[k], e_fine[k+1]] and DEM
    intervals [e_dem[i], e_dem[i+1]] -> (n_dem, n_fine)."""
    lo = np.maximum(e_dem[:-1, None], e_fine[None, :-1])
    hi = np.minimum(e_dem[1:, None], e_fine[None, 1:])
    return np.maximum(hi - lo, 0.0)


def truth_dem(hf, grid: Grid):
    """Area mean of the fine truth samples (each sample standing for its own
    cell) over each DEM cell: separable area weights, equal to the block mean
    when the fine cell divides the DEM cell and the grids align. Cells not
    wholly covered by the fine samples are NaN."""
    ex = hf.x0 + np.arange(hf.cols + 1) * hf.cell
    ey = hf.y0 + np.arange(hf.rows + 1) * hf.cell
    gx = grid.x0 + np.arange(grid.cols + 1) * grid.cell
    gy = grid.y0 + np.arange(grid.rows + 1) * grid.cell
    wx = _overlap_matrix(ex, gx)
    wy = _overlap_matrix(ey, gy)
    # keep only columns/rows that matter (speed)
    cx = np.nonzero(wx.any(axis=0))[0]
    cy = np.nonzero(wy.any(axis=0))[0]
    z = np.asarray(hf.z, dtype=np.float64)[np.ix_(cy, cx)]
    wx, wy = wx[:, cx], wy[:, cy]
    num = wy @ z @ wx.T
    area = np.outer(wy.sum(axis=1), wx.sum(axis=1))
    full = np.isclose(area, grid.cell * grid.cell, rtol=1e-9, atol=0)
    return np.where(full, num / np.where(area > 0, area, 1.0), np.nan)


def truth_maps(hf, grid: Grid, radius=1.5, h_tol=0.30, slope_deg=10.0):
    dem = truth_dem(hf, grid)
    cls, safe, _ = classify(dem, None, grid.cell, radius, h_tol, slope_deg)
    return dem, cls, safe


# ------------------------------------------------------------------ metrics
def metrics(est_safe, truth_safe):
    """Pixel-by-pixel scores on the safe-centre map over the nodes where
    truth is scored (truth != 255). Estimated 255 counts as hazardous."""
    est = np.asarray(est_safe)
    tru = np.asarray(truth_safe)
    scored = tru != SAFE_UNSCORED
    t_safe = scored & (tru == SAFE_YES)
    t_haz = scored & (tru == SAFE_NO)
    e_safe = est == SAFE_YES
    n = int(scored.sum())
    nh = int(t_haz.sum())
    ns = int(t_safe.sum())
    det = int((t_haz & ~e_safe).sum())
    sid = int((t_safe & e_safe).sum())
    fp = int((t_safe & ~e_safe).sum())
    fn = int((t_haz & e_safe).sum())
    pct = lambda a, b: 100.0 * a / b if b else float("nan")
    return {"scored": n, "truth_hazardous": nh, "truth_safe": ns,
            "hazards_detected_pct": pct(det, nh), "safe_identified_pct": pct(sid, ns),
            "false_positive_pct": pct(fp, n), "false_negative_pct": pct(fn, n),
            "false_positive": fp, "false_negative": fn}


def class_agreement(est_class, truth_class):
    """Per-cell agreement of the ROCK, HOLE and SLOPE bits over the cells
    where truth is not OUTSIDE: {label: {agree_pct, truth_n, est_n, both_n,
    recall_pct}}."""
    e = np.asarray(est_class)
    t = np.asarray(truth_class)
    sc = (t & CLASS_OUTSIDE) == 0
    n = int(sc.sum())
    out = {}
    for name, bit in (("rock", CLASS_ROCK), ("hole", CLASS_HOLE), ("slope", CLASS_SLOPE)):
        tb = ((t & bit) != 0) & sc
        eb = ((e & bit) != 0) & sc
        both = int((tb & eb).sum())
        agree = int(((tb == eb) & sc).sum())
        out[name] = {"agree_pct": 100.0 * agree / n if n else float("nan"),
                     "truth_n": int(tb.sum()), "est_n": int(eb.sum()), "both_n": both,
                     "recall_pct": 100.0 * both / tb.sum() if tb.sum() else float("nan")}
    return out


def site_truly_safe(site_xy, truth_safe, grid: Grid):
    """True per site when the truth safe-centre map is 1 at the node whose
    cell contains the site (x, y); sites off the grid are not safe."""
    xy = np.atleast_2d(np.asarray(site_xy, float))
    i, j = grid.ij(xy[:, 0], xy[:, 1])
    inside = (i >= 0) & (i < grid.rows) & (j >= 0) & (j < grid.cols)
    ts = np.asarray(truth_safe)
    res = np.zeros(xy.shape[0], dtype=bool)
    res[inside] = ts[i[inside], j[inside]] == SAFE_YES
    return res


def pose_error(est_pos, est_quat, true_pos, true_quat):
    """Position error (m, Euclidean) and attitude error (deg, rotation angle
    between the two attitudes), per pose."""
    dp = np.linalg.norm(np.asarray(est_pos, float) - np.asarray(true_pos, float), axis=-1)
    da = np.degrees(geo.quat_angle_between(est_quat, true_quat))
    return dp, da


def ground_error(est_pos, est_quat, true_pos, true_quat, dirs, ranges):
    """RMS horizontal distance between the ground points of the FPA pixels
    seen with the estimated and with the true pose, p = R (r d) + t, using
    each pixel's range r along its direction d for both poses (the range-based
    approximation of docs/accuracy.md). dirs (..., 3) sensor-frame unit
    directions, ranges the same leading shape; pixels with r <= 0 or NaN are
    skipped."""
    d = np.asarray(dirs, float).reshape(-1, 3)
    r = np.asarray(ranges, float).reshape(-1)
    ok = np.isfinite(r) & (r > 0)
    p_s = d[ok] * r[ok, None]
    pe = p_s @ geo.quat_to_rot(est_quat).T + np.asarray(est_pos, float)
    pt = p_s @ geo.quat_to_rot(true_quat).T + np.asarray(true_pos, float)
    dh = pe[:, :2] - pt[:, :2]
    return float(np.sqrt(np.mean(np.sum(dh * dh, axis=1)))) if ok.any() else float("nan")


def dem_error(est_dem, truth_dem_, mask=None):
    """RMS, mean (bias) and max |error| of est - truth over the cells where
    both are finite (and mask is true, if given); n = cells used."""
    e = np.asarray(est_dem, float) - np.asarray(truth_dem_, float)
    ok = np.isfinite(e)
    if mask is not None:
        ok &= np.asarray(mask, bool)
    if not ok.any():
        return {"rms": float("nan"), "bias": float("nan"), "max_abs": float("nan"), "n": 0}
    v = e[ok]
    return {"rms": float(np.sqrt(np.mean(v * v))), "bias": float(np.mean(v)),
            "max_abs": float(np.max(np.abs(v))), "n": int(v.size)}


def fn_split(est_safe, truth_safe, extra, cell, radius=1.5, h_tol=0.30, slope_deg=10.0, near_h_m=0.05,
             near_slope_deg=0.5):
    """False negatives split by how far the missed hazard exceeds its limit. For every false-negative node
    (truth-hazardous, labelled safe): the largest |feature height| of the truth ROCK / HOLE cells in its
    footprint and its truth slope (extra: the third output of classify on the truth DEM). Rock part: 'near'
    when that height is within near_h_m above h_tol (0.30-0.35 m), 'large' above; slope part: 'near' within
    near_slope_deg above slope_deg, 'steep' beyond. A node is 'large' when any of its reasons is large or
    steep, else 'near'. Counts, percentages of the scored nodes, and the largest missed height and slope."""
    est = np.asarray(est_safe)
    tru = np.asarray(truth_safe)
    scored = int(np.sum(tru != SAFE_UNSCORED))
    fn = (tru == 0) & (est == SAFE_YES)
    ii, jj = np.nonzero(fn)
    h = np.abs(np.asarray(extra["height"], float))
    h = np.where(np.isfinite(h) & (h > h_tol), h, 0.0)
    rows, cols = h.shape
    peak = np.zeros(ii.size)
    odi, odj, _ = footprint_offsets(radius, cell)
    for di, dj in zip(odi.tolist(), odj.tolist()):
        a, b = ii + di, jj + dj
        ok = (a >= 0) & (a < rows) & (b >= 0) & (b < cols)
        v = np.zeros(ii.size)
        v[ok] = h[a[ok], b[ok]]
        np.maximum(peak, v, out=peak)
    sl = np.asarray(extra["slope_deg"], float)[ii, jj] if ii.size else np.zeros(0)
    sl = np.where(np.isfinite(sl), sl, 0.0)
    rock = peak > h_tol
    rock_near = rock & (peak <= h_tol + near_h_m)
    rock_large = rock & (peak > h_tol + near_h_m)
    slope = sl > slope_deg
    slope_near = slope & (sl <= slope_deg + near_slope_deg)
    slope_steep = slope & (sl > slope_deg + near_slope_deg)
    large = rock_large | slope_steep
    other = ~rock & ~slope  # hazardous for another reason (no valid plane, no data in truth)

    def pct(n):
        return 100.0 * n / scored if scored else float("nan")
    out = {"near_h_m": near_h_m, "near_slope_deg": near_slope_deg, "false_negative": int(ii.size)}
    for name, sel in (("rock_near", rock_near), ("rock_large", rock_large), ("slope_near", slope_near),
                      ("slope_steep", slope_steep), ("near", ~large & ~other), ("large", large), ("other", other)):
        n = int(np.sum(sel))
        out[f"fn_{name}"] = n
        out[f"fn_{name}_pct"] = pct(n)
    out["max_missed_height_m"] = float(peak.max()) if ii.size and rock.any() else 0.0
    out["max_missed_slope_deg"] = float(sl[slope].max()) if slope.any() else 0.0
    return out
