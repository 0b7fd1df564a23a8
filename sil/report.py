"""Reports of a run: metrics.json's values (jsonable), report.md (report_md) and the table printed
(print_table), beside the paper's figures."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .flight.link.msg import haa_default
from .flight.pil import print_counts
from .score.metrics import paper_figures



def _prior_anchor(m: dict) -> str:
    """The relative pose error against the first frame's prior, when the run re-anchored (docs/algorithms.md,
    Registration, "Re-anchoring"): what the start-up offset was."""
    if m.get("pose_error_rel_ground_rms_m_prior_anchor") is None:
        return ""
    return (f"; {m['pose_error_rel_ground_rms_m_prior_anchor']:.4f} m "
            f"({m['pose_error_rel_ground_px_rms_prior_anchor']:.3f} px) against the first frame's prior")

def jsonable(o):
    """o with numpy values as Python ones and non-finite floats as None (JSON-ready)."""
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        return float(o) if math.isfinite(o) else None
    return o


def _f(v, fmt, na="n/a"):
    return na if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def bound_of(m: dict):
    """The run's resolution bound (metrics['resolution_bound']) when it is available, else None."""
    b = m.get("resolution_bound")
    return b if b and b.get("available") and b.get("best") else None


def bound_lines(m: dict) -> list:
    """Sentences on the resolution bound and the flight's operating curve, for report.md and the table."""
    b, c = bound_of(m), m.get("operating_curve")
    out = []
    if b:
        bb = b["best"]
        share = 100.0 * m["safe_identified_pct"] / bb["safe_identified_pct"] if bb["safe_identified_pct"] else None
        out.append(f"Resolution bound (what this lidar and descent allow: the truth band-limited at the closest "
                   f"footprint {b['pixel_m']:.3f} m, best safe identified at FN <= {b['fn_max_pct']:g} %): "
                   f"{bb['safe_identified_pct']:.2f} % safe identified, {bb['hazards_detected_pct']:.2f} % detected, "
                   f"FN {bb['false_negative_pct']:.4f} % (h_tol {bb['h_tol_m']:.2f} m, margin {bb['margin_m']:.2f} m, "
                   f"roll-off {bb['rolloff']}); this run's safe identified is {_f(share, '.1f')} % of it"
                   f"{' (cached)' if b.get('cache_hit') else ''}.")
        rq = b.get("requirement")
        if rq:
            rs = 100.0 * m["safe_identified_pct"] / rq["safe_identified_pct"] if rq["safe_identified_pct"] else None
            out.append(f"Requirement bound (the same band-limited truth at the largest tolerance that still flags the "
                       f"design-reference rock, a paraboloid {rq['ref_height_m']:.3f} m high and {rq['ref_diameter_m']:.2f} m "
                       f"wide, which keeps {rq['ref_peak_frac']:.3f} of its peak: h_tol {rq['h_tol_m']:.3f} m): "
                       f"{rq['safe_identified_pct']:.2f} % safe identified, FN {rq['false_negative_pct']:.4f} %; "
                       f"this run's safe identified is {_f(rs, '.1f')} % of it. A tolerance above it misses that rock "
                       f"even without noise.")
    else:
        rb = m.get("resolution_bound") or {}
        out.append("Resolution bound: " + (rb.get("note") or "not computed") + ".")
    if c:
        f, best = c["flight"], c.get("best_at_fn_max")
        a = c["applied"]
        out.append(f"Operating curve (the flight's HAA replayed on this run's map over elevation tolerances, slope "
                   f"tolerance {a['slope_tol_deg']:.3f} deg and margin {a['margin_m']:.3f} m {a['source']}; replay "
                   f"at the flight's tolerance equal to the downlinked safe map: {c['replay_exact']}): at the "
                   f"flight's h_tol {f['h_tol_m']:.4f} m {f['safe_identified_pct']:.2f} % safe, FN "
                   f"{f['false_negative_pct']:.4f} %; best at FN <= {c['fn_max_pct']:g} % on this map: "
                   + (f"{best['safe_identified_pct']:.2f} % at h_tol {best['h_tol_m']:.2f} m." if best else "none."))
    return out


def report_md(m: dict) -> str:
    b = bound_of(m)
    lines = [f"# SIL run: {m['scenario']['kind']} seed {m['scenario']['seed']} over {m['link']}", "",
             "| metric | this run | paper | resolution bound (best at FN <= 0.01 %) |", "|---|---|---|---|"]
    for k, label in (("hazards_detected_pct", "hazards detected (%)"), ("safe_identified_pct", "safe identified (%)"),
                     ("false_positive_pct", "false positives (% of scored)"),
                     ("false_negative_pct", "false negatives (% of scored)")):
        lines.append(f"| {label} | {m[k]:.3f} | {paper_figures(m['scenario']['kind'])[k]:g} | "
                     f"{_f(b['best'][k] if b else None, '.3f')} |")
    lines += [f"| top site truly safe | {m['top_site_truly_safe']} | | |",
              f"| top site's clearance to truth-unsafe centres (m) | {_f(m.get('top_site_clearance_m'), '.2f')} | | |",
              f"| top site's clearance to the map's unsafe centres, onboard (m; asked: "
              f"{_f(m.get('haa', {}).get('clear_m', haa_default()['clear_m']), '.2f')}) | "
              f"{_f(m['sites'][0].get('clearance_m') if m.get('sites') else None, '.2f')} | | |",
              f"| sites truly safe | {sum(m['sites_truly_safe'])}/{m['n_sites']} | | |",
              f"| **pose error relative to the anchor (registration), ground RMS (m)** | "
              f"**{m['pose_error_rel_ground_rms_m']:.4f}** ({m['pose_error_rel_ground_px_rms']:.3f} px){_prior_anchor(m)} | | |",
              f"| pose error absolute (dominated by the anchor's prior error), ground RMS (m) | "
              f"{m['pose_error_ground_rms_m']:.4f} | | |",
              f"| DEM RMS error (m) | {m['dem_rms_error_m']:.4f} (before filter {m['dem_raw_rms_error_m']:.4f}) | | |",
              f"| frames | {m['frames']} at {m['frames_per_s']:.1f} frames/s | | |", "",
              f"Registration: {m['reg_status_counts']}. Scored nodes {m['scored']}: "
              f"{m['truth_hazardous']} truth-hazardous, {m['truth_safe']} truth-safe; "
              f"{m['false_negative']} false negatives, {m['false_positive']} false positives.", ""]
    lines += [*bound_lines(m), ""]
    cd = m.get("class_detection")
    if cd:
        lines += [f"Pixel-by-pixel hazard classification (the paper's scoring): the flight's class map against the "
                  f"truth class map in the map frame, over the {cd['scored_cells']} cells truth scores:", "",
                  "| class | truth cells | detected (%) | false alarms (cells) | false alarms (% of the other cells) |",
                  "|---|---|---|---|---|"]
        for name in ("rock", "hole", "slope"):
            c = cd[name]
            lines.append(f"| {name} | {c['truth_cells']} | {_f(c['detected_pct'], '.2f')} | {c['false_alarm_cells']} | "
                         f"{_f(c['false_alarm_pct'], '.3f')} |")
        lines.append("")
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
    """The table of `make demo`, `python -m sil demo` and `python -m sil run` (docs/accuracy.md, "Run report
    and demo table")."""
    def pr(*a):
        print(*a, file=file)
    b = bound_of(m)
    paper = paper_figures(m["scenario"]["kind"])
    rows = [("hazards detected (%)", "hazards_detected_pct"), ("safe identified (%)", "safe_identified_pct"),
            ("false positives (%)", "false_positive_pct"), ("false negatives (%)", "false_negative_pct")]
    pr(f"{'metric':<36}{'this run':>12}{'paper':>10}{'bound':>10}")
    for label, k in rows:
        pr(f"{label:<36}{m[k]:>12.3f}{paper[k]:>10g}{_f(b['best'][k] if b else None, '.3f'):>10}")
    if b:
        bb = b["best"]
        pr(f"  bound: what this lidar and descent allow, best safe identified at FN <= {b['fn_max_pct']:g} % "
           f"(footprint {b['pixel_m']:.3f} m, h_tol {bb['h_tol_m']:.2f} m, margin {bb['margin_m']:.2f} m"
           f"{', cached' if b.get('cache_hit') else ''})")
        pr(f"{'safe identified / bound (%)':<36}{100.0 * m['safe_identified_pct'] / bb['safe_identified_pct']:>12.1f}")
        rq = b.get("requirement")
        if rq:
            pr(f"{'requirement bound: safe identified (%)':<36}{rq['safe_identified_pct']:>12.3f}  FN "
               f"{rq['false_negative_pct']:.4f} % at h_tol {rq['h_tol_m']:.3f} m (the band-limited truth at the "
               f"tolerance that flags the {rq['ref_diameter_m']:.2f} m wide reference rock)")
            if rq["safe_identified_pct"]:
                pr(f"{'safe identified / requirement bound (%)':<36}"
                   f"{100.0 * m['safe_identified_pct'] / rq['safe_identified_pct']:>12.1f}")
    else:
        pr(f"  bound: {(m.get('resolution_bound') or {}).get('note', 'not computed')}")
    c = m.get("operating_curve")
    if c and c.get("best_at_fn_max"):
        best = c["best_at_fn_max"]
        pr(f"{'this map, best at FN <= %g %% (%%)' % c['fn_max_pct']:<36}{best['safe_identified_pct']:>12.3f}"
           f"  (h_tol {best['h_tol_m']:.2f} m; the flight's {c['flight']['h_tol_m']:.4f} m)")
    pr(f"{'top site truly safe':<36}{str(m['top_site_truly_safe']):>12}")
    if m.get("top_site_clearance_m") is not None:
        pr(f"{'top site clearance (m)':<36}{m['top_site_clearance_m']:>12.2f}  to the nearest truth-unsafe centre")
    pr(f"{'sites truly safe':<36}{sum(m['sites_truly_safe']):>9}/{m['n_sites']:<2}")
    pr(f"{'pose error, registration (m)':<36}{m['pose_error_rel_ground_rms_m']:>12.4f}  ground RMS relative to the "
       f"anchor ({m['pose_error_rel_ground_px_rms']:.3f} px){_prior_anchor(m)}")
    pr(f"{'pose error, absolute (m)':<36}{m['pose_error_ground_rms_m']:>12.4f}  dominated by the anchor's prior error")
    fs = m.get("fn_split")
    if fs:
        pr(f"{'FN rocks 0.30-0.35 m / larger (%)':<36}{fs['fn_rock_near_pct']:>12.4f} / {fs['fn_rock_large_pct']:.4f}")
        pr(f"{'FN slopes <= 0.5 deg over / steeper':<36}{fs['fn_slope_near_pct']:>12.4f} / {fs['fn_slope_steep_pct']:.4f}"
           f"  (%; largest missed rock {fs['max_missed_height_m']:.3f} m, slope {fs['max_missed_slope_deg']:.2f} deg)")
    cd = m.get("class_detection")
    if cd:
        pr(f"{'per-cell class':<36}{'truth cells':>12}{'detected %':>12}{'false alarms':>14}")
        for name in ("rock", "hole", "slope"):
            cc = cd[name]
            pr(f"{'  ' + name:<36}{cc['truth_cells']:>12}{_f(cc['detected_pct'], '.2f'):>12}"
               f"{cc['false_alarm_cells']:>14}")
    pr(f"{'DEM RMS error (m)':<36}{m['dem_rms_error_m']:>12.4f}")
    pr(f"{'frames/s (' + m['link'] + ')':<36}{m['frames_per_s']:>12.1f}")
    if "pil" in m:  # PIL: AArch64 instruction counts of the library calls (sil/flight/pil.py)
        print_counts(m["pil"], file=file)
