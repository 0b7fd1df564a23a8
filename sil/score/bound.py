"""Resolution bound: the best classification any reconstruction limited to the lidar's passband can reach.

python -m sil bound (--scenario FILE | --kind lunar|gantry --seed N) [--pixel-m P ...] [--fn-max PCT]
                    [--margins M ...] [--out DIR]
python -m sil bound --scenario FILE --for-runs [--cache-dir DIR]   (the run reports' bound, cached)

A pixel that integrates the terrain over its ground footprint of width p passes
no spatial frequency above about 1/p: the transfer function of the footprint
box is sinc(f p), zero at f = 1/p, and the Gaussian beam (sigma 0.5 pixel)
takes what is left above it to below 1e-4 of the signal. Multi-frame
super-resolution undoes aliasing (sub-pixel shifts between frames) and
restores attenuated frequencies (the inverse filter), but it cannot bring back
frequencies that no frame measured. So the truth DEM band-limited at
f_c = 1/p (p the footprint of the closest frame), with no noise, no
registration error and every frequency below f_c restored exactly, bounds
what the flight DEM can be; classifying it with the flight's own criteria and
the best elevation tolerance and margin bounds the classification.

The bound is optimistic: it has no noise (so no noise amplification), uses
the across-track footprint in every direction (the along-track one of a
slanted view is longer), and the subray comb of the simulator's lidar model
passes a little above 1/p, which a real footprint integral does not. It
applies to any reconstruction that assumes nothing of the terrain above the
band limit (linear filters, Wiener, Van Cittert, Landweber, iterative
back-projection); a model-based one that fitted a rock shape could in
principle go further. docs/accuracy.md gives the figures.

Method: detrend by the least-squares plane, mirror-extend to 2n x 2n (no
wrap-around edges), multiply the spectrum by a raised-cosine window that falls
to 0 at f_c, invert. A sharp cut rings at rock edges (false hazards beside
them, sub-tolerance rocks overshooting), a smooth one blurs more, so each
footprint is tried with three windows (roll-off over the top 20 %, 50 % and
100 % of the band). For each window and margin, the largest elevation
tolerance (0.01 m steps) whose false negatives stay at or below --fn-max is
found by bisection (false negatives do not grow as the tolerance falls); the
bound is the most safe ground any of them keeps.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from ..sim import hazards
from ..sim import scenario as scn
from . import demeval
from .metrics import metrics, paper_figures


def band_limit(dem: np.ndarray, cell: float, fc: float, rolloff: float = 0.2) -> np.ndarray:
    """dem with every spatial frequency above fc (cycles/m, isotropic) removed (module doc): the
    spectrum times a raised cosine falling from 1 at (1 - rolloff) fc to 0 at fc (rolloff 1: a Hann
    window over the whole band, the least ringing; small rolloff: the sharpest cut).

    fc = inf returns a copy. NaN cells take the fitted plane (zero residual) in the transform and are
    NaN again in the result."""
    z = np.asarray(dem, dtype=np.float64)
    if not math.isfinite(fc):
        return z.copy()
    if not fc > 0 or not 0 < rolloff <= 1:
        raise ValueError("fc must be > 0 and rolloff in (0, 1]")
    valid = np.isfinite(z)
    rows, cols = z.shape
    ii, jj = np.mgrid[0:rows, 0:cols].astype(np.float64)
    a = np.c_[ii[valid], jj[valid], np.ones(int(valid.sum()))]
    coef = np.linalg.lstsq(a, z[valid], rcond=None)[0]
    plane = coef[0] * ii + coef[1] * jj + coef[2]
    r = np.where(valid, z - plane, 0.0)
    ext = np.block([[r, r[:, ::-1]], [r[::-1, :], r[::-1, ::-1]]])
    fy = np.fft.fftfreq(2 * rows, cell)[:, None]
    fx = np.fft.rfftfreq(2 * cols, cell)[None, :]
    f = np.hypot(fx, fy)
    t = np.clip((fc - f) / (rolloff * fc), 0.0, 1.0)
    taper = 0.5 - 0.5 * np.cos(np.pi * t)
    out = np.fft.irfft2(np.fft.rfft2(ext) * taper, s=ext.shape)[:rows, :cols] + plane
    out[~valid] = np.nan
    return out


def reference_rock_peaks(pixel_m: float, diameter=0.60, height=0.30, cell=0.035, rolloffs=(0.2, 0.5, 1.0)) -> dict:
    """Peak kept by the band limit at 1 / pixel_m of one isolated rock on flat ground (the issue's
    0.60 m wide, 0.30 m high reference), best over the windows, as a fraction of its height, for
    three shapes: a paraboloid cap, a dome (superellipsoid exponent 2) and a boxy block (4)."""
    n = int(2 ** math.ceil(math.log2(max(64.0, 12.0 * max(pixel_m, diameter) / cell))))
    c = (np.arange(n) - n / 2 + 0.5) * cell
    r = np.hypot(c[None, :], c[:, None]) / (0.5 * diameter)
    shapes = {"paraboloid": np.where(r < 1, 1 - r ** 2, 0.0),
              "dome_p2": np.sqrt(np.clip(1 - r ** 2, 0, 1)),
              "boxy_p4": np.clip(1 - r ** 4, 0, 1) ** 0.25}
    return {k: float(max(band_limit(height * z, cell, 1.0 / pixel_m, ro).max() for ro in rolloffs) / height)
            for k, z in shapes.items()}


# The flight's design-reference hazard (fsw/include/hda/hda_haa.h HDA_HAA_REF_HD_RATIO; docs/algorithms.md,
# "Operating point from a detection requirement"): a paraboloid cap as high (above its own footprint plane) as
# the criterion's h_tol, height / diameter this ratio. tests/python/test_sil_bound.py checks it against the C.
REF_HD_RATIO = 0.65


def reference_height(h_tol: float, ratio: float, radius: float) -> float:
    """The reference rock's height H whose feature height above the plane of its footprint (the rock lifts it
    by its volume pi R^2 H / 2 spread over the footprint, R = H / (2 ratio)) is h_tol: H - H^3 / (8 ratio^2
    r^2) = h_tol, by the fixed point the flight uses (hda_haa_ref_height)."""
    k = 1.0 / (8.0 * ratio * ratio * radius * radius)
    h = float(h_tol)
    for _ in range(60):
        h = h_tol + k * h ** 3
    return h


def requirement_point(sc, pixel_m: float, rolloffs=(0.2, 0.5, 1.0), ratio: float = REF_HD_RATIO) -> dict:
    """What the passband allows a rule that must flag the design-reference rock (the requirement bound): the
    noise-free truth band-limited at 1 / pixel_m, classified at the largest tolerance that still flags that
    rock there (its band-limited peak minus the lift of its footprint plane; no noise, so any detection
    probability), with the criteria's radius and slope and no margin; the window that keeps the most safe
    ground. The oracle bound (bound) chooses its tolerance with the truth instead, so it may miss such a rock."""
    g, haa = sc.grid, sc.haa
    r = float(haa["radius"])
    hr = reference_height(float(haa["h_tol"]), ratio, r)
    rr = 0.5 * hr / ratio
    lift = 0.5 * hr * rr * rr / (r * r)
    tdem = sc.truth_dem.astype(np.float64)
    best = None
    for ro in rolloffs:
        frac = reference_rock_peaks(pixel_m, diameter=2.0 * rr, height=hr, rolloffs=(ro,))["paraboloid"]
        h_req = frac * hr - lift
        d = band_limit(tdem, g.cell, 1.0 / pixel_m, ro)
        _, safe, _ = hazards.classify(d, None, g.cell, radius=r, h_tol=float(h_req), slope_deg=float(haa["slope_deg"]))
        met = metrics(safe, sc.truth_safe)
        cand = {"rolloff": ro, "ref_peak_frac": frac, "h_tol_m": float(h_req),
                **{k: met[k] for k in ("safe_identified_pct", "hazards_detected_pct", "false_negative_pct",
                                       "false_positive_pct")}}
        if best is None or cand["safe_identified_pct"] > best["safe_identified_pct"]:
            best = cand
    return dict(best, ref_hd_ratio=ratio, ref_height_m=hr, ref_diameter_m=2.0 * rr, lift_m=lift)


def closest_footprint_m(sc) -> float:
    """Across-track ground footprint of one pixel of the closest frame: slant range to the target
    (the L-frame origin) times the pixel's angular size at the boresight, 1 / f."""
    ifov = 1.0 / float(sc.sensor["f"])
    rng = float(np.min(np.linalg.norm(np.asarray(sc.truth_pos, dtype=float), axis=1)))
    return rng * ifov


def best_tolerance(dem, truth_safe, cell, haa, margin, fn_max, h_max=None, h_min=0.05, step=0.01, at_h_max=None):
    """Largest elevation tolerance on the grid h_min, h_min + step, ..., h_max whose false negatives
    are <= fn_max (percent of scored nodes), by bisection. Returns (h, metrics) or (None, metrics at
    h_min) when even h_min misses more. at_h_max: the metrics at h_max with this margin, when the
    caller already has them."""
    h_max = float(haa["h_tol"]) if h_max is None else h_max
    grid = np.round(np.arange(h_min, h_max + 0.5 * step, step), 6)

    def score(h):
        _, safe, _ = hazards.classify(dem, None, cell, radius=float(haa["radius"]), h_tol=float(h),
                                    slope_deg=float(haa["slope_deg"]), margin=margin)
        return metrics(safe, truth_safe)

    cache = {} if at_h_max is None else {len(grid) - 1: at_h_max}

    def ok(k):
        if k not in cache:
            cache[k] = score(grid[k])
        return cache[k]["false_negative_pct"] <= fn_max

    if not ok(0):
        return None, cache[0]
    lo, hi = 0, len(grid) - 1
    if ok(hi):
        return float(grid[hi]), cache[hi]
    while hi - lo > 1:  # ok(lo), not ok(hi)
        mid = (lo + hi) // 2
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return float(grid[lo]), cache[lo]


def bound(sc, pixels_m, margins=(0.0, 0.1, 0.2), fn_max=0.01, rolloffs=(0.2, 0.5, 1.0), log=print) -> dict:
    """The bound of each footprint in pixels_m (module doc), as a JSON-ready dict."""
    g, haa = sc.grid, sc.haa
    pair = paper_figures(sc.kind)
    tdem = sc.truth_dem.astype(np.float64)
    p0 = closest_footprint_m(sc)
    r0 = float(np.min(np.linalg.norm(np.asarray(sc.truth_pos, dtype=float), axis=1)))
    rows = []
    for p in pixels_m:
        fc = 1.0 / p
        row = {"pixel_m": p, "fc_cyc_per_m": fc, "slant_range_m": r0 * p / p0, "windows": [],
               "reference_rock_peaks": reference_rock_peaks(p, rolloffs=rolloffs)}
        for ro in rolloffs:
            d = band_limit(tdem, g.cell, fc, ro)
            mask = np.isfinite(d) & np.isfinite(tdem)
            win = {"rolloff": ro, "rms_vs_truth_m": demeval.rms_error(d, tdem, mask)}
            _, safe, _ = hazards.classify(d, None, g.cell, radius=float(haa["radius"]), h_tol=float(haa["h_tol"]),
                                        slope_deg=float(haa["slope_deg"]))
            win["nominal"] = metrics(safe, sc.truth_safe)
            rk = demeval.rock_peaks({"bl": d}, sc.truth_dem, sc.rocks, g)
            win["rock_recovery_median"] = rk["bl"]["median"] if rk.get("n") else float("nan")
            win["rocks"] = int(rk.get("n", 0))
            win["best"] = []
            for m in margins:
                h, met = best_tolerance(d, sc.truth_safe, g.cell, haa, m, fn_max,
                                        at_h_max=win["nominal"] if m == 0.0 else None)
                win["best"].append({"margin_m": m, "h_tol_m": h, **met})
            row["windows"].append(win)
        cands = [(b, w) for w in row["windows"] for b in w["best"] if b["h_tol_m"] is not None]
        best, bw = max(cands, key=lambda c: c[0]["safe_identified_pct"], default=(None, None))
        row["best"] = dict(best, rolloff=bw["rolloff"]) if best else None
        row["best_safe_identified_pct"] = best["safe_identified_pct"] if best else 0.0
        row["nominal_best"] = max((dict(w["nominal"], rolloff=w["rolloff"]) for w in row["windows"]),
                                  key=lambda n: min(n["hazards_detected_pct"] - pair["hazards_detected_pct"],
                                                    n["safe_identified_pct"] - pair["safe_identified_pct"]))
        row["paper_pair_reachable"] = bool(best and best["safe_identified_pct"] >= pair["safe_identified_pct"]
                                           and best["hazards_detected_pct"] >= pair["hazards_detected_pct"])
        n = row["nominal_best"]
        log(f"pixel {p:.3f} m (f_c {fc:.2f} cycles/m, slant range {row['slant_range_m']:.0f} m): "
            f"best safe identified {row['best_safe_identified_pct']:.2f} % at FN <= {fn_max} %"
            + (f" (h_tol {best['h_tol_m']:.2f}, margin {best['margin_m']:.2f}, roll-off {bw['rolloff']})" if best else "")
            + f"; at h_tol {haa['h_tol']}: {n['hazards_detected_pct']:.2f} % detected, "
            f"{n['safe_identified_pct']:.2f} % safe, FN {n['false_negative_pct']:.3f} %", flush=True)
        rows.append(row)
    # a finer passband can always be blurred down to a coarser one, so what a footprint allows is at
    # least what every coarser one in the list allows
    for r in rows:
        r["envelope_safe_identified_pct"] = max(q["best_safe_identified_pct"] for q in rows
                                                if q["pixel_m"] >= r["pixel_m"])
    m = metrics(sc.truth_safe, sc.truth_safe)
    return {"scenario": {"kind": sc.kind, "seed": int(sc.seed), "path": str(getattr(sc, "path", ""))},
            "closest_footprint_m": p0, "closest_slant_range_m": r0, "fn_max_pct": fn_max,
            "truth_hazardous_fraction": m["truth_hazardous"] / m["scored"] if m["scored"] else float("nan"),
            "paper": pair, "rows": rows}


# ------------------------------------------------------------------ the bound of a run (cached)
# A run's report sets the flight beside the bound at its own closest footprint (issue 15 item 5). That
# takes about 2-3 minutes on a 1024 x 1024 grid (9 bisections of classify, then the curve), so it is
# cached per scenario content: the key hashes the scenario's meta (its generator digest included) and
# every array the bound reads, the sources of the code that computes it and the parameters, so a
# changed scenario or changed code never reuses an entry (a stale entry cannot match its key).

# elevation tolerances of the bound's operating curve (with its best tolerance added)
CURVE_H = tuple(float(v) for v in np.round(np.arange(0.04, 0.305, 0.02), 3))
# the modules whose code the bound's figures depend on
_CODE = (Path(__file__).resolve(), Path(demeval.__file__).resolve(), Path(hazards.__file__).resolve(),
         Path(__file__).resolve().parent / "metrics.py")
CACHE_VERSION = 2  # 2: the requirement bound (requirement_point) added


def code_digest() -> str:
    """Hash of the sources the bound's figures come from (this module, metrics, demeval, sil.sim.hazards)."""
    h = hashlib.sha256()
    for f in _CODE:
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:16]


def scenario_digest(sc) -> str:
    """Hash of what the bound reads of a scenario: its meta (kind, seed, sensor, grid, criteria, generator
    digest) and the truth DEM, truth safe-centre map, true positions and rocks (dtype, shape and bytes)."""
    h = hashlib.sha256(json.dumps(sc.meta, sort_keys=True, default=str).encode())
    for name in ("truth_dem", "truth_safe", "truth_pos", "rocks"):
        a = np.ascontiguousarray(getattr(sc, name))
        h.update(f"{name}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def curve(dem, truth_safe, cell, haa, margin, h_values) -> list:
    """Operating curve of a DEM: for each elevation tolerance, the classification's scores against
    truth_safe with the criteria's radius and slope and this margin, sorted by tolerance."""
    pts = []
    for h in sorted(set(float(v) for v in h_values)):
        _, safe, _ = hazards.classify(dem, None, cell, radius=float(haa["radius"]), h_tol=h,
                                      slope_deg=float(haa["slope_deg"]), margin=margin)
        met = metrics(safe, truth_safe)
        pts.append({"h_tol_m": h, "safe_identified_pct": met["safe_identified_pct"],
                    "false_negative_pct": met["false_negative_pct"],
                    "hazards_detected_pct": met["hazards_detected_pct"]})
    return pts


def run_bound(sc, fn_max=0.01, margins=(0.0, 0.1, 0.2), rolloffs=(0.2, 0.5, 1.0), curve_h=CURVE_H,
              log=None) -> dict:
    """The bound at the scenario's closest footprint (bound), summarised for a run's report, with the
    bound's operating curve (the band-limited truth with the best window and margin, over curve_h and the
    best tolerance). Scored against the scenario's truth in the landing-site frame."""
    p0 = closest_footprint_m(sc)
    res = bound(sc, [p0], margins=tuple(margins), fn_max=fn_max, rolloffs=tuple(rolloffs),
                log=log or (lambda *a, **k: None))
    row = res["rows"][0]
    best = row["best"]
    out = {"pixel_m": p0, "slant_range_m": res["closest_slant_range_m"], "fn_max_pct": fn_max,
           "margins_m": list(margins), "rolloffs": list(rolloffs), "score_frame": "landing",
           "best_safe_identified_pct": row["best_safe_identified_pct"], "best": None, "curve": []}
    if best:
        out["best"] = {k: best[k] for k in ("h_tol_m", "margin_m", "rolloff", "safe_identified_pct",
                                            "hazards_detected_pct", "false_negative_pct", "false_positive_pct")}
        d = band_limit(sc.truth_dem.astype(np.float64), sc.grid.cell, 1.0 / p0, best["rolloff"])
        out["curve"] = curve(d, sc.truth_safe, sc.grid.cell, sc.haa, best["margin_m"],
                             list(curve_h) + [best["h_tol_m"]])
    out["requirement"] = requirement_point(sc, p0, rolloffs=tuple(rolloffs))
    return out


def default_cache_dir() -> Path:
    """$HDA_SIL_CACHE/bound, or out/cache/bound under the working directory."""
    return Path(os.environ.get("HDA_SIL_CACHE", "out/cache")) / "bound"


def cache_key(sc, fn_max=0.01, margins=(0.0, 0.1, 0.2), rolloffs=(0.2, 0.5, 1.0), curve_h=CURVE_H) -> dict:
    """The components of a cache entry's key and the key itself (their hash)."""
    comp = {"version": CACHE_VERSION, "scenario": scenario_digest(sc), "code": code_digest(),
            "fn_max": float(fn_max), "margins": [float(v) for v in margins],
            "rolloffs": [float(v) for v in rolloffs], "curve_h": [float(v) for v in curve_h]}
    comp["key"] = hashlib.sha256(json.dumps(comp, sort_keys=True).encode()).hexdigest()[:24]
    return comp


def read_cached(path: Path, comp: dict):
    """The cached summary at path when its recorded components equal comp, else None (missing, unreadable,
    or written for another scenario, code or parameters)."""
    try:
        entry = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(entry, dict) or entry.get("components") != comp or not isinstance(entry.get("bound"), dict):
        return None
    return entry["bound"]


def cached_bound(sc, cache_dir=None, compute=True, log=None, **params):
    """run_bound(sc, **params) through the cache in cache_dir (default_cache_dir): an entry whose key
    components all match is returned as it is; otherwise, with compute, the bound is computed and written
    (atomically); without compute, None. The result carries cache_hit and the entry's path."""
    comp = cache_key(sc, **params)
    d = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = d / f"{sc.kind}-seed{int(sc.seed)}-{comp['key']}.json"
    res = read_cached(path, comp)
    if res is not None:
        return dict(res, cache_hit=True, path=str(path))
    if not compute:
        return None
    res = run_bound(sc, log=log, **params)
    d.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".json")
    with os.fdopen(fd, "w") as f:
        json.dump({"components": comp, "bound": res}, f, indent=1, default=float)
    os.replace(tmp, path)
    return dict(read_cached(path, comp), cache_hit=False, path=str(path))


def table(res: dict) -> str:
    lines = [f"Resolution bound, {res['scenario']['kind']} seed {res['scenario']['seed']} "
             f"({100 * res['truth_hazardous_fraction']:.1f} % of the scored nodes hazardous; closest frame "
             f"{res['closest_slant_range_m']:.0f} m, footprint {res['closest_footprint_m']:.3f} m):", "",
             "| pixel (m) | slant range (m) | DEM RMS floor (cm) | rock peaks | 0.60 x 0.30 m rock: paraboloid / "
             "dome / block | at h_tol, no margin: detected / safe / FN (%) | best safe identified at FN <= "
             f"{res['fn_max_pct']} % (detected; h_tol, margin, roll-off) | with the coarser footprints | paper pair |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        n, b = r["nominal_best"], r["best"]
        rms = min(w["rms_vs_truth_m"] for w in r["windows"])
        rock = max(w["rock_recovery_median"] for w in r["windows"])
        ref = r.get("reference_rock_peaks")
        refs = f"{ref['paraboloid']:.2f} / {ref['dome_p2']:.2f} / {ref['boxy_p4']:.2f}" if ref else "-"
        bs = (f"{b['safe_identified_pct']:.2f} % ({b['hazards_detected_pct']:.2f} %; {b['h_tol_m']:.2f} m, "
              f"{b['margin_m']:.2f} m, {b['rolloff']})") if b else "none"
        lines.append(f"| {r['pixel_m']:.3f} | {r['slant_range_m']:.0f} | {100 * rms:.2f} | {rock:.2f} | {refs} | "
                     f"{n['hazards_detected_pct']:.2f} / {n['safe_identified_pct']:.2f} / "
                     f"{n['false_negative_pct']:.3f} | {bs} | {r['envelope_safe_identified_pct']:.2f} % | "
                     f"{'reachable' if r['paper_pair_reachable'] else 'not reachable'} |")
    lines += ["", "RMS floor: the lowest RMS of the band-limited truth against the truth over the windows; rock "
              "peaks: the highest median peak recovery of the isolated 0.45-0.75 m rocks (sil/demeval.py); "
              "0.60 x 0.30 m rock: the peak kept of that analytic rock alone; at h_tol: the window closest to the "
              "paper's detected and safe identified (98.6 % and 99.7 % lunar, 100 % gantry); with the coarser footprints: the best of this "
              "row and every coarser one (a finer passband can be blurred down to a coarser one)."]
    return "\n".join(lines) + "\n"


def add_arguments(p):
    p.add_argument("--scenario", help="scenario .npz (default: generate --kind/--seed)")
    p.add_argument("--kind", choices=["lunar", "lunar2", "gantry"], default="lunar")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--pixel-m", type=float, nargs="+", default=None,
                   help="footprints to bound (default: the closest frame's, then 2/3, 1/2 and 1/3 of it)")
    p.add_argument("--margins", type=float, nargs="+", default=[0.0, 0.1, 0.2])
    p.add_argument("--fn-max", type=float, default=0.01, help="false negatives allowed, percent of scored nodes")
    p.add_argument("--rolloffs", type=float, nargs="+", default=[0.2, 0.5, 1.0],
                   help="window roll-offs to try, fractions of the band (module doc)")
    p.add_argument("--out", default=None, help="directory for bound.json and bound.md")
    p.add_argument("--for-runs", action="store_true",
                   help="only the run reports' bound (the closest footprint, default margins, windows and FN "
                        "limit): read or fill the cache that runs read (--cache-dir), print its summary")
    p.add_argument("--cache-dir", default=None, help="with --for-runs: the cache (default $HDA_SIL_CACHE/bound, "
                                                     "else out/cache/bound)")


def main(args) -> int:
    if args.scenario:
        sc = scn.load(args.scenario)
    else:
        sc = scn.generate(args.kind, args.seed, progress=True)
    if args.for_runs:
        b = cached_bound(sc, cache_dir=args.cache_dir, log=print)
        bb = b["best"] or {}
        print(f"run-report bound ({'cached' if b['cache_hit'] else 'computed'}, {b['path']}): footprint "
              f"{b['pixel_m']:.3f} m, best safe identified {b['best_safe_identified_pct']:.2f} % at FN <= "
              f"{b['fn_max_pct']:g} %" + (f" (h_tol {bb['h_tol_m']:.2f} m, margin {bb['margin_m']:.2f} m, roll-off "
                                          f"{bb['rolloff']})" if bb else ""))
        return 0
    p0 = closest_footprint_m(sc)
    pixels = args.pixel_m or [p0, p0 * 2 / 3, p0 / 2, p0 / 3]
    res = bound(sc, pixels, margins=tuple(args.margins), fn_max=args.fn_max, rolloffs=tuple(args.rolloffs))
    txt = table(res)
    print()
    print(txt)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "bound.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
        (out / "bound.md").write_text(txt)
        print(f"wrote {out / 'bound.json'} and {out / 'bound.md'}")
    return 0
