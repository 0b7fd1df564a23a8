"""Run a scenario end to end through the flight software and score it.

python -m sil run --scenario FILE | --kind lunar|gantry [--seed N]
                  --link serial|can|inproc --out DIR [--realtime] [--poses prior|truth]

The flight software is either the `hda_fsw` process behind a serial (COBS)
or CAN (SLCAN + ISO-TP) link on a pseudo-terminal, or the same library
in-process through ctypes (`inproc`). Frames cross the link as 16-bit range
counts; the in-process path feeds the library exactly the floats the flight
process decodes (sil/flight/quantise.py), so all three give the same
maps bit for bit: every link is an adapter of the one flight interface
(sil/flight/interface.py), and fault injection wraps the adapter
(sil/flight/faults.py). Writes DIR/metrics.json, DIR/report.md and PNG figures.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import runplots
from .opcurve import flight_curve
from .flight.adapters import open_flight
from .flight.binding import REG_STATUS_NAMES, reanchor_pose
from .flight.config import FLIGHT_HAA, flight_config, haa_params, parse_assignments, parse_overrides
from .flight.faults import FaultyFlight
from .flight.lib import HdaError
from .report import jsonable, print_table, report_md
from .score.bound import cached_bound
from .score.metrics import score
from .sim import scenario as scn


def run_scenario(sc, *, link="inproc", out_dir=None, realtime=False, poses="prior", config_overrides=None,
                 haa_extra=None, progress=True, figures=True, exe=None, faults=None, bound_cache=None) -> dict:
    """Stream a scenario through the flight software; returns the metrics dict. config_overrides:
    {group: {field: value}}; faults: a fault specification (sil/flight/faults.py).

    With figures the run also gets its operating curve (sil/opcurve.py) and the scenario's resolution
    bound (sil/score/bound.py cached_bound: computed and cached in bound_cache, default
    $HDA_SIL_CACHE/bound or out/cache/bound, when not cached yet); without figures the bound is
    reported only when it is already cached (the run stays fast)."""
    fl = open_flight(link, exe)
    try:
        if faults:  # a spec refused here still closes the adapter
            fl = FaultyFlight(fl, faults, sc)
        fl.configure(flight_config(sc, config_overrides))
        frames = push_frames(fl, sc, poses, realtime, progress)
        frames.poses = fl.settle(frames.poses)
        end = finish_run(fl, sc, frames.poses, haa_extra)
    finally:
        fl.close()
    m = run_metrics(sc, link, frames, end, realtime, poses)
    truth_safe_map = m.pop("_truth_safe_map")
    m["resolution_bound"] = resolution_bound(sc, compute=figures, cache_dir=bound_cache, progress=progress)
    if figures:
        try:
            m["operating_curve"] = flight_curve(end["maps"], sc.grid, end["params"], m["operating_point"],
                                                truth_safe_map)
        except HdaError as e:  # a map the HAA refuses (a faulty run): no curve, the reason in metrics.json
            m["operating_curve_error"] = str(e)
    if out_dir is not None:
        write_outputs(Path(out_dir), sc, m, frames.poses, end["maps"], truth_safe_map, figures)
    return m


@dataclass
class Frames:
    """What the frames of a run gave back: the poses (N x 7), statuses, latencies and timing."""
    poses: np.ndarray
    reg_status: np.ndarray
    frame_status: np.ndarray
    latency: np.ndarray
    period: float
    time_s: float


def resolution_bound(sc, compute=True, cache_dir=None, progress=False) -> dict:
    """The scenario's resolution bound at its closest footprint (best safe identified at FN <= 0.01 %),
    from the cache or, with compute, computed (and cached); {"available": False, ...} otherwise."""
    if compute and progress:
        print("resolution bound: from the cache, or computing it (2-4 min on a 1024 x 1024 grid, once per "
              "scenario)", flush=True)
    b = cached_bound(sc, cache_dir=cache_dir, compute=compute)
    if b is None:
        p = getattr(sc, "path", None)
        where = f"--scenario {p}" if p else f"--kind {sc.kind} --seed {int(sc.seed)}"
        return {"available": False, "note": "not cached; computed by a run with figures "
                f"(or python -m sil bound {where} --for-runs)"}
    return dict(b, available=True)


def frame_period(sc) -> float:
    rate = float(sc.meta.get("rate_hz", 30.0)) / float(sc.meta.get("stride", 1))
    return 1.0 / rate if rate > 0 else 0.0


def frame_prior(sc, k: int, poses: str = "prior") -> tuple:
    """The pose sent as frame k's prior: the navigation prior, or with poses 'truth' the true pose."""
    if poses == "truth":
        return tuple(sc.truth_pos[k]) + tuple(sc.truth_quat[k])
    return tuple(sc.prior_pos[k]) + tuple(sc.prior_quat[k])


def push_frames(fl, sc, poses="prior", realtime=False, progress=False) -> Frames:
    """Push every frame of sc through the flight interface fl. realtime: frame k exists at its slot start
    (the sensor does not wait); a frame sent after its slot because the previous one overran waits in
    the input buffer, and that wait counts in its latency."""
    n = sc.n_frames
    period = frame_period(sc)
    out = Frames(np.zeros((n, 7)), np.zeros(n, dtype=int), np.zeros(n, dtype=int), np.zeros(n), period, 0.0)
    it = range(n)
    if progress:
        it = tqdm(it, desc=f"{sc.kind} frames ({fl.link})", unit="frame", leave=False)
    t_start = time.perf_counter()
    for k in it:
        slot = t_start + k * period
        if realtime:
            now = time.perf_counter()
            if now < slot:
                time.sleep(slot - now)
        r = fl.push_frame(k + 1, float(sc.t[k]), sc.range[k], frame_prior(sc, k, poses), sc.flags[k])
        out.latency[k] = time.perf_counter() - slot
        out.poses[k, :3] = r["t"]
        out.poses[k, 3:] = r["q"]
        out.reg_status[k] = r["reg_status"]
        out.frame_status[k] = r["status"]
    out.time_s = time.perf_counter() - t_start
    return out


def finish_run(fl, sc, poses: np.ndarray, haa_extra=None) -> dict:
    """After the frames: finish the DEM, run the HAA (the vehicle at the last frame's pose), download the
    maps, ask the status; with the times of each step and the adapter's extra metrics."""
    t0 = time.perf_counter()
    reanchor = fl.finish()
    t1 = time.perf_counter()
    params = haa_params(sc, poses[-1, :3], poses[-1, 3:], haa_extra)
    haa_res = fl.run_haa(params)
    t2 = time.perf_counter()
    maps = fl.maps()
    t3 = time.perf_counter()
    status = fl.status()
    return {"params": params, "haa": haa_res, "maps": maps, "status": status, "extra": fl.extra_metrics(),
            "reanchor": reanchor,
            "time_finish_dem_s": t1 - t0, "time_haa_s": t2 - t1, "time_downlink_s": t3 - t2}


def run_metrics(sc, link, fr: Frames, end: dict, realtime, poses) -> dict:
    """The metrics of a run: the scores (sil/score/metrics.py) and what the run itself measured."""
    haa_res, params = end["haa"], end["params"]
    sites = _sites_list(haa_res)
    # the map frame is where the finished map holds frame 0 (the flight's re-anchoring) when it says so
    m = score(sc, end["maps"], fr.poses, sites, min_hits=int(FLIGHT_HAA["c_req"]),
              anchor=reanchor_pose(end.get("reanchor")))
    m["reanchor"] = end.get("reanchor")
    n, t_frames = sc.n_frames, fr.time_s
    m.update({"link": link, "frames": int(n), "frames_per_s": n / t_frames if t_frames > 0 else float("nan"),
              "frame_period_ms": 1e3 * fr.period, "time_frames_s": t_frames,
              "time_finish_dem_s": end["time_finish_dem_s"], "time_haa_s": end["time_haa_s"],
              "time_downlink_s": end["time_downlink_s"], "realtime": bool(realtime),
              **(realtime_figures(fr.latency, fr.period) if realtime else {}),
              "reg_status_counts": {REG_STATUS_NAMES[i]: int(np.sum(fr.reg_status == i)) for i in range(4)},
              "frame_errors": int(np.sum(fr.frame_status < 0)), "poses": poses,
              "scenario": {"kind": sc.kind, "seed": int(sc.seed), "path": str(getattr(sc, "path", ""))},
              "haa": {k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items()},
              "sites": sites, "link_status": end["status"],
              "h_tol_used_m": float(haa_res.get("h_tol_used_m", float("nan"))) if isinstance(haa_res, dict)
              else float("nan"),
              "operating_point": operating_point(haa_res, params)})
    m.update(end["extra"])  # the adapter's: the fault report, the PIL counts
    return m


def write_outputs(out: Path, sc, m: dict, poses: np.ndarray, maps: dict, truth_safe_map, figures=True):
    """DIR/maps.npz, DIR/metrics.json, the figures (truth_safe_map: the truth the run was scored against)
    and DIR/report.md."""
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / "maps.npz", poses=poses, **maps)
    (out / "metrics.json").write_text(json.dumps(jsonable(m), indent=2, sort_keys=True) + "\n")
    if figures:
        m["figures"] = runplots.plot_run(sc, maps, m["sites"], out, truth_safe=truth_safe_map)
        if "operating_curve" in m:
            rb = m.get("resolution_bound")
            m["figures"].append(runplots.plot_opcurve(
                m["operating_curve"], rb if rb and rb.get("available") else None, out,
                title=f"{sc.kind} seed {int(sc.seed)} over {m['link']}: operating curve and resolution bound"))
        (out / "metrics.json").write_text(json.dumps(jsonable(m), indent=2, sort_keys=True) + "\n")
    (out / "report.md").write_text(report_md(m))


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


OP_FIELDS = ("h_tol_used_m", "margin_used_m", "slope_tol_used_rad", "p_detect", "ref_peak_m", "sigma_dem_m",
             "sigma_dem_p50_m", "sigma_slope_rad", "op_met")


def operating_point(haa_res, params) -> dict:
    """The operating point the flight applied, as its result reports it: the in-process result, or the SITES
    telemetry's header over the serial and CAN links (docs/icd.md 4.3), which carries all of OP_FIELDS. A
    field the result lacks is None."""
    r = haa_res if isinstance(haa_res, dict) else {}
    op = {k: (float(r[k]) if k in r else None) for k in OP_FIELDS}
    if op["slope_tol_used_rad"] is not None:
        op["slope_tol_used_deg"] = math.degrees(op["slope_tol_used_rad"])
    if op["sigma_slope_rad"] is not None:
        op["sigma_slope_deg"] = math.degrees(op["sigma_slope_rad"])
    op["op_met"] = bool(op["op_met"]) if op["op_met"] is not None else None
    op["policy"] = {0: "as given", 1: "PSF-compensated h_tol", 2: "requirement-derived"}.get(int(params.get("h_tol_psf", 0)))
    return op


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
                   help="fault injection, e.g. lose=0.1,dead=0.05 or ber=1e-6,drop=0.02 (sil/flight/faults.py)")



def load_or_generate(args):
    if args.scenario:
        return scn.load(args.scenario)
    return scn.generate(args.kind, args.seed, progress=True)


def main(args) -> int:
    sc = load_or_generate(args)
    m = run_scenario(sc, link=args.link, out_dir=args.out, realtime=args.realtime, poses=args.poses,
                     config_overrides=parse_overrides(args.set), haa_extra=parse_assignments(args.haa),
                     figures=not args.no_figures, faults=args.faults)
    print_table(m)
    print(f"wrote {Path(args.out) / 'metrics.json'} and {Path(args.out) / 'report.md'}")
    return 0
