"""Truth in the map frame (docs/accuracy.md): the flight software anchors its map on the first frame's
navigation prior, so the truth a run is scored against is the scenario's truth moved by that anchor's
error, E = T_est,0 T_true,0^-1."""
from __future__ import annotations

import numpy as np

from ..sim import geometry as geo
from ..sim import hazards


def anchor_transform(sc, poses: np.ndarray, anchor=None):
    """The map frame is anchored on the first frame, so it is the true frame moved by
    E = T_est,0 T_true,0^-1: p_map = E_R p_L + E_t. T_est,0 is the flight's re-anchored pose of frame 0
    (anchor: [x, y, z, qw, qx, qy, qz], where the finished map holds frame 0; the ANCHOR telemetry,
    docs/icd.md) when the run gives one, else the first frame's pose as reported (its prior)."""
    a = np.asarray(poses[0] if anchor is None else anchor, float)
    e_r = geo.quat_to_rot(a[3:]) @ geo.quat_to_rot(sc.truth_quat[0]).T
    return e_r, a[:3] - e_r @ np.asarray(sc.truth_pos[0], float)


def anchor_offset(sc, poses: np.ndarray, anchor=None) -> np.ndarray:
    """Where the map frame puts the landing-site origin: E(0) = E_t."""
    return anchor_transform(sc, poses, anchor)[1]


def truth_dem_in_map_frame(sc, e_r: np.ndarray, e_t: np.ndarray) -> np.ndarray:
    """The truth terrain as the map frame holds it, p_map = E_R p_L + E_t, averaged onto the flight
    grid: each cell the mean of 2 x 2 sub-samples of the fine truth surface moved by E (for each
    sub-sample point (x, y) of the map grid, the point of the truth surface that E puts above it,
    found by fixed-point iteration). Cells whose sub-samples leave the fine terrain are NaN. With
    E a pure translation this is the area mean of truth_dem on the shifted grid."""
    g = sc.grid
    hf = sc.terrain_model().fine
    q = g.cell / 4.0
    xs = g.x0 + (np.arange(g.cols) + 0.5) * g.cell
    ys = g.y0 + (np.arange(g.rows) + 0.5) * g.cell
    acc = np.zeros((g.rows, g.cols))
    bad = np.zeros((g.rows, g.cols), dtype=bool)
    rt = np.asarray(e_r, float).T
    for dy in (-q, q):
        for dx in (-q, q):
            xm, ym = np.meshgrid(xs + dx, ys + dy)
            # start: E's translation only
            xl, yl = xm - e_t[0], ym - e_t[1]
            for _ in range(4):
                zl = hf.height(xl, yl)
                pm_x = e_r[0, 0] * xl + e_r[0, 1] * yl + e_r[0, 2] * zl + e_t[0]
                pm_y = e_r[1, 0] * xl + e_r[1, 1] * yl + e_r[1, 2] * zl + e_t[1]
                ex, ey = pm_x - xm, pm_y - ym
                xl = xl - (rt[0, 0] * ex + rt[0, 1] * ey)
                yl = yl - (rt[1, 0] * ex + rt[1, 1] * ey)
            zl = hf.height(xl, yl)
            acc += e_r[2, 0] * xl + e_r[2, 1] * yl + e_r[2, 2] * zl + e_t[2]
            bad |= ~hf.inside(xl, yl)
    return np.where(bad, np.nan, acc / 4.0).astype(np.float32)


def truth_in_map_frame(sc, poses, with_extra=False, anchor=None):
    """Truth DEM and maps on the flight grid in the map frame (anchor_transform); with_extra: also the
    classification's per-cell heights and per-node slopes (sil.truth.classify's third output)."""
    e_r, e_t = anchor_transform(sc, poses, anchor)
    dem = truth_dem_in_map_frame(sc, e_r, e_t)
    g, h = sc.grid, sc.haa
    cls, safe, extra = hazards.classify(dem, None, g.cell, float(h["radius"]), float(h["h_tol"]), float(h["slope_deg"]))
    return (dem, cls, safe, extra) if with_extra else (dem, cls, safe)
