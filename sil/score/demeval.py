"""DEM quality metrics against the simulator's truth (docs/accuracy.md).

- rms_error: RMS of (DEM - truth DEM) over cells with data and enough hits;
- rock_peaks: for each rock of the scenario in a size band, the peak height
  above the local ground seen in a DEM, relative to the same quantity in the
  truth DEM on the same grid (1.0 = fully recovered);
- flat_overshoot: on flat, rock-free ground, the largest deviation of the
  DEM from the truth DEM (the inverse filter's ringing bound).
"""
from __future__ import annotations

import numpy as np

from ..sim.grid import Grid


def valid_mask(dem: np.ndarray, hits: np.ndarray | None, min_hits: int = 3, border: int = 0) -> np.ndarray:
    m = np.isfinite(dem)
    if hits is not None:
        m &= hits >= min_hits
    if border > 0:
        m[:border] = False
        m[-border:] = False
        m[:, :border] = False
        m[:, -border:] = False
    return m


def rms_error(dem: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    """RMS of dem - truth over the cells of mask where the truth is defined (a map cell beyond the
    simulated terrain has a NaN truth: it is not scored)."""
    mask = mask & np.isfinite(truth)
    d = dem[mask].astype(np.float64) - truth[mask].astype(np.float64)
    return float(np.sqrt(np.mean(d * d))) if d.size else float("nan")


def _disc(grid: Grid, x: float, y: float, r: float):
    """Index arrays (rows, cols) of the cells whose centres lie within r of (x, y)."""
    i0 = max(int(np.floor((y - r - grid.y0) / grid.cell)), 0)
    i1 = min(int(np.ceil((y + r - grid.y0) / grid.cell)), grid.rows - 1)
    j0 = max(int(np.floor((x - r - grid.x0) / grid.cell)), 0)
    j1 = min(int(np.ceil((x + r - grid.x0) / grid.cell)), grid.cols - 1)
    if i1 < i0 or j1 < j0:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    ii, jj = np.mgrid[i0:i1 + 1, j0:j1 + 1]
    xc = grid.x0 + (jj + 0.5) * grid.cell
    yc = grid.y0 + (ii + 0.5) * grid.cell
    d = np.hypot(xc - x, yc - y)
    sel = d <= r
    return ii[sel], jj[sel], d[sel]


def rock_peaks(dems: dict, truth: np.ndarray, rocks: np.ndarray, grid: Grid, dmin: float = 0.45,
               dmax: float = 0.75, hmin: float = 0.2, margin: float = 3.0, isolation: float = 1.5) -> dict:
    """Peak recovery of isolated rocks with diameter in [dmin, dmax] and height >= hmin.

    For each rock: peak = max over the rock disc (radius D/2 + one cell) minus
    the median over the annulus [D, D + 0.6 m]; recovery = peak(DEM) /
    peak(truth DEM). Rocks with another rock of >= 0.2 m within `isolation`
    metres, or within `margin` of the grid edge, are skipped. Returns, per
    DEM name, the per-rock recoveries and their median, plus the count."""
    if rocks.size == 0:
        return {"n": 0}
    big = rocks[rocks[:, 2] >= 0.2]
    x1, y1 = grid.x0 + grid.cols * grid.cell, grid.y0 + grid.rows * grid.cell
    chosen = []
    for x, y, d, h in rocks:
        if not (dmin <= d <= dmax and h >= hmin):
            continue
        if x < grid.x0 + margin or x > x1 - margin or y < grid.y0 + margin or y > y1 - margin:
            continue
        near = np.hypot(big[:, 0] - x, big[:, 1] - y)
        if np.count_nonzero(near < isolation) > 1:
            continue
        chosen.append((x, y, d, h))
    out = {"n": len(chosen)}
    tpk = []
    for x, y, d, h in chosen:
        ii, jj, _ = _disc(grid, x, y, d / 2 + grid.cell)
        ai, aj, ad = _disc(grid, x, y, d + 0.6)
        ring = ad >= d
        tpk.append(float(np.max(truth[ii, jj]) - np.median(truth[ai[ring], aj[ring]])))
    out["truth_peak_m"] = tpk
    for name, dem in dems.items():
        rec = []
        for (x, y, d, h), tp in zip(chosen, tpk):
            ii, jj, _ = _disc(grid, x, y, d / 2 + grid.cell)
            ai, aj, ad = _disc(grid, x, y, d + 0.6)
            ring = ad >= d
            vals, gr = dem[ii, jj], dem[ai[ring], aj[ring]]
            if not np.all(np.isfinite(vals)) or not np.any(np.isfinite(gr)) or tp <= 0.05:
                rec.append(float("nan"))
                continue
            rec.append(float((np.max(vals) - np.nanmedian(gr)) / tp))
        r = np.array(rec)
        out[name] = {"recovery": rec, "median": float(np.nanmedian(r)) if np.any(np.isfinite(r)) else float("nan"),
                     "p10": float(np.nanpercentile(r, 10)) if np.any(np.isfinite(r)) else float("nan")}
    return out


def flat_overshoot(dem: np.ndarray, truth: np.ndarray, mask: np.ndarray, rocks: np.ndarray, grid: Grid,
                   window: int = 15, flat_tol: float = 0.01) -> dict:
    """Deviation of the DEM from truth on flat ground: cells whose truth
    neighbourhood (window x window cells) is planar within flat_tol RMS and
    holds no rock centre within 1 m. Returns the 99.9th percentile and the
    maximum of |DEM - truth| there."""
    t = truth.astype(np.float64)
    k = window // 2
    # local plane residual via moments of a box window (integral images)
    rows, cols = t.shape
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float64)

    def box(a):
        c = np.cumsum(np.cumsum(np.pad(a, ((1, 0), (1, 0))), 0), 1)
        s = np.full_like(a, np.nan)
        s[k:rows - k, k:cols - k] = (c[2 * k + 1:, 2 * k + 1:] - c[:rows - 2 * k, 2 * k + 1:]
                                     - c[2 * k + 1:, :cols - 2 * k] + c[:rows - 2 * k, :cols - 2 * k])
        return s

    n = float(window * window)
    # plane residual variance = var(z) - explained by x and y (uncorrelated over a square window)
    sz, szz = box(t), box(t * t)
    sx, sy = box(xx), box(yy)
    sxz, syz = box(xx * t), box(yy * t)
    sxx = box(xx * xx)
    varx = sxx / n - (sx / n) ** 2
    cov_xz = sxz / n - sx * sz / n ** 2
    cov_yz = syz / n - sy * sz / n ** 2
    varz = szz / n - (sz / n) ** 2
    resid = varz - cov_xz ** 2 / varx - cov_yz ** 2 / varx
    flat = np.isfinite(resid) & (resid < flat_tol ** 2) & mask
    if rocks.size:
        ri, rj = grid.ij(rocks[:, 0], rocks[:, 1])
        keep = (ri >= 0) & (ri < rows) & (rj >= 0) & (rj < cols) & (rocks[:, 2] >= 0.1)
        near = np.zeros_like(flat)
        rad = int(np.ceil(1.0 / grid.cell))
        for i, j in zip(ri[keep], rj[keep]):
            near[max(i - rad, 0):i + rad + 1, max(j - rad, 0):j + rad + 1] = True
        flat &= ~near
    d = np.abs(dem.astype(np.float64) - t)[flat]
    if d.size == 0:
        return {"cells": 0, "p999_m": float("nan"), "max_m": float("nan")}
    return {"cells": int(d.size), "p999_m": float(np.percentile(d, 99.9)), "max_m": float(d.max()),
            "rms_m": float(np.sqrt(np.mean(d * d)))}
