"""The flight's operating curve (issue 15 item 5): the flight library's HAA (sil/flight/haa.py, hda_haa_run)
run again on the run's own finished map (the downlinked DEM and confidence) over a sweep of elevation
tolerances, with the flight's other parameters (radius, c_req, step, the margin and slope tolerance it
applied), each safe-centre map scored against the truth the run was scored against (the map frame).

The flight's own point is on the curve: at its applied tolerance the replay gives the downlinked safe map
bit for bit (replay_exact says whether it did). Every link reports the margin and slope tolerance the flight
applied (in process the HAA result, over serial and CAN the SITES header, docs/icd.md 4.3); a result
without them has them recovered from the downlinked maps: the slope tolerance by bisection on the
number of SLOPE cells of the class map (the set of SLOPE cells shrinks as the tolerance grows, and does not
depend on the elevation tolerance or the margin), then the margin by bisection on the number of safe
nodes."""
from __future__ import annotations

import math

import numpy as np

from .flight.haa import run_haa
from .sim.hazards import CLASS_SLOPE, SAFE_YES
from .score.metrics import metrics

# elevation tolerances of the sweep, m (the flight's applied one is added)
SWEEP_H = tuple(float(v) for v in np.round(np.arange(0.02, 0.305, 0.01), 3))
HAA_KEYS = ("radius_m", "c_req", "step", "vehicle_pos", "vehicle_att", "divert_max_m", "n_sites")


def replay_params(params: dict, h_tol: float, slope_tol_rad: float, margin_m: float) -> dict:
    """The run's HAA parameters with the operating point given as is (h_tol_psf 0)."""
    p = {k: params[k] for k in HAA_KEYS if k in params}
    p.update(h_tol_m=float(h_tol), slope_tol_rad=float(slope_tol_rad), margin_m=float(margin_m), h_tol_psf=0)
    return p


def _bisect(count, target, lo, hi, decreasing=True, steps=48):
    """A value in [lo, hi] where count(value) == target for a count monotone in the value (non-increasing
    when decreasing), or None. count(lo) and count(hi) are evaluated first."""
    c_lo, c_hi = count(lo), count(hi)
    if c_lo == target:
        return lo
    if c_hi == target:
        return hi
    sgn = 1 if decreasing else -1
    if not (sgn * c_lo > sgn * target > sgn * c_hi):
        return None
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        c = count(mid)
        if c == target:
            return mid
        if sgn * c > sgn * target:
            lo = mid
        else:
            hi = mid
    return None


def recover_point(maps: dict, grid, params: dict, op: dict) -> dict:
    """The operating point the flight applied: h_tol, slope tolerance and margin, the reported ones where the
    link reports them, else recovered from the downlinked class and safe maps (module doc)."""
    dem, hits = maps["dem"], maps["confidence"]
    h = op.get("h_tol_used_m")
    h = float(params["h_tol_m"]) if h is None or not math.isfinite(h) else float(h)
    slope = op.get("slope_tol_used_rad")
    margin = op.get("margin_used_m")
    src = "reported" if slope is not None and margin is not None else "recovered from the downlinked maps"
    m0 = float(params.get("margin_m", 0.0))
    if slope is None:
        target = int(np.count_nonzero(np.asarray(maps["class"]) & CLASS_SLOPE))

        def n_slope(s):
            return int(np.count_nonzero(run_haa(dem, hits, grid, **replay_params(params, h, s, m0))[0] & CLASS_SLOPE))
        nominal = float(params["slope_tol_rad"])
        slope = _bisect(n_slope, target, 0.01, nominal, decreasing=True)
        slope = nominal if slope is None else slope
    if margin is None:
        target = int(np.count_nonzero(np.asarray(maps["safe"]) == SAFE_YES))

        def n_safe(mg):
            return int(np.count_nonzero(run_haa(dem, hits, grid, **replay_params(params, h, slope, mg))[1] == SAFE_YES))
        margin = _bisect(n_safe, target, m0, m0 + 1.0, decreasing=True)
        margin = m0 if margin is None else margin
    return {"h_tol_m": h, "slope_tol_rad": float(slope), "margin_m": float(margin), "source": src}


def flight_curve(maps: dict, grid, params: dict, op: dict, truth_safe, fn_max=0.01, sweep=SWEEP_H) -> dict:
    """The operating curve of the run's finished map (module doc): points (h_tol_m, safe identified, FN,
    hazards detected), the flight's point, whether the replay at it equals the downlinked safe map, and
    the best safe identified on the curve at FN <= fn_max."""
    pt = recover_point(maps, grid, params, op)
    hs = sorted(set([float(v) for v in sweep] + [pt["h_tol_m"]]))
    pts, exact = [], None
    for h in hs:
        _, safe, _ = run_haa(maps["dem"], maps["confidence"], grid,
                             **replay_params(params, h, pt["slope_tol_rad"], pt["margin_m"]))
        met = metrics(safe, truth_safe)
        pts.append({"h_tol_m": h, "safe_identified_pct": met["safe_identified_pct"],
                    "false_negative_pct": met["false_negative_pct"],
                    "hazards_detected_pct": met["hazards_detected_pct"]})
        if h == pt["h_tol_m"]:
            exact = bool(np.array_equal(safe, np.asarray(maps["safe"])))
            flight = dict(pts[-1])
    ok = [p for p in pts if p["false_negative_pct"] <= fn_max]
    best = max(ok, key=lambda p: p["safe_identified_pct"]) if ok else None
    return {"points": pts, "flight": flight, "replay_exact": exact, "applied": dict(pt, slope_tol_deg=math.degrees(
        pt["slope_tol_rad"])), "fn_max_pct": fn_max, "best_at_fn_max": best, "score_frame": "map"}
