"""Run a scenario end to end through the flight software and score it.

python -m sil run --scenario FILE | --kind lunar|gantry [--seed N]
                  --link serial|can|inproc --out DIR [--realtime] [--poses prior|truth]

The flight software is either the `hda_fsw` process behind a serial (COBS)
or CAN (SLCAN + ISO-TP) link on a pseudo-terminal, or the same library
in-process through ctypes (`inproc`). Frames cross the link as 16-bit range
counts; the in-process path feeds the library exactly the floats the flight
process decodes (sil.link.msg.counts_to_float), so all three give the same
maps bit for bit. Writes DIR/metrics.json, DIR/report.md and PNG figures.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from . import demeval, fswlib
from . import faults as faults_mod
from . import scenario as scn
from . import truth as tr
from .link import msg
from .link.client import default_scale

# The paper's figures (design brief section 1): the simulated lunar descent, and the gantry hazard
# field's "100 % correct pixel classification"
PAPER = {"hazards_detected_pct": 98.6, "safe_identified_pct": 99.7, "false_positive_pct": 0.05,
         "false_negative_pct": 0.01}
PAPER_GANTRY = {"hazards_detected_pct": 100.0, "safe_identified_pct": 100.0, "false_positive_pct": 0.0,
                "false_negative_pct": 0.0}


def paper_figures(kind: str) -> dict:
    """The paper's figures for a scenario kind."""
    return PAPER_GANTRY if kind == "gantry" else PAPER

# Flight configuration used by the runs: hda_config_default() plus these
# (docs/algorithms.md explains each choice).
FLIGHT_OVERRIDES: dict = {}
# Flight HAA parameters beyond the scenario's criteria (radius, h_tol, slope): the same for every
# scenario kind. h_tol_psf 2 makes the flight derive its elevation tolerance, margin and slope
# tolerance onboard from the design-reference hazard (a rock h_tol high, height / diameter
# HDA_HAA_REF_HD_RATIO, flagged with probability HDA_HAA_DETECT_PROB) and the finished map's own PSF
# and per-cell noise (docs/algorithms.md, "Operating point from a detection requirement"); the harness
# only selects that policy. margin_m is an extra allowance added onboard (none).
FLIGHT_HAA = {"c_req": 2, "step": 1, "margin_m": 0.0, "h_tol_psf": 2, "divert_max_m": 30.0, "n_sites": 5}
# No per-kind settings (issue 15): kept as empty tables for callers that still pass a kind.
FLIGHT_HAA_KIND: dict = {"lunar": {}, "gantry": {}}
FLIGHT_SLOPE_MARGIN_DEG: dict = {"lunar": 0.0, "gantry": 0.0}


def flight_config(sc, overrides=None) -> dict:
    """Configuration dict (sil.link.msg layout) for a scenario."""
    s, g = sc.sensor, sc.meta["grid"]
    cfg = {"sensor": dict(cols=int(s["cols"]), rows=int(s["rows"]), f=float(s["f"]), cx=float(s["cx"]),
                          cy=float(s["cy"]), range_min=1.0, range_max=float(s["range_max_m"]),
                          beam_sigma_px=float(s["beam_sigma_px"])),
           "grid": dict(x0=float(g["x0"]), y0=float(g["y0"]), cell=float(g["cell"]), rows=int(g["rows"]),
                        cols=int(g["cols"]))}
    for key, val in {**FLIGHT_OVERRIDES, **(overrides or {})}.items():
        grp, _, name = key.partition(".")
        cfg.setdefault(grp, {})[name] = val
    return msg.merge_config(cfg)


def haa_params(sc, last_pos, last_quat, extra=None) -> dict:
    h = sc.haa
    kind = sc.kind
    slope = float(h["slope_deg"]) - FLIGHT_SLOPE_MARGIN_DEG.get(kind, 0.0)
    p = dict(radius_m=float(h["radius"]), h_tol_m=float(h["h_tol"]), slope_tol_rad=math.radians(slope),
             vehicle_pos=tuple(float(v) for v in last_pos), vehicle_att=tuple(float(v) for v in last_quat))
    p.update(FLIGHT_HAA)
    p.update(FLIGHT_HAA_KIND.get(kind, {}))
    p.update(extra or {})
    return p


class InprocFlight:
    """The flight library in this process (ctypes), with the FswClient's interface."""

    link = "inproc"

    def __init__(self):
        self.fsw = None

    def configure(self, cfg: dict):
        c = fswlib.default_config()
        fswlib.apply_overrides(c, {f"{grp}.{k}": v for grp, fields in cfg.items() for k, v in fields.items()})
        self.fsw = fswlib.Fsw(c)

    def push_frame(self, number, time_s, ranges_f32, prior, flags=None):
        r = self.fsw.push_frame(number, time_s, ranges_f32, flags, prior[:3], prior[3:])
        return {"status": r.status, "t": tuple(r.pos), "q": tuple(r.quat), "reg_status": r.reg_status,
                "degenerate_dirs": r.degenerate_dirs, "iterations": r.iterations,
                "residual_rms_m": r.residual_rms_m, "inlier_frac": r.inlier_frac, "px_used": r.px_used,
                "px_outlier": r.px_outlier, "cov": r.cov}

    def finish_dem(self):
        self.fsw.finish_dem()

    def run_haa(self, params: dict):
        from . import haa_binding as hb
        kw = dict(params)
        res = self.fsw.run_haa(hb.make_params(**kw))
        return res

    def download_map(self, name):
        return {"dem": self.fsw.dem, "dem_raw": self.fsw.dem_raw, "confidence": self.fsw.confidence,
                "class": self.fsw.class_map, "safe": self.fsw.safe_map}[name]()

    def status(self):
        return {}

    def close(self):
        self.fsw = None


def open_flight(link: str, exe=None):
    if link == "inproc":
        return InprocFlight()
    if link == "pil":  # the bare-metal image under qemu, over the serial link (sil/pil.py, issue 18)
        from .pil import PilClient
        return PilClient()
    from .link.client import FswClient
    return FswClient(link=link, exe=exe)


def wire_ranges(rng: np.ndarray):
    """Range counts and scale as the link carries them, and the floats the FSW decodes."""
    scale = default_scale(rng, msg.RANGE_U16)
    counts = msg.quantise(rng, scale, msg.RANGE_U16)
    return counts, scale, msg.counts_to_float(counts, scale)


def realtime_figures(latency_s: np.ndarray, period_s: float) -> dict:
    """Real-time figures of a paced run from each frame's latency (pose arrival - slot start).

    A frame misses its slot when its pose arrives after the next frame's slot start (latency >
    period); frames_backlog_over_1 counts those later than two periods, which a one-frame input
    buffer would no longer absorb (the backlog exceeded one frame)."""
    lat = 1e3 * np.asarray(latency_s, dtype=float)
    per = 1e3 * period_s
    late = lat[lat > per] - per
    return {"latency_p50_ms": float(np.percentile(lat, 50)), "latency_p95_ms": float(np.percentile(lat, 95)),
            "latency_max_ms": float(lat.max()), "margin_p50_ms": float(per - np.percentile(lat, 50)),
            "missed_slots": int(late.size), "worst_late_ms": float(late.max()) if late.size else 0.0,
            "frames_backlog_over_1": int(np.count_nonzero(lat > 2.0 * per)),
            "missed_slot_frames": [int(k) for k in np.flatnonzero(lat > per)],
            "latency_ms": [round(float(v), 3) for v in lat]}


def _sites_list(res) -> list:
    sites = res["sites"] if isinstance(res, dict) else res
    out = []
    for s in sites:
        out.append({k: (float(v) if isinstance(v, (float, np.floating)) else int(v)) for k, v in s.items()})
    return out


def run_scenario(sc, link="inproc", out_dir=None, realtime=False, poses="prior", config_overrides=None,
                 haa_extra=None, progress=True, figures=True, exe=None, faults=None, log=print) -> dict:
    """Stream a scenario through the flight software; returns the metrics dict."""
    cfg = flight_config(sc, config_overrides)
    fl = open_flight(link, exe)
    fi = faults_mod.Injector(faults, link, sc) if faults else None  # FAULTS (sil/faults.py)
    n = sc.n_frames
    rate = float(sc.meta.get("rate_hz", 30.0)) / float(sc.meta.get("stride", 1))
    period = 1.0 / rate if rate > 0 else 0.0
    poses_out = np.zeros((n, 7))
    reg_status = np.zeros(n, dtype=int)
    frame_status = np.zeros(n, dtype=int)
    latency = np.zeros(n)  # realtime: pose arrival - the frame's slot start, s
    try:
        fi.configure(fl, cfg) if fi else fl.configure(cfg)  # FAULTS: invalid configurations first
        it = range(n)
        if progress:
            from tqdm import tqdm
            it = tqdm(it, desc=f"{sc.kind} frames ({link})", unit="frame", leave=False)
        t_start = time.perf_counter()
        for k in it:
            # realtime: frame k exists at its slot start (the sensor does not wait); a frame sent
            # after its slot because the previous one overran waits in the input buffer, and that
            # wait counts in its latency
            slot = t_start + k * period
            if realtime:
                now = time.perf_counter()
                if now < slot:
                    time.sleep(slot - now)
            if poses == "truth":
                prior = tuple(sc.truth_pos[k]) + tuple(sc.truth_quat[k])
            else:
                prior = tuple(sc.prior_pos[k]) + tuple(sc.prior_quat[k])
            counts, scale, rngf = wire_ranges(sc.range[k])
            if fi is not None:  # FAULTS: lost / faulted frames; None = no pose came back (prior kept)
                r = fi.push_frame(fl, k, sc.range[k], sc.flags[k], prior, float(sc.t[k]), wire_ranges) or \
                    {"t": prior[:3], "q": prior[3:], "reg_status": -1, "status": -1}
            elif link == "inproc":
                r = fl.push_frame(k + 1, float(sc.t[k]), rngf, prior, sc.flags[k])
            else:
                r = fl.push_frame(k + 1, float(sc.t[k]), counts, prior, flags=sc.flags[k], scale=scale)
            latency[k] = time.perf_counter() - slot
            poses_out[k, :3] = r["t"]
            poses_out[k, 3:] = r["q"]
            reg_status[k] = r["reg_status"]
            frame_status[k] = r["status"]
        t_frames = time.perf_counter() - t_start
        if fi is not None:  # FAULTS: delayed packets out, poses of the frames without one
            fi.flush(fl, poses_out)
        t0 = time.perf_counter()
        fl.finish_dem()
        t_finish = time.perf_counter() - t0
        params = haa_params(sc, poses_out[-1, :3], poses_out[-1, 3:], haa_extra)
        t0 = time.perf_counter()
        haa_res = fi.run_haa(fl, params) if fi else fl.run_haa(params)  # FAULTS: oversize footprint first
        t_haa = time.perf_counter() - t0
        t0 = time.perf_counter()
        maps = {name: fl.download_map(name) for name in ("dem", "dem_raw", "confidence", "class", "safe")}
        t_downlink = time.perf_counter() - t0
        status = fl.status()
        fault_rep = fi.report(fl) if fi else None  # FAULTS: what was injected, what the FSW reported
    finally:
        fl.close()
    sites = _sites_list(haa_res)
    m = score(sc, maps, poses_out, sites)
    truth_safe_map = m.pop("_truth_safe_map")
    m.update({"link": link, "frames": int(n), "frames_per_s": n / t_frames if t_frames > 0 else float("nan"),
              "frame_period_ms": 1e3 * period, "time_frames_s": t_frames, "time_finish_dem_s": t_finish,
              "time_haa_s": t_haa, "time_downlink_s": t_downlink, "realtime": bool(realtime),
              **(realtime_figures(latency, period) if realtime else {}),
              "reg_status_counts": {fswlib.REG_STATUS_NAMES[i]: int(np.sum(reg_status == i)) for i in range(4)},
              "frame_errors": int(np.sum(frame_status < 0)), "poses": poses,
              "scenario": {"kind": sc.kind, "seed": int(sc.seed), "path": str(getattr(sc, "path", ""))},
              "haa": {k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items()},
              "sites": sites, "link_status": status,
              "h_tol_used_m": float(haa_res.get("h_tol_used_m", float("nan"))) if isinstance(haa_res, dict)
              else float("nan"),
              "operating_point": operating_point(haa_res, params)})
    if fault_rep is not None:  # FAULTS
        m["faults"] = fault_rep
    if hasattr(fl, "pil_metrics"):  # PIL: AArch64 instruction counts of the library calls
        m.update(fl.pil_metrics())
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "maps.npz", poses=poses_out, **maps)
        (out / "metrics.json").write_text(json.dumps(_jsonable(m), indent=2, sort_keys=True) + "\n")
        if figures:
            from . import runplots
            m["figures"] = runplots.plot_run(sc, maps, sites, out, truth_safe=truth_safe_map)
        (out / "report.md").write_text(report_md(m))
    return m


OP_FIELDS = ("h_tol_used_m", "margin_used_m", "slope_tol_used_rad", "p_detect", "ref_peak_m", "sigma_dem_m",
             "sigma_dem_p50_m", "sigma_slope_rad", "op_met")


def operating_point(haa_res, params) -> dict:
    """The operating point the flight applied, as its result reports it. Over the serial and CAN links the
    SITES telemetry carries only h_tol_used_m (docs/icd.md); the other fields are then None."""
    r = haa_res if isinstance(haa_res, dict) else {}
    op = {k: (float(r[k]) if k in r else None) for k in OP_FIELDS}
    if op["slope_tol_used_rad"] is not None:
        op["slope_tol_used_deg"] = math.degrees(op["slope_tol_used_rad"])
    if op["sigma_slope_rad"] is not None:
        op["sigma_slope_deg"] = math.degrees(op["sigma_slope_rad"])
    op["op_met"] = bool(op["op_met"]) if op["op_met"] is not None else None
    op["policy"] = {0: "as given", 1: "PSF-compensated h_tol", 2: "requirement-derived"}.get(int(params.get("h_tol_psf", 0)))
    return op


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        return float(o) if math.isfinite(o) else None
    return o


def anchor_transform(sc, poses: np.ndarray):
    """The map frame is anchored on the first frame's (prior) pose, so it is
    the true frame moved by E = T_est,0 T_true,0^-1: p_map = E_R p_L + E_t."""
    from . import geometry as geo
    e_r = geo.quat_to_rot(poses[0, 3:]) @ geo.quat_to_rot(sc.truth_quat[0]).T
    return e_r, poses[0, :3] - e_r @ np.asarray(sc.truth_pos[0], float)


def anchor_offset(sc, poses: np.ndarray) -> np.ndarray:
    """Where the map frame puts the landing-site origin: E(0) = E_t."""
    return anchor_transform(sc, poses)[1]


def relative_ground_errors(sc, poses: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Per frame: RMS horizontal distance between each pixel's ground point seen
    with the flight pose and with the true pose carried into the map frame
    (E = T_est,0 T_true,0^-1): the registration error relative to the anchor."""
    from . import geometry as geo
    e_r, e_t = anchor_transform(sc, poses)
    d = np.asarray(dirs, float).reshape(-1, 3)
    out = np.full(sc.n_frames, np.nan)
    for k in range(sc.n_frames):
        r = np.asarray(sc.range[k], float).reshape(-1)
        ok = np.isfinite(r) & (r > 0)
        if not ok.any():
            continue
        ps = d[ok] * r[ok, None]
        pe = ps @ geo.quat_to_rot(poses[k, 3:]).T + poses[k, :3]
        pt = (ps @ geo.quat_to_rot(sc.truth_quat[k]).T + np.asarray(sc.truth_pos[k], float)) @ e_r.T + e_t
        dh = pe[:, :2] - pt[:, :2]
        out[k] = np.sqrt(np.mean(np.sum(dh * dh, axis=1)))
    return out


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


def truth_in_map_frame(sc, poses, with_extra=False):
    """Truth DEM and maps on the flight grid in the map frame (anchor_transform); with_extra: also the
    classification's per-cell heights and per-node slopes (sil.truth.classify's third output)."""
    e_r, e_t = anchor_transform(sc, poses)
    dem = truth_dem_in_map_frame(sc, e_r, e_t)
    g, h = sc.grid, sc.haa
    cls, safe, extra = tr.classify(dem, None, g.cell, float(h["radius"]), float(h["h_tol"]), float(h["slope_deg"]))
    return (dem, cls, safe, extra) if with_extra else (dem, cls, safe)


def score(sc, maps: dict, poses: np.ndarray, sites: list, frame: str = "map") -> dict:
    """Scores against truth. frame 'map' (default): truth is expressed in the
    map frame, which the flight software anchors on the first frame's prior
    (docs/accuracy.md); 'landing': truth as generated, in L, so the anchor
    error of the navigation prior counts as map error."""
    grid = sc.grid
    offset = anchor_offset(sc, poses)
    g_, h_ = sc.grid, sc.haa
    if frame == "map":
        t_dem, t_cls, t_safe, t_extra = truth_in_map_frame(sc, poses, with_extra=True)
    else:
        t_dem, t_cls, t_safe = sc.truth_dem, sc.truth_class, sc.truth_safe
        t_extra = tr.classify(t_dem, None, g_.cell, float(h_["radius"]), float(h_["h_tol"]), float(h_["slope_deg"]))[2]
    m = dict(tr.metrics(maps["safe"], t_safe))
    # FN by how far the missed hazard exceeds its limit (rocks 0.30-0.35 m vs larger, slopes within 0.5 deg)
    m["fn_split"] = tr.fn_split(maps["safe"], t_safe, t_extra, g_.cell, float(h_["radius"]), float(h_["h_tol"]),
                                float(h_["slope_deg"]))
    m["score_frame"] = frame
    m["_truth_safe_map"] = t_safe  # for the figures (popped before metrics.json)
    m["anchor_offset_m"] = [float(v) for v in offset]
    if frame == "map":
        m["landing_frame_metrics"] = tr.metrics(maps["safe"], sc.truth_safe)
    m["class_agreement"] = tr.class_agreement(maps["class"], t_cls)
    xy = np.array([[s["x"], s["y"]] for s in sites]) if sites else np.zeros((0, 2))
    safe = tr.site_truly_safe(xy, t_safe, grid) if len(xy) else np.zeros(0, bool)
    m["sites_truly_safe"] = [bool(v) for v in safe]
    m["top_site_truly_safe"] = bool(safe[0]) if len(safe) else False
    m["n_sites"] = len(sites)
    dirs = sc.pixel_dirs()
    g_err, p_err, a_err = [], [], []
    for k in range(sc.n_frames):
        g_err.append(tr.ground_error(poses[k, :3], poses[k, 3:], sc.truth_pos[k], sc.truth_quat[k], dirs,
                                     sc.range[k]))
        dp, da = tr.pose_error(poses[k, :3], poses[k, 3:], sc.truth_pos[k], sc.truth_quat[k])
        p_err.append(float(dp))
        a_err.append(float(da))
    g = np.array(g_err)
    m["pose_error_ground_rms_m"] = float(np.sqrt(np.nanmean(g * g)))
    m["pose_error_pos_rms_m"] = float(np.sqrt(np.mean(np.square(p_err))))
    m["pose_error_att_rms_deg"] = float(np.sqrt(np.mean(np.square(a_err))))
    # relative to the first frame (the map is anchored on the first frame's prior): the ground
    # points of frame k with the flight pose against the truth moved into the map frame
    rel = relative_ground_errors(sc, poses, dirs)
    m["pose_error_rel_ground_rms_m"] = float(np.sqrt(np.nanmean(rel * rel)))
    m["pose_error_rel_ground_max_m"] = float(np.nanmax(rel))
    # the same in units of each frame's pixel footprint (median range / focal length in pixels):
    # the issue's "0.1 pixel footprint on the ground"
    fp = np.array([float(np.median(r[r > 0])) if np.any(r > 0) else np.nan for r in sc.range]) / float(sc.sensor["f"])
    m["pose_error_rel_ground_px_rms"] = float(np.sqrt(np.nanmean((rel / fp) ** 2)))
    hits = maps["confidence"]
    mask = demeval.valid_mask(maps["dem"], hits, min_hits=int(FLIGHT_HAA["c_req"]))
    m["dem_rms_error_m"] = demeval.rms_error(maps["dem"], t_dem, mask)
    m["dem_raw_rms_error_m"] = demeval.rms_error(maps["dem_raw"], t_dem, mask)
    m["dem_coverage_pct"] = 100.0 * float(mask.mean())
    return m


def report_md(m: dict) -> str:
    lines = [f"# SIL run: {m['scenario']['kind']} seed {m['scenario']['seed']} over {m['link']}", "",
             "| metric | this run | paper |", "|---|---|---|"]
    for k, label in (("hazards_detected_pct", "hazards detected (%)"), ("safe_identified_pct", "safe identified (%)"),
                     ("false_positive_pct", "false positives (% of scored)"),
                     ("false_negative_pct", "false negatives (% of scored)")):
        lines.append(f"| {label} | {m[k]:.3f} | {paper_figures(m['scenario']['kind'])[k]:g} |")
    lines += [f"| top site truly safe | {m['top_site_truly_safe']} | |",
              f"| sites truly safe | {sum(m['sites_truly_safe'])}/{m['n_sites']} | |",
              f"| pose error relative to the anchor (registration), ground RMS (m) | "
              f"{m['pose_error_rel_ground_rms_m']:.4f} ({m['pose_error_rel_ground_px_rms']:.3f} px) | |",
              f"| pose error absolute (dominated by the anchor's prior error), ground RMS (m) | "
              f"{m['pose_error_ground_rms_m']:.4f} | |",
              f"| DEM RMS error (m) | {m['dem_rms_error_m']:.4f} (before filter {m['dem_raw_rms_error_m']:.4f}) | |",
              f"| frames | {m['frames']} at {m['frames_per_s']:.1f} frames/s | |", "",
              f"Registration: {m['reg_status_counts']}. Scored nodes {m['scored']}: "
              f"{m['truth_hazardous']} truth-hazardous, {m['truth_safe']} truth-safe; "
              f"{m['false_negative']} false negatives, {m['false_positive']} false positives.", ""]
    fs = m.get("fn_split")
    if fs:
        lines += ["False negatives by how far the missed hazard exceeds its limit (% of scored nodes):", "",
                  "| rocks 0.30-0.35 m | rocks > 0.35 m | slopes within 0.5 deg | steeper slopes | "
                  "nodes: just over the limit / larger | largest missed rock / slope |",
                  "|---|---|---|---|---|---|",
                  f"| {fs['fn_rock_near']} ({fs['fn_rock_near_pct']:.4f}) | {fs['fn_rock_large']} "
                  f"({fs['fn_rock_large_pct']:.4f}) | {fs['fn_slope_near']} ({fs['fn_slope_near_pct']:.4f}) | "
                  f"{fs['fn_slope_steep']} ({fs['fn_slope_steep_pct']:.4f}) | {fs['fn_near']} / {fs['fn_large']} | "
                  f"{fs['max_missed_height_m']:.3f} m / {fs['max_missed_slope_deg']:.2f} deg |", ""]
    op = m.get("operating_point")
    if op and op.get("policy"):
        def f(v, fmt):
            return "n/a" if v is None else format(v, fmt)
        lines += [f"Operating point ({op['policy']}): elevation tolerance {f(op.get('h_tol_used_m'), '.4f')} m, "
                  f"margin {f(op.get('margin_used_m'), '.4f')} m, slope tolerance "
                  f"{f(op.get('slope_tol_used_deg'), '.3f')} deg; predicted detection probability of the "
                  f"reference hazard {f(op.get('p_detect'), '.5f')} (requirement met: {op.get('op_met')}); "
                  f"DEM noise RMS {f(op.get('sigma_dem_m'), '.4f')} m.", ""]
    if m.get("realtime"):
        lines.append(f"Real time at {1e3 / m['frame_period_ms']:.1f} Hz: latency from each frame's slot start to its "
                     f"pose, median {m['latency_p50_ms']:.1f} ms, 95th percentile {m['latency_p95_ms']:.1f} ms, "
                     f"worst {m['latency_max_ms']:.1f} ms; {m['missed_slots']} frames finished after their own slot "
                     f"(worst {m['worst_late_ms']:.1f} ms late), {m['frames_backlog_over_1']} after the next one "
                     f"(an input buffer of one frame absorbs the rest); median margin {m['margin_p50_ms']:.1f} ms.")
    for f in m.get("figures", []):
        lines.append(f"![{Path(f).stem}]({Path(f).name})")
    return "\n".join(lines) + "\n"


def print_table(m: dict, file=None):
    rows = [("hazards detected (%)", "hazards_detected_pct", ">="), ("safe identified (%)", "safe_identified_pct", ">="),
            ("false positives (%)", "false_positive_pct", "<="), ("false negatives (%)", "false_negative_pct", "<=")]
    print(f"{'metric':<28}{'this run':>12}{'paper':>10}", file=file)
    for label, k, _ in rows:
        print(f"{label:<28}{m[k]:>12.3f}{paper_figures(m['scenario']['kind'])[k]:>10g}", file=file)
    print(f"{'top site truly safe':<28}{str(m['top_site_truly_safe']):>12}", file=file)
    print(f"{'sites truly safe':<28}{sum(m['sites_truly_safe']):>9}/{m['n_sites']:<2}", file=file)
    print(f"{'rel. pose error ground (m)':<28}{m['pose_error_rel_ground_rms_m']:>12.4f}", file=file)
    print(f"{'abs. pose error ground (m)':<28}{m['pose_error_ground_rms_m']:>12.4f}  (anchor prior error)", file=file)
    fs = m.get("fn_split")
    if fs:
        print(f"{'FN just over limit (%)':<28}{fs['fn_near_pct']:>12.4f}", file=file)
        print(f"{'FN larger hazards (%)':<28}{fs['fn_large_pct']:>12.4f}  (largest missed rock "
              f"{fs['max_missed_height_m']:.3f} m, slope {fs['max_missed_slope_deg']:.2f} deg)", file=file)
    print(f"{'DEM RMS error (m)':<28}{m['dem_rms_error_m']:>12.4f}", file=file)
    print(f"{'frames/s ('+m['link']+')':<28}{m['frames_per_s']:>12.1f}", file=file)
    if "pil" in m:  # PIL: AArch64 instruction counts of the library calls (sil/pil.py)
        from .pil import print_counts
        print_counts(m["pil"], file=file)


def add_arguments(p):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenario", help="scenario .npz (python -m sil scenario)")
    src.add_argument("--kind", choices=["lunar", "lunar2", "gantry"], help="generate a scenario of this kind")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--link", choices=["serial", "can", "inproc", "pil"], default="serial")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--realtime", action="store_true", help="pace frames at the scenario frame rate")
    p.add_argument("--poses", choices=["prior", "truth"], default="prior",
                   help="pose sent as the frame's prior (truth: registration has nothing to correct)")
    p.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                   help="flight configuration override, e.g. sr.filter_iters=2")
    p.add_argument("--haa", action="append", default=[], metavar="NAME=VALUE", help="HAA parameter override")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--faults", metavar="SPEC", default=None,
                   help="fault injection, e.g. lose=0.1,dead=0.05 or ber=1e-6,drop=0.02 (sil/faults.py)")


def _kv(items):
    out = {}
    for it in items:
        k, _, v = it.partition("=")
        out[k] = float(v) if any(c in v for c in ".eE") else int(v)
    return out


def load_or_generate(args):
    if args.scenario:
        return scn.load(args.scenario)
    return scn.generate(args.kind, args.seed, progress=True)


def main(args) -> int:
    sc = load_or_generate(args)
    m = run_scenario(sc, link=args.link, out_dir=args.out, realtime=args.realtime, poses=args.poses,
                     config_overrides=_kv(args.set), haa_extra=_kv(args.haa), figures=not args.no_figures,
                     faults=args.faults)
    print_table(m)
    print(f"wrote {Path(args.out) / 'metrics.json'} and {Path(args.out) / 'report.md'}")
    return 0
