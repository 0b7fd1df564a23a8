"""Issue 15 item 4 study: how the inverse filter's iterations N and gain beta move the onboard operating point
and the map's own operating curve, without re-running the descent for every setting.

One descent per scenario (the flight library in process, the run's prior poses, as `sil run --link inproc`);
then the context is copied, and for every (N, beta) the copy is restored, the filter fields of the context's
configuration are set, and hda_finish_dem, hda_run_haa (the flight's requirement-derived operating point)
and the operating curve (sil/opcurve.py) run on that map. Scores as sil run's (map frame). It copies and edits the context
through the binding's private buffer (Fsw._ctx): a study tool, not a harness command.

.venv/bin/python scripts/filter_study.py --scenario /work/scen/lunar-seed1-s1.npz --out out/study/lunar1.json
    [--grid N:beta,N:beta,...] [--set sr.filter_policy=1]
"""
from __future__ import annotations

import argparse
import ctypes as C
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sil.flight.config import FLIGHT_HAA, flight_config, haa_params, parse_overrides  # noqa: E402
from sil.flight.inproc import InprocFlight  # noqa: E402
from sil.opcurve import flight_curve  # noqa: E402
from sil.report import jsonable  # noqa: E402
from sil.run import operating_point, push_frames  # noqa: E402
from sil.score.metrics import score  # noqa: E402
from sil.sim import scenario as scn  # noqa: E402

DEFAULT_GRID = ("6:1.0,2:1.0,3:1.0,4:1.0,5:1.0,8:1.0,10:1.0,12:1.0,"
                "6:0.6,6:0.8,6:1.2,6:1.4,6:1.6,4:1.4,3:1.6,8:0.8")


# the operating curve's tolerances: every 5 mm (sil/opcurve.py's sweep is every 10 mm)
SWEEP = tuple(float(v) for v in np.round(np.arange(0.02, 0.3025, 0.005), 4))


def sites_list(res) -> list:
    """The HAA result's sites as plain dicts (as sil run's metrics)."""
    return [{k: (float(v) if isinstance(v, (float, np.floating)) else int(v)) for k, v in st.items()}
            for st in res["sites"]]


def sr_offset(raw: bytes, cfg) -> int:
    """Offset of the configuration's hda_sr_cfg_t inside the context (its bytes found once)."""
    pat = bytes(cfg.sr)
    off = raw.find(pat)
    if off < 0 or raw.find(pat, off + 1) >= 0:
        raise RuntimeError("hda_sr_cfg_t not found once in the context")
    return off


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--grid", default=DEFAULT_GRID, help="N:beta pairs")
    ap.add_argument("--set", action="append", default=[], help="configuration override of the descent")
    ap.add_argument("--no-curve", action="store_true")
    a = ap.parse_args()
    sc = scn.load(a.scenario)
    fl = InprocFlight()
    fl.configure(flight_config(sc, parse_overrides(a.set)))
    t0 = time.perf_counter()
    frames = push_frames(fl, sc, "prior", False, False)
    t_desc = time.perf_counter() - t0
    fsw = fl.fsw
    size = fsw.ctx_size
    snap = C.create_string_buffer(size)
    C.memmove(snap, fsw._ctx, size)
    off = sr_offset(snap.raw, fsw.cfg)
    rows = []
    for pair in a.grid.split(","):
        n_s, b_s = pair.split(":")
        C.memmove(fsw._ctx, snap, size)
        sr = type(fsw.cfg.sr).from_buffer(fsw._ctx, off)
        sr.filter_iters = int(n_s)
        sr.filter_gain = float(b_s)
        t1 = time.perf_counter()
        fl.finish()
        t2 = time.perf_counter()
        params = haa_params(sc, frames.poses[-1, :3], frames.poses[-1, 3:], None)
        res = fl.run_haa(params)
        maps = fl.maps()
        m = score(sc, maps, frames.poses, sites_list(res), min_hits=int(FLIGHT_HAA["c_req"]))
        truth_safe = m.pop("_truth_safe_map")
        op = operating_point(res, params)
        row = {"N": int(n_s), "beta": float(b_s), "h_tol_used_m": op["h_tol_used_m"], "ref_peak_m": op["ref_peak_m"],
               "sigma_dem_m": op["sigma_dem_m"], "p_detect": op["p_detect"], "op_met": op["op_met"],
               "safe_identified_pct": m["safe_identified_pct"], "false_negative_pct": m["false_negative_pct"],
               "hazards_detected_pct": m["hazards_detected_pct"], "time_finish_s": t2 - t1}
        if not a.no_curve:
            cur = flight_curve(maps, sc.grid, params, op, truth_safe, sweep=SWEEP)
            b = cur["best_at_fn_max"]
            row["curve_best_safe_pct"] = b["safe_identified_pct"] if b else None
            row["curve_best_h_tol_m"] = b["h_tol_m"] if b else None
            row["curve"] = cur["points"]
        rows.append(row)
        print(f"N={row['N']:2d} beta={row['beta']:.2f} h_tol={row['h_tol_used_m']:.4f} "
              f"safe={row['safe_identified_pct']:.2f} FN={row['false_negative_pct']:.4f} "
              f"best={row.get('curve_best_safe_pct')} @ {row.get('curve_best_h_tol_m')}", flush=True)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(jsonable({"scenario": a.scenario, "descent_s": t_desc, "rows": rows,
                                                "psf": fsw.psf().tolist(), "cell_m": float(sc.grid.cell)}),
                                      indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
