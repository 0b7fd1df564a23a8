"""Reports of a run: metrics.json's values (jsonable), report.md (report_md) and the table printed
(print_table), beside the paper's figures."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .flight.pil import print_counts
from .score.metrics import paper_figures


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
    if "pil" in m:  # PIL: AArch64 instruction counts of the library calls (sil/flight/pil.py)
        print_counts(m["pil"], file=file)
