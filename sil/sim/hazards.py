"""The hazard criteria (design brief section 4, shared with the flight code) applied to a DEM: the
reference HAA in numpy, and the truth DEM and maps of a scenario (its fine surface on the flight grid)."""
from __future__ import annotations

import math

import numpy as np

from .grid import Grid

CLASS_CLEAR = 0
CLASS_ROCK = 1
CLASS_HOLE = 2
CLASS_SLOPE = 4
CLASS_LOWCONF = 8
CLASS_OUTSIDE = 16

SAFE_NO = 0
SAFE_YES = 1
SAFE_UNSCORED = 255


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
    fits = np.zeros((rows, cols), dtype=bool)
    if rows > 2 * m and cols > 2 * m:
        fits[m:rows - m, m:cols - m] = True
    a, b, d, pv = _node_planes(dem, valid, fits, w, m, cell)
    height = dem - _reference_plane(a, b, d, m, cell)
    cls = _class_map(height, a, b, pv, valid, fits, hits, h_tol, slope_deg, c_req)
    safe = _safe_map(cls, a, b, pv, fits, w, m, radius, margin, cell, slope_deg)
    slope = np.degrees(np.arctan(np.hypot(a, b)))
    extra = {"a": np.where(fits, a, np.nan), "b": np.where(fits, b, np.nan), "d": np.where(fits, d, np.nan),
             "slope_deg": np.where(fits, slope, np.nan), "height": height, "plane_valid": pv,
             "fits": fits, "m": m}
    return cls, safe, extra


def _node_planes(dem, valid, fits, w, m, cell):
    """Least-squares plane z = a x + b y + d over the footprint of every node (a, b per metre, d at the
    node), from disk sums of the moments; pv: the node has a plane (at least 3 cells, well conditioned)."""
    rows, cols = dem.shape
    v = valid.astype(np.float64)
    zz = np.where(valid, dem, 0.0)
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
    return coef[..., 0] / cell, coef[..., 1] / cell, coef[..., 2], pv


def _reference_plane(a, b, d, m, cell):
    """Reference plane per cell: the plane of the footprint at the clamped centre."""
    rows, cols = a.shape
    if not (rows > 2 * m and cols > 2 * m):
        return np.full((rows, cols), np.nan)
    I, J = np.mgrid[0:rows, 0:cols].astype(np.float64)
    ci = np.clip(np.arange(rows), m, max(rows - 1 - m, m))
    cj = np.clip(np.arange(cols), m, max(cols - 1 - m, m))
    CI, CJ = np.meshgrid(ci, cj, indexing="ij")
    ar, br, dr = a[CI, CJ], b[CI, CJ], d[CI, CJ]
    return ar * (J - CJ) * cell + br * (I - CI) * cell + dr


def _class_map(height, a, b, pv, valid, fits, hits, h_tol, slope_deg, c_req):
    """Classification bitmask per cell: ROCK / HOLE (feature height beyond h_tol), SLOPE, LOWCONF, OUTSIDE."""
    cls = np.zeros(height.shape, dtype=np.uint8)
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
    return cls


def _safe_map(cls, a, b, pv, fits, w, m, radius, margin, cell, slope_deg):
    """Safe-centre map: a node with a plane within the slope limit and no ROCK, HOLE or LOWCONF cell in its
    footprint (grown by margin) is safe; nodes whose footprint leaves the grid are unscored."""
    haz = ((cls & (CLASS_ROCK | CLASS_HOLE | CLASS_LOWCONF)) != 0).astype(np.int64)
    if margin > 0:
        w2, m2 = _row_halfwidths(radius + margin, cell)
        nh = _disk_sum_clipped(haz, w2, m2)
    else:
        nh = _disk_sum(haz, w, m)
    with np.errstate(invalid="ignore"):
        ok_slope = np.arctan(np.hypot(a, b)) <= math.radians(slope_deg)
    return np.where(fits, np.where(pv & ok_slope & (nh == 0), SAFE_YES, SAFE_NO), SAFE_UNSCORED).astype(np.uint8)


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

