"""Resolution bound: the best classification any reconstruction limited to the lidar's passband can reach.

python -m sil bound (--scenario FILE | --kind lunar|gantry --seed N) [--pixel-m P ...] [--fn-max PCT]
                    [--margins M ...] [--out DIR]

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
wrap-around edges), multiply the spectrum by a raised-cosine taper that falls
from 1 at 0.8 f_c to 0 at f_c (an ideal cut would ring), invert. For each
margin, the largest elevation tolerance (0.01 m steps) whose false negatives
stay at or below --fn-max is found by bisection (false negatives do not grow
as the tolerance falls), and the safe ground it keeps is the bound.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import demeval
from . import scenario as scn
from . import truth

PAPER_PAIR = {"hazards_detected_pct": 98.6, "safe_identified_pct": 99.7, "false_negative_pct": 0.01}


def band_limit(dem: np.ndarray, cell: float, fc: float) -> np.ndarray:
    """dem with every spatial frequency above fc (cycles/m, isotropic) removed (module doc).

    fc = inf returns a copy. NaN cells are filled with the mean before the transform and are NaN
    again in the result."""
    z = np.asarray(dem, dtype=np.float64)
    if not math.isfinite(fc):
        return z.copy()
    if not fc > 0:
        raise ValueError("fc must be > 0")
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
    t = np.clip((fc - f) / (0.2 * fc), 0.0, 1.0)
    taper = 0.5 - 0.5 * np.cos(np.pi * t)
    out = np.fft.irfft2(np.fft.rfft2(ext) * taper, s=ext.shape)[:rows, :cols] + plane
    out[~valid] = np.nan
    return out


def closest_footprint_m(sc) -> float:
    """Across-track ground footprint of one pixel of the closest frame: slant range to the target
    (the L-frame origin) times the pixel's angular size."""
    s = sc.sensor
    ifov = math.radians(float(s["fov_deg"])) / float(s["cols"])
    rng = float(np.min(np.linalg.norm(np.asarray(sc.truth_pos, dtype=float), axis=1)))
    return rng * ifov


def best_tolerance(dem, truth_safe, cell, haa, margin, fn_max, h_max=None, h_min=0.05, step=0.01):
    """Largest elevation tolerance on the grid h_min, h_min + step, ..., h_max whose false negatives
    are <= fn_max (percent of scored nodes), by bisection. Returns (h, metrics) or (None, metrics at
    h_min) when even h_min misses more."""
    h_max = float(haa["h_tol"]) if h_max is None else h_max
    grid = np.round(np.arange(h_min, h_max + 0.5 * step, step), 6)

    def score(h):
        _, safe, _ = truth.classify(dem, None, cell, radius=float(haa["radius"]), h_tol=float(h),
                                    slope_deg=float(haa["slope_deg"]), margin=margin)
        return truth.metrics(safe, truth_safe)

    cache = {}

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


def bound(sc, pixels_m, margins=(0.0, 0.1, 0.2), fn_max=0.01, log=print) -> dict:
    """The bound of each footprint in pixels_m (module doc), as a JSON-ready dict."""
    g, haa = sc.grid, sc.haa
    tdem = sc.truth_dem.astype(np.float64)
    p0 = closest_footprint_m(sc)
    r0 = float(np.min(np.linalg.norm(np.asarray(sc.truth_pos, dtype=float), axis=1)))
    rows = []
    for p in pixels_m:
        fc = 1.0 / p
        d = band_limit(tdem, g.cell, fc)
        mask = np.isfinite(d) & np.isfinite(tdem)
        row = {"pixel_m": p, "fc_cyc_per_m": fc, "slant_range_m": r0 * p / p0,
               "rms_vs_truth_m": demeval.rms_error(d, tdem, mask)}
        _, safe, _ = truth.classify(d, None, g.cell, radius=float(haa["radius"]), h_tol=float(haa["h_tol"]),
                                    slope_deg=float(haa["slope_deg"]))
        row["nominal"] = truth.metrics(safe, sc.truth_safe)
        rk = demeval.rock_peaks({"bl": d}, sc.truth_dem, sc.rocks, g)
        row["rock_recovery_median"] = rk["bl"]["median"] if rk.get("n") else float("nan")
        row["rocks"] = int(rk.get("n", 0))
        row["best"] = []
        for m in margins:
            h, met = best_tolerance(d, sc.truth_safe, g.cell, haa, m, fn_max)
            row["best"].append({"margin_m": m, "h_tol_m": h, **met})
        best = max((b for b in row["best"] if b["h_tol_m"] is not None),
                   key=lambda b: b["safe_identified_pct"], default=None)
        row["best_safe_identified_pct"] = best["safe_identified_pct"] if best else 0.0
        row["paper_pair_reachable"] = bool(best and best["safe_identified_pct"] >= PAPER_PAIR["safe_identified_pct"]
                                           and best["hazards_detected_pct"] >= PAPER_PAIR["hazards_detected_pct"])
        log(f"pixel {p:.3f} m (f_c {fc:.2f} cycles/m, slant range {row['slant_range_m']:.0f} m): "
            f"best safe identified {row['best_safe_identified_pct']:.2f} % at FN <= {fn_max} %; "
            f"at h_tol {haa['h_tol']}: {row['nominal']['hazards_detected_pct']:.2f} % detected, "
            f"{row['nominal']['safe_identified_pct']:.2f} % safe, FN {row['nominal']['false_negative_pct']:.3f} %; "
            f"rock peaks {row['rock_recovery_median']:.2f}; RMS {100 * row['rms_vs_truth_m']:.2f} cm")
        rows.append(row)
    m = truth.metrics(sc.truth_safe, sc.truth_safe)
    return {"scenario": {"kind": sc.kind, "seed": int(sc.seed), "path": str(getattr(sc, "path", ""))},
            "closest_footprint_m": p0, "closest_slant_range_m": r0, "fn_max_pct": fn_max,
            "truth_hazardous_fraction": m["truth_hazardous"] / m["scored"] if m["scored"] else float("nan"),
            "paper": PAPER_PAIR, "rows": rows}


def table(res: dict) -> str:
    lines = [f"Resolution bound, {res['scenario']['kind']} seed {res['scenario']['seed']} "
             f"({100 * res['truth_hazardous_fraction']:.1f} % of the scored nodes hazardous; closest frame "
             f"{res['closest_slant_range_m']:.0f} m, footprint {res['closest_footprint_m']:.3f} m):", "",
             "| pixel (m) | slant range (m) | DEM RMS floor (cm) | rock peaks | at h_tol: detected / safe / FN (%) "
             f"| best safe identified at FN <= {res['fn_max_pct']} % (h_tol, margin) | paper pair |",
             "|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        n = r["nominal"]
        b = max((b for b in r["best"] if b["h_tol_m"] is not None), key=lambda b: b["safe_identified_pct"],
                default=None)
        bs = (f"{b['safe_identified_pct']:.2f} % ({b['h_tol_m']:.2f} m, {b['margin_m']:.2f} m; "
              f"{b['hazards_detected_pct']:.2f} % detected)") if b else "none"
        lines.append(f"| {r['pixel_m']:.3f} | {r['slant_range_m']:.0f} | {100 * r['rms_vs_truth_m']:.2f} | "
                     f"{r['rock_recovery_median']:.2f} | {n['hazards_detected_pct']:.2f} / "
                     f"{n['safe_identified_pct']:.2f} / {n['false_negative_pct']:.3f} | {bs} | "
                     f"{'reachable' if r['paper_pair_reachable'] else 'not reachable'} |")
    return "\n".join(lines) + "\n"


def add_arguments(p):
    p.add_argument("--scenario", help="scenario .npz (default: generate --kind/--seed)")
    p.add_argument("--kind", choices=["lunar", "gantry"], default="lunar")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--pixel-m", type=float, nargs="+", default=None,
                   help="footprints to bound (default: the closest frame's, then 2/3, 1/2 and 1/3 of it)")
    p.add_argument("--margins", type=float, nargs="+", default=[0.0, 0.1, 0.2])
    p.add_argument("--fn-max", type=float, default=0.01, help="false negatives allowed, percent of scored nodes")
    p.add_argument("--out", default=None, help="directory for bound.json and bound.md")


def main(args) -> int:
    if args.scenario:
        sc = scn.load(args.scenario)
    else:
        sc = scn.generate(args.kind, args.seed, progress=True)
    p0 = closest_footprint_m(sc)
    pixels = args.pixel_m or [p0, p0 * 2 / 3, p0 / 2, p0 / 3]
    res = bound(sc, pixels, margins=tuple(args.margins), fn_max=args.fn_max)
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
