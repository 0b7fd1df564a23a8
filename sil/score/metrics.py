"""Scores of a run against the scenario's truth (docs/accuracy.md): the hazard metrics of the safe-centre
map, the class agreement, the landing sites, the pose errors and the DEM error; `score` computes them all
for one run. PAPER: the figures the runs are set beside."""
from __future__ import annotations

import numpy as np

from ..sim import geometry as geo
from ..sim import hazards
from ..sim.grid import Grid
from ..sim.hazards import (CLASS_HOLE, CLASS_OUTSIDE, CLASS_ROCK, CLASS_SLOPE, SAFE_NO, SAFE_UNSCORED, SAFE_YES,
                           footprint_offsets)
from . import demeval
from .truth import anchor_offset, anchor_transform, truth_in_map_frame

# The paper's figures (design brief section 1): the simulated lunar descent, and the gantry hazard
# field's "100 % correct pixel classification"
PAPER = {"hazards_detected_pct": 98.6, "safe_identified_pct": 99.7, "false_positive_pct": 0.05,
         "false_negative_pct": 0.01}
PAPER_GANTRY = {"hazards_detected_pct": 100.0, "safe_identified_pct": 100.0, "false_positive_pct": 0.0,
                "false_negative_pct": 0.0}


def paper_figures(kind: str) -> dict:
    """The paper's figures for a scenario kind."""
    return PAPER_GANTRY if kind == "gantry" else PAPER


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


def class_detection(est_class, truth_class):
    """The paper's pixel-by-pixel hazard classification: for each of the ROCK, HOLE and SLOPE bits, over the
    cells where truth is not OUTSIDE, the truth cells of that class, how many of them the flight labelled
    with it (detected, % of the truth cells) and the false alarms (cells the flight labelled with it that
    truth does not have, also as % of the scored cells truth does not label with it). A cell counts for
    each bit it carries (a rock on a slope is a rock cell and a slope cell)."""
    e = np.asarray(est_class)
    t = np.asarray(truth_class)
    if e.shape != t.shape:
        raise ValueError(f"class maps of different shapes {e.shape} and {t.shape}")
    scored = (t & CLASS_OUTSIDE) == 0
    n = int(scored.sum())
    out = {"scored_cells": n}
    for name, bit in (("rock", CLASS_ROCK), ("hole", CLASS_HOLE), ("slope", CLASS_SLOPE)):
        tb = ((t & bit) != 0) & scored
        eb = ((e & bit) != 0) & scored
        nt = int(tb.sum())
        det = int((tb & eb).sum())
        fa = int((eb & ~tb).sum())
        out[name] = {"truth_cells": nt, "detected_cells": det,
                     "detected_pct": 100.0 * det / nt if nt else float("nan"),
                     "false_alarm_cells": fa,
                     "false_alarm_pct": 100.0 * fa / (n - nt) if n - nt else float("nan")}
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


def ground_error(est_pos, est_quat, true_pos, true_quat, dirs, ranges, to_map=None):
    """RMS horizontal distance between the ground points of the FPA pixels
    seen with the estimated and with the true pose, p = R (r d) + t, using
    each pixel's range r along its direction d for both poses (the range-based
    approximation of docs/accuracy.md). dirs (..., 3) sensor-frame unit
    directions, ranges the same leading shape; pixels with r <= 0 or NaN are
    skipped. to_map: (E_R, E_t), the true points moved into the map frame
    first, p_map = E_R p_L + E_t (the error relative to the anchor)."""
    d = np.asarray(dirs, float).reshape(-1, 3)
    r = np.asarray(ranges, float).reshape(-1)
    ok = np.isfinite(r) & (r > 0)
    p_s = d[ok] * r[ok, None]
    pe = p_s @ geo.quat_to_rot(est_quat).T + np.asarray(est_pos, float)
    pt = p_s @ geo.quat_to_rot(true_quat).T + np.asarray(true_pos, float)
    if to_map is not None:
        pt = pt @ to_map[0].T + to_map[1]
    dh = pe[:, :2] - pt[:, :2]
    return float(np.sqrt(np.mean(np.sum(dh * dh, axis=1)))) if ok.any() else float("nan")


def relative_ground_errors(sc, poses: np.ndarray, dirs: np.ndarray, anchor=None) -> np.ndarray:
    """Per frame: ground_error with the true pose carried into the map frame
    (E = T_est,0 T_true,0^-1, anchor_transform): the registration error relative to the anchor."""
    e = anchor_transform(sc, poses, anchor)
    return np.array([ground_error(poses[k, :3], poses[k, 3:], sc.truth_pos[k], sc.truth_quat[k], dirs, sc.range[k],
                                  to_map=e) for k in range(sc.n_frames)])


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


def score(sc, maps: dict, poses: np.ndarray, sites: list, min_hits: int, frame: str = "map", anchor=None) -> dict:
    """Scores against truth. frame 'map' (default): truth is expressed in the
    map frame, which the flight software anchors on the first frame's prior
    (docs/accuracy.md); 'landing': truth as generated, in L, so the anchor
    error of the navigation prior counts as map error. min_hits: the DEM cells
    scored have at least this many hits (the flight's c_req). The truth
    safe-centre map scored against is returned as '_truth_safe_map' (for the
    figures; not a metric). anchor: the flight's re-anchored pose of frame 0 (anchor_transform), which
    defines the map frame when given."""
    h = sc.haa
    if frame == "map":
        t_dem, t_cls, t_safe, t_extra = truth_in_map_frame(sc, poses, with_extra=True, anchor=anchor)
    else:
        t_dem, t_cls, t_safe = sc.truth_dem, sc.truth_class, sc.truth_safe
        t_extra = hazards.classify(t_dem, None, sc.grid.cell, float(h["radius"]), float(h["h_tol"]),
                                   float(h["slope_deg"]))[2]
    m = dict(metrics(maps["safe"], t_safe))
    # FN by how far the missed hazard exceeds its limit (rocks 0.30-0.35 m vs larger, slopes within 0.5 deg)
    m["fn_split"] = fn_split(maps["safe"], t_safe, t_extra, sc.grid.cell, float(h["radius"]), float(h["h_tol"]),
                             float(h["slope_deg"]))
    m["score_frame"] = frame
    m["_truth_safe_map"] = t_safe
    m["anchor_offset_m"] = [float(v) for v in anchor_offset(sc, poses, anchor)]
    if frame == "map":
        m["landing_frame_metrics"] = metrics(maps["safe"], sc.truth_safe)
    m["class_agreement"] = class_agreement(maps["class"], t_cls)
    m["class_detection"] = class_detection(maps["class"], t_cls)
    m.update(site_scores(sc, sites, t_safe))
    m.update(pose_scores(sc, poses, anchor))
    m.update(dem_scores(maps, t_dem, min_hits))
    return m


def site_clearance(site_xy, truth_safe, grid: Grid):
    """Per site, the distance (m) from the site to the nearest centre of a truth-unsafe node (truth safe-centre
    map SAFE_NO: a footprint there fits but is not safe); inf when the map has none."""
    xy = np.atleast_2d(np.asarray(site_xy, float))
    ii, jj = np.nonzero(np.asarray(truth_safe) == SAFE_NO)
    if ii.size == 0:
        return np.full(xy.shape[0], np.inf)
    xs = grid.x0 + (jj + 0.5) * grid.cell
    ys = grid.y0 + (ii + 0.5) * grid.cell
    return np.array([float(np.sqrt(np.min((xs - x) ** 2 + (ys - y) ** 2))) for x, y in xy])


def site_scores(sc, sites: list, t_safe) -> dict:
    """Whether each chosen site is truly safe (the truth safe-centre map at the site's cell), and its clearance
    to the nearest truth-unsafe centre (issue 15: at least 0.5 m for the top site)."""
    xy = np.array([[s["x"], s["y"]] for s in sites]) if sites else np.zeros((0, 2))
    safe = site_truly_safe(xy, t_safe, sc.grid) if len(xy) else np.zeros(0, bool)
    clr = site_clearance(xy, t_safe, sc.grid) if len(xy) else np.zeros(0)
    return {"sites_truly_safe": [bool(v) for v in safe], "top_site_truly_safe": bool(safe[0]) if len(safe) else False,
            "n_sites": len(sites), "site_clearance_m": [float(v) if np.isfinite(v) else None for v in clr],
            "top_site_clearance_m": float(clr[0]) if len(clr) and np.isfinite(clr[0]) else None}


def pose_scores(sc, poses: np.ndarray, anchor=None) -> dict:
    """Pose errors of a run: absolute (ground, position, attitude) and relative to the anchor (the
    re-anchored map frame when anchor is given; then also, as *_prior_anchor, relative to the first frame's
    prior, which is what the map frame was before the re-anchoring)."""
    dirs = sc.pixel_dirs()
    g_err, p_err, a_err = [], [], []
    for k in range(sc.n_frames):
        g_err.append(ground_error(poses[k, :3], poses[k, 3:], sc.truth_pos[k], sc.truth_quat[k], dirs,
                                  sc.range[k]))
        dp, da = pose_error(poses[k, :3], poses[k, 3:], sc.truth_pos[k], sc.truth_quat[k])
        p_err.append(float(dp))
        a_err.append(float(da))
    g = np.array(g_err)
    m = {"pose_error_ground_rms_m": float(np.sqrt(np.nanmean(g * g))),
         "pose_error_pos_rms_m": float(np.sqrt(np.mean(np.square(p_err)))),
         "pose_error_att_rms_deg": float(np.sqrt(np.mean(np.square(a_err))))}
    # relative to the first frame (the map is anchored on the first frame's prior): the ground
    # points of frame k with the flight pose against the truth moved into the map frame
    # the same in units of each frame's pixel footprint (median range / focal length in pixels):
    # the "0.1 pixel footprint on the ground"
    fp = np.array([float(np.median(r[r > 0])) if np.any(r > 0) else np.nan for r in sc.range]) / float(sc.sensor["f"])
    for suffix, a in (("", anchor), ("_prior_anchor", None)):
        if suffix and anchor is None:
            break
        rel = relative_ground_errors(sc, poses, dirs, a)
        m[f"pose_error_rel_ground_rms_m{suffix}"] = float(np.sqrt(np.nanmean(rel * rel)))
        m[f"pose_error_rel_ground_max_m{suffix}"] = float(np.nanmax(rel))
        m[f"pose_error_rel_ground_px_rms{suffix}"] = float(np.sqrt(np.nanmean((rel / fp) ** 2)))
    return m


def dem_scores(maps: dict, t_dem, min_hits: int) -> dict:
    """RMS error of the DEM before and after the filter over the cells with min_hits, and that coverage."""
    mask = demeval.valid_mask(maps["dem"], maps["confidence"], min_hits=int(min_hits))
    return {"dem_rms_error_m": demeval.rms_error(maps["dem"], t_dem, mask),
            "dem_raw_rms_error_m": demeval.rms_error(maps["dem_raw"], t_dem, mask),
            "dem_coverage_pct": 100.0 * float(mask.mean())}
