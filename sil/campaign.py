"""Monte Carlo campaign: N scenarios with drawn parameters, each run through the flight software.

python -m sil campaign --kind lunar|gantry --runs N --seed S --workers W --out DIR
                       [--link inproc|serial|can] [--scheduler ADDRESS] [--small] [--bound]

Each run's parameters are drawn from RANGES (below, documented in
docs/accuracy.md "Campaigns") by a generator seeded with (campaign seed, run
index), so a campaign is deterministic and a run can be redone alone. A run
generates its scenario (the expensive part), streams it through the flight
software (in-process by default) and keeps its metrics in DIR/runs/NNN.json;
a run whose file exists with the same parameters is not redone, so an
interrupted campaign resumes. The runs go to W local worker processes, or with
--scheduler to a Dask distributed cluster (dask.distributed.Client(ADDRESS)).
At the end: DIR/summary.md, DIR/summary.json and DIR/summary.png (mean, worst,
5th and 95th percentiles of each metric beside the paper's figures).
With --bound each run also gets its resolution bound (sil/score/bound.py: the safe
ground that the noise-free truth band-limited at the run's closest footprint
keeps at false negatives of at most 0.01 %), so a run that falls short of the
paper shows how much of the shortfall its own terrain and sensor impose
(about a minute a default run).
"""
from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import run as srun
from .report import jsonable
from .score import bound as bnd
from .score.metrics import paper_figures
from .sim import scenario as scn

# Parameter ranges drawn per run: name -> (low, high), uniform; option names of sil.scenario.generate.
RANGES = {
    "lunar": {
        "rock_k": (0.03, 0.12),               # Golombek-Rapp rock abundance (default 0.07)
        "crater_scale": (0.5, 2.0),           # multiplies the crater density N(>D)
        "regional_slope_deg": (0.0, 6.0),     # regional slope
        "slope_azimuth_deg": (0.0, 360.0),
        "azimuth_deg": (0.0, 360.0),          # approach direction (trajectory)
        "glide_deg": (55.0, 65.0),            # approach elevation (trajectory)
        "osc_amp_deg": (0.1, 0.5),            # slow attitude oscillation amplitude
        "jitter_deg": (0.005, 0.02),          # attitude jitter per frame
        "pos_bias_m": (0.0, 1.0),             # navigation prior errors
        "pos_rw_m": (0.02, 0.10),
        "att_bias_deg": (0.0, 0.10),
        "att_rw_deg": (0.005, 0.02),
        "range_noise_m": (0.03, 0.08),        # lidar range noise 1 sigma
        "dead_frac": (0.0, 0.02),             # dead pixels
    },
    # lunar family B (docs/scenarios.md): its own terrain models, the same sensor and navigation ranges
    "lunar2": {
        "block_a": (0.004, 0.016),            # power-law block density N(>D) = block_a D^-2.5 (default 0.008)
        "crater_log_a": (-1.4, -0.9),         # log10 of the equilibrium crater density constant (default -1.1)
        "regional_slope_deg": (0.0, 6.0),
        "slope_azimuth_deg": (0.0, 360.0),
        "azimuth_deg": (0.0, 360.0),
        "osc_amp_deg": (0.1, 0.5),
        "jitter_deg": (0.005, 0.02),
        "pos_bias_m": (0.0, 1.0),
        "pos_rw_m": (0.02, 0.10),
        "att_bias_deg": (0.0, 0.10),
        "att_rw_deg": (0.005, 0.02),
        "range_noise_m": (0.03, 0.08),
        "dead_frac": (0.0, 0.02),
    },
    "gantry": {
        "rough_sigma_1m": (0.001, 0.005),     # floor roughness
        "swing_m": (0.3, 1.2),                # lateral swing (trajectory)
        "tilt_deg": (0.2, 1.0),               # attitude variation
        "jitter_deg": (0.005, 0.02),
        "pos_bias_m": (0.0, 0.2),
        "pos_rw_m": (0.005, 0.03),
        "att_bias_deg": (0.0, 0.10),
        "att_rw_deg": (0.005, 0.02),
        "range_noise_m": (0.005, 0.02),
        "dead_frac": (0.0, 0.02),
    },
}

# Small scenarios (--small and the tests): a run takes seconds.
SMALL = {
    "lunar": {"cols": 48, "rows": 48, "fov_deg": 3.0, "stride": 50, "grid_rows": 192, "grid_cols": 192,
              "fine_half": 15.0, "coarse_half": 100.0,
              "grid_cell": 0.1},
    "lunar2": {"cols": 48, "rows": 40, "fov_deg": 3.0, "stride": 40, "grid_rows": 192, "grid_cols": 192,
               "fine_half": 15.0, "coarse_half": 100.0, "grid_cell": 0.1},
    "gantry": {"cols": 48, "rows": 48, "stride": 15, "grid_rows": 256, "grid_cols": 256, "grid_cell": 0.03},
}

# metric -> (label, better: +1 higher / -1 lower, paper key)
METRICS = [
    ("hazards_detected_pct", "hazards detected (%)", +1, "hazards_detected_pct"),
    ("safe_identified_pct", "safe identified (%)", +1, "safe_identified_pct"),
    ("false_positive_pct", "false positives (% of scored)", -1, "false_positive_pct"),
    ("false_negative_pct", "false negatives (% of scored)", -1, "false_negative_pct"),
    ("top_site_truly_safe", "top site truly safe (1/0)", +1, None),
    ("sites_truly_safe_frac", "sites truly safe (fraction)", +1, None),
    ("pose_error_rel_ground_rms_m", "pose error, ground RMS rel. anchor (m)", -1, None),
    ("pose_error_ground_rms_m", "pose error, ground RMS absolute (m)", -1, None),
    ("dem_rms_error_m", "DEM RMS error (m)", -1, None),
    ("bound_safe_identified_pct", "bound: safe identified at FN <= 0.01 %, noise-free passband (%)", +1,
     "safe_identified_pct"),
]
KEEP = ["hazards_detected_pct", "safe_identified_pct", "false_positive_pct", "false_negative_pct",
        "top_site_truly_safe", "sites_truly_safe", "n_sites", "pose_error_rel_ground_rms_m", "pose_error_rel_ground_px_rms",
        "pose_error_rel_ground_max_m", "pose_error_ground_rms_m", "pose_error_pos_rms_m",
        "pose_error_att_rms_deg", "dem_rms_error_m", "dem_raw_rms_error_m", "dem_coverage_pct",
        "frames", "frames_per_s", "reg_status_counts", "frame_errors", "scored", "truth_hazardous",
        "truth_safe", "false_negative", "false_positive", "class_agreement", "anchor_offset_m", "sites",
        "time_frames_s", "time_haa_s", "link", "fn_split", "operating_point", "site_clearance_m", "top_site_clearance_m",
        "pose_error_rel_ground_rms_m_prior_anchor", "pose_error_rel_ground_px_rms_prior_anchor", "reanchor"]


def draw_params(kind: str, seed: int, index: int, small: bool = False, bound: bool = False) -> dict:
    """The scenario seed and generator options of run `index` of a campaign (deterministic); bound:
    the run also computes its resolution bound (a different record, so not taken from a campaign
    run without it)."""
    rng = np.random.Generator(np.random.PCG64([int(seed), 0xCA4, int(index)]))
    opts = {}
    for name, (lo, hi) in RANGES[kind].items():
        opts[name] = round(float(rng.uniform(lo, hi)), 6)
    scen_seed = int(rng.integers(1, 2**31 - 1))
    if small:
        opts.update(SMALL[kind])
    spec = {"index": int(index), "kind": kind, "scenario_seed": scen_seed, "opts": opts}
    if bound:
        spec["bound"] = True
    return spec


def run_one(spec: dict, link: str = "inproc") -> dict:
    """Generate and run one campaign run; returns the record kept in runs/NNN.json."""
    t0 = time.perf_counter()
    sc = scn.generate(spec["kind"], spec["scenario_seed"], **spec["opts"])
    t_gen = time.perf_counter() - t0
    m = srun.run_scenario(sc, link=link, progress=False, figures=False)
    rec = {k: m[k] for k in KEEP if k in m}
    rec["sites_truly_safe_frac"] = (sum(m["sites_truly_safe"]) / len(m["sites_truly_safe"])
                                    if m["sites_truly_safe"] else 0.0)
    rec["top_site_truly_safe"] = int(bool(m["top_site_truly_safe"]))
    rec.update({"spec": spec, "time_generate_s": t_gen, "time_total_s": time.perf_counter() - t0,
                "rocks": int(len(sc.rocks)), "craters": int(len(sc.craters)),
                "truth_hazard_frac": float(np.mean(sc.truth_safe[sc.truth_safe != 255] == 0))
                if np.any(sc.truth_safe != 255) else float("nan")})
    if spec.get("bound"):
        t1 = time.perf_counter()
        p0 = bnd.closest_footprint_m(sc)
        b = bnd.bound(sc, [p0], margins=(0.0, 0.1), fn_max=0.01, rolloffs=(0.2, 0.5),
                      log=lambda *a, **k: None)["rows"][0]
        rec.update({"bound_safe_identified_pct": b["best_safe_identified_pct"], "bound_best": b["best"],
                    "bound_nominal": b["nominal_best"], "bound_footprint_m": p0,
                    "time_bound_s": time.perf_counter() - t1})
    return jsonable(rec)


def _run_path(out: Path, i: int) -> Path:
    return out / "runs" / f"{i:03d}.json"


def _done(out: Path, spec: dict):
    p = _run_path(out, spec["index"])
    if not p.exists():
        return None
    try:
        rec = json.loads(p.read_text())
    except (ValueError, OSError):
        return None
    return rec if rec.get("spec") == spec else None


def _save(out: Path, rec: dict):
    p = _run_path(out, rec["spec"]["index"])
    tmp = p.with_suffix(".tmp")
    tmp.write_text(json.dumps(rec, indent=1, sort_keys=True) + "\n")
    tmp.replace(p)


def run_campaign(kind, runs, seed, *, workers=2, out="campaign", link="inproc", scheduler=None, small=False,
                 progress=True, log=print, summary_only=False, bound=False) -> dict:
    """Run (or resume) a campaign and summarise it. summary_only: run nothing, summarise the runs
    already in DIR/runs (an interrupted campaign), labelled partial."""
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    specs = [draw_params(kind, seed, i, small, bound) for i in range(runs)]
    records = {s["index"]: rec for s in specs if (rec := _done(out, s)) is not None}
    todo = [s for s in specs if s["index"] not in records]
    if records and not summary_only:
        log(f"campaign: {len(records)} of {runs} runs already in {out / 'runs'}, {len(todo)} to run")
    if summary_only:
        log(f"campaign: summary only, {len(records)} of {runs} runs present in {out / 'runs'}")
        todo = []
        progress = False
    bar = tqdm(total=runs, initial=len(records), desc=f"{kind} campaign", unit="run") if progress else None
    t0 = time.perf_counter()

    def take(spec, fut_result):
        try:
            rec = fut_result()
        except Exception as e:  # a failed run is kept as such, not retried silently
            rec = {"spec": spec, "error": f"{type(e).__name__}: {e}"}
        _save(out, rec)
        records[spec["index"]] = rec
        if bar is not None:
            bar.update(1)

    _execute(todo, link, workers, scheduler, take)
    if bar is not None:
        bar.close()
    recs = [records[i] for i in range(runs) if i in records]
    summary = summarise(recs, kind)
    summary.update({"kind": kind, "runs": runs, "seed": seed, "small": bool(small), "link": link,
                    "scheduler": scheduler, "workers": workers, "ranges": RANGES[kind],
                    "fixed_opts": SMALL[kind] if small else {},
                    "wall_time_s_this_invocation": time.perf_counter() - t0,
                    "runs_present": len(recs), "partial": len(recs) < runs})
    _write_summary(out, summary, recs, kind, log)
    return summary


def _execute(todo, link, workers, scheduler, take):
    """Run the specs of todo: on a Dask cluster (scheduler), in this process (workers <= 1) or in worker
    processes; take(spec, result_fn) keeps each run as it completes."""
    if not todo:
        return
    if scheduler:
        # the Dask cluster's client: an optional dependency, loaded only for --scheduler
        from dask.distributed import Client, as_completed as d_as_completed
        with Client(scheduler) as client:
            futs = client.map(run_one, todo, link=link, pure=False)
            by_key = {f.key: s for f, s in zip(futs, todo)}
            for f in d_as_completed(futs):
                take(by_key[f.key], f.result)
    elif workers <= 1:
        for s in todo:
            take(s, lambda s=s: run_one(s, link))
    else:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            futs = {ex.submit(run_one, s, link): s for s in todo}
            for f in as_completed(futs):
                take(futs[f], f.result)


def _write_summary(out: Path, summary: dict, recs: list, kind: str, log):
    (out / "summary.json").write_text(json.dumps(jsonable(summary), indent=2, sort_keys=True) + "\n")
    (out / "summary.md").write_text(summary_md(summary))
    try:
        plot_summary(recs, out / "summary.png", kind)
    except Exception as e:  # the plot is a convenience
        log(f"campaign: no plot ({e})")


def summarise(recs: list, kind: str) -> dict:
    ok = [r for r in recs if "error" not in r]
    stats = {}
    for key, label, better, pkey in METRICS:
        v = np.array([np.nan if r.get(key) is None else float(r[key]) for r in ok], float)
        good = v[np.isfinite(v)]
        if good.size == 0:
            stats[key] = {"label": label, "n": 0}
            continue
        worst_i = int(np.nanargmin(v) if better > 0 else np.nanargmax(v))
        stats[key] = {"label": label, "n": int(good.size), "mean": float(good.mean()),
                      "worst": float(v[worst_i]), "worst_run": int(ok[worst_i]["spec"]["index"]),
                      "p5": float(np.percentile(good, 5)), "p95": float(np.percentile(good, 95)),
                      "paper": paper_figures(kind).get(pkey) if pkey else None, "better": "higher" if better > 0 else "lower"}
    n_top = int(sum(int(r.get("top_site_truly_safe", 0)) for r in ok))
    # pooled rates over every scored node of every run
    pooled = {}
    if ok and all(k in ok[0] for k in ("truth_hazardous", "truth_safe", "false_negative", "false_positive")):
        th = sum(r["truth_hazardous"] for r in ok)
        ts = sum(r["truth_safe"] for r in ok)
        fn = sum(r["false_negative"] for r in ok)
        fp = sum(r["false_positive"] for r in ok)
        sc = sum(r["scored"] for r in ok)
        pooled = {"scored": sc, "truth_hazardous": th, "truth_safe": ts, "false_negative": fn,
                  "false_positive": fp,
                  "hazards_detected_pct": 100.0 * (th - fn) / th if th else float("nan"),
                  "safe_identified_pct": 100.0 * (ts - fp) / ts if ts else float("nan"),
                  "false_negative_pct": 100.0 * fn / sc if sc else float("nan"),
                  "false_positive_pct": 100.0 * fp / sc if sc else float("nan")}
    worst = []
    for key, label, better, pkey in METRICS[:4] + METRICS[6:7] + METRICS[8:9]:
        st = stats.get(key, {})
        if "worst_run" in st:
            r = next(x for x in ok if x["spec"]["index"] == st["worst_run"])
            worst.append({"metric": key, "run": st["worst_run"], "value": st["worst"],
                          "opts": {k: v for k, v in r["spec"]["opts"].items() if k in RANGES[kind]},
                          "reg_status_counts": r.get("reg_status_counts"),
                          "pose_error_rel_ground_rms_m": r.get("pose_error_rel_ground_rms_m"),
                          "dem_rms_error_m": r.get("dem_rms_error_m"),
                          "false_negative": r.get("false_negative"), "false_positive": r.get("false_positive"),
                          "truth_hazardous": r.get("truth_hazardous"), "truth_safe": r.get("truth_safe")})
    return {"stats": stats, "top_site_truly_safe_count": n_top, "runs_ok": len(ok),
            "runs_failed": [r["spec"]["index"] for r in recs if "error" in r], "pooled": pooled,
            "worst_runs": worst,
            "mean_time_per_run_s": float(np.mean([r["time_total_s"] for r in ok])) if ok else None}


def _fmt(v, key):
    if v is None:
        return "-"
    if key.endswith("_m"):
        return f"{v:.4f}"
    if key.endswith("_pct"):
        return f"{v:.3f}"
    return f"{v:.3f}"


def summary_md(s: dict) -> str:
    lines = [f"# Campaign: {s['runs']} {s['kind']} runs, seed {s['seed']}"
             f"{' (small scenarios)' if s['small'] else ''}, link {s['link']}"
             f"{' - PARTIAL: %d of %d runs present' % (s['runs_present'], s['runs']) if s.get('partial') else ''}", "",
             f"Runs completed: {s['runs_ok']}; failed: {s['runs_failed'] or 'none'}. "
             f"Top site truly safe in {s['top_site_truly_safe_count']} of {s['runs_ok']} runs. "
             f"Mean time per run (generation + flight + scoring): {s['mean_time_per_run_s'] or 0:.1f} s.", "",
             "| metric | mean | worst (run) | 5th pct | 95th pct | paper |", "|---|---|---|---|---|---|"]
    for key, label, better, pkey in METRICS:
        st = s["stats"].get(key, {})
        if not st.get("n") and key.startswith("bound_"):
            continue  # a campaign run without --bound
        if not st.get("n"):
            lines.append(f"| {label} | - | - | - | - | - |")
            continue
        paper = "" if st.get("paper") is None else f"{st['paper']}"
        lines.append(f"| {label} | {_fmt(st['mean'], key)} | {_fmt(st['worst'], key)} ({st['worst_run']}) | "
                     f"{_fmt(st['p5'], key)} | {_fmt(st['p95'], key)} | {paper} |")
    p = s.get("pooled") or {}
    if p:
        lines += ["", f"Pooled over all {p['scored']} scored nodes: hazards detected "
                  f"{p['hazards_detected_pct']:.3f} %, safe identified {p['safe_identified_pct']:.3f} %, "
                  f"FP {p['false_positive_pct']:.3f} %, FN {p['false_negative_pct']:.4f} % "
                  f"({p['false_negative']} FN of {p['truth_hazardous']} hazardous nodes, "
                  f"{p['false_positive']} FP of {p['truth_safe']} safe nodes)."]
    lines += ["", "Worst runs:", ""]
    for w in s.get("worst_runs", []):
        g = lambda v, f=".3f": "-" if v is None else format(v, f)
        lines.append(f"- {w['metric']}: run {w['run']} = {g(w['value'], '.4g')}; rel. ground error "
                     f"{g(w['pose_error_rel_ground_rms_m'])} m, DEM error {g(w['dem_rms_error_m'])} m, "
                     f"FN {w['false_negative']}/{w['truth_hazardous']}, FP {w['false_positive']}/{w['truth_safe']}, "
                     f"registration {w['reg_status_counts']}; params "
                     + ", ".join(f"{k}={v:.3g}" for k, v in w["opts"].items()))
    lines += ["", "Parameter ranges (uniform): " + ", ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi)
                                                           in s["ranges"].items()), ""]
    if s.get("fixed_opts"):
        lines += ["Fixed (small scenarios): " + ", ".join(f"{k}={v}" for k, v in s["fixed_opts"].items()), ""]
    lines.append("![summary](summary.png)")
    return "\n".join(lines) + "\n"


def plot_summary(recs: list, path, kind: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in recs if "error" not in r]
    keys = [m for m in METRICS if m[0] not in ("top_site_truly_safe", "bound_safe_identified_pct")]
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5))
    for ax, (key, label, better, pkey) in zip(axes.flat, keys):
        v = np.array([np.nan if r.get(key) is None else float(r[key]) for r in ok])
        ax.plot(np.arange(len(v)), v, "o", ms=4, label="run")
        if key == "safe_identified_pct" and any("bound_safe_identified_pct" in r for r in ok):
            b = np.array([float(r.get("bound_safe_identified_pct", np.nan)) for r in ok])
            ax.plot(np.arange(len(b)), b, "x", ms=5, color="g", label="bound (FN <= 0.01 %)")
        if pkey and pkey in paper_figures(kind):
            ax.axhline(paper_figures(kind)[pkey], color="r", ls="--", lw=1, label="paper")
            ax.legend(fontsize=7)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("run", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{kind} campaign, {len(ok)} runs (top site truly safe in "
                 f"{sum(int(r.get('top_site_truly_safe', 0)) for r in ok)})")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def add_arguments(p):
    p.add_argument("--kind", choices=["lunar", "lunar2", "gantry"], default="lunar")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--seed", type=int, default=1, help="campaign seed (draws every run's parameters)")
    p.add_argument("--workers", type=int, default=2, help="local worker processes")
    p.add_argument("--out", required=True, help="output directory (runs/NNN.json, summary.*)")
    p.add_argument("--link", choices=["inproc", "serial", "can"], default="inproc")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask distributed scheduler address (e.g. tcp://host:8786) instead of local workers")
    p.add_argument("--small", action="store_true", help="small scenarios (48x48 FPA, few frames): seconds a run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--bound", action="store_true",
                   help="also compute each run's resolution bound (sil/score/bound.py; about a minute a default run)")
    p.add_argument("--summary-only", action="store_true",
                   help="run nothing: summarise the runs already in OUT/runs (an interrupted campaign)")


def main(args) -> int:
    s = run_campaign(args.kind, args.runs, args.seed, workers=args.workers, out=args.out, link=args.link,
                     scheduler=args.scheduler, small=args.small, progress=not args.quiet,
                     log=lambda m: print(m, file=sys.stderr), summary_only=args.summary_only, bound=args.bound)
    print(Path(args.out, "summary.md").read_text())
    return 1 if s["runs_failed"] else 0
