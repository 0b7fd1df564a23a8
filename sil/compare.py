"""Side by side with established tools: DEM gridding (GDAL gdal_grid), registration (small_gicp, KISS-ICP), HAA (numpy).

python -m sil compare --scenario FILE | --kind lunar|gantry [--seed N] [--small] [--out DIR]

In one run on one scenario:
 (a) DEM gridding: the flight library's frames are pushed with the flight's own
     registered poses and registration off (so only back-projection and the
     inverse filter run); the same points (pixel centres back-projected with
     those poses, valid returns only) are written as x,y,z and gridded onto the
     same grid by `gdal_grid` (average and invdistnn methods). RMS error against
     the truth DEM in the map frame over the cells every method covers; time.
 (b) Registration: the same frames registered frame to map by small_gicp (GICP,
     map = the points of the previous frames placed with its own poses) and by
     KISS-ICP (its VoxelHashMap and point-to-point registration), each started,
     like the flight, from the navigation prior corrected by its previous frame's
     correction, the first frame anchored on its prior. Ground error relative to
     the anchor (as sil/score/metrics.py scores it) and time per frame.
 (c) HAA: sil.sim.hazards.classify (numpy) against hda_haa_run on the flight DEM, same
     criteria: agreement of the safe and class maps, time.
The flight runs go through the flight interface in process (sil/flight/inproc.py) with the
configuration of a run (sil/flight/config.py): the ranges quantised as a link carries them, so the
flight maps here are those of `python -m sil run --link inproc`.
`gdal_grid` comes from Debian gdal-bin (`make compare` installs it); small_gicp and
kiss-icp from sil/requirements-compare.txt. A missing tool is reported, not fatal.
"""
from __future__ import annotations

import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .campaign import SMALL
from .flight import haa as hb
from .flight.config import FLIGHT_HAA, flight_config, haa_params
from .flight.inproc import InprocFlight
from .report import jsonable
from .run import frame_prior
from .score.metrics import ground_error, relative_ground_errors
from .score.truth import truth_in_map_frame
from .sim import geometry as geo
from .sim import hazards
from .sim import scenario as scn
from .sim.grid import Grid


def _pose_mat(pos, quat) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = geo.quat_to_rot(quat)
    t[:3, 3] = pos
    return t


def _mat_pose(t) -> np.ndarray:
    return np.concatenate([t[:3, 3], geo.quat_normalize(geo.rot_to_quat(t[:3, :3]))])


def frame_points(sc, k: int, dirs=None) -> np.ndarray:
    """Sensor-frame points of frame k's valid returns (pixel centres)."""
    d = (sc.pixel_dirs() if dirs is None else dirs).reshape(-1, 3)
    r = np.asarray(sc.range[k], float).reshape(-1)
    ok = np.isfinite(r) & (r > 0) & (np.asarray(sc.flags[k]).reshape(-1) == 0)
    return d[ok] * r[ok, None]


def run_flight(sc, priors=None, reg=True):
    """The flight in process over sc's frames (priors: N x 7 poses sent instead of the navigation prior;
    reg False: registration off). Returns (the adapter after finish, poses, per-frame push times, finish
    time)."""
    fl = InprocFlight()
    fl.configure(flight_config(sc, None if reg else {"reg": {"enable": 0}}))
    n = sc.n_frames
    poses = np.zeros((n, 7))
    dt = np.zeros(n)
    for k in range(n):
        prior = frame_prior(sc, k) if priors is None else tuple(priors[k])
        t0 = time.perf_counter()
        r = fl.push_frame(k + 1, float(sc.t[k]), sc.range[k], prior, sc.flags[k])
        dt[k] = time.perf_counter() - t0
        poses[k, :3], poses[k, 3:] = r["t"], r["q"]
    t0 = time.perf_counter()
    fl.finish()
    t_fin = time.perf_counter() - t0
    return fl, poses, dt, t_fin


# ------------------------------------------------------------------ (a) gridding
def gdal_grid_dem(points: np.ndarray, grid: Grid, method: str, workdir: Path) -> tuple[np.ndarray, float]:
    """Grid x,y,z points with gdal_grid onto grid (row 0 at y0); returns (dem NaN = empty, seconds)."""
    csv = workdir / "points.csv"
    if not csv.exists():
        with open(csv, "w") as f:
            f.write("x,y,z\n")
            np.savetxt(f, points, fmt="%.4f", delimiter=",")
        (workdir / "points.vrt").write_text(
            '<OGRVRTDataSource><OGRVRTLayer name="points"><SrcDataSource>' + str(csv) +
            '</SrcDataSource><GeometryType>wkbPoint</GeometryType>'
            '<GeometryField encoding="PointFromColumns" x="x" y="y" z="z"/></OGRVRTLayer></OGRVRTDataSource>')
    out = workdir / f"dem_{method.split(':')[0]}.bin"
    x1, y1 = grid.x0 + grid.cols * grid.cell, grid.y0 + grid.rows * grid.cell
    cmd = ["gdal_grid", "-q", "-l", "points", "-a", method, "-txe", repr(grid.x0), repr(x1), "-tye", repr(grid.y0),
           repr(y1), "-outsize", str(grid.cols), str(grid.rows), "-ot", "Float32", "-of", "ENVI",
           str(workdir / "points.vrt"), str(out)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    dt = time.perf_counter() - t0
    # gdal_grid writes north-up rasters (row 0 at y0 + rows * cell, whatever the order of -tye);
    # the flight grid has row 0 at y0 (south): flip
    z = np.fromfile(out, dtype=np.float32).reshape(grid.rows, grid.cols)[::-1]
    z = np.where(np.isfinite(z) & (z > -1e30), z, np.nan)
    return z, dt


def compare_gridding(sc, flight_poses, log=print) -> dict:
    grid = sc.grid
    t_dem, _, _ = truth_in_map_frame(sc, flight_poses)
    fl, _, dt, t_fin = run_flight(sc, priors=flight_poses, reg=False)
    maps = fl.maps()
    ours, raw, hits = maps["dem"], maps["dem_raw"], maps["confidence"]
    t_ours = float(dt.sum() + t_fin)
    dirs = sc.pixel_dirs()
    t0 = time.perf_counter()
    pts = []
    for k in range(sc.n_frames):
        p = frame_points(sc, k, dirs)
        pts.append(p @ geo.quat_to_rot(flight_poses[k, 3:]).T + flight_poses[k, :3])
    pts = np.concatenate(pts)
    t_bp = time.perf_counter() - t0
    res = {"points": int(len(pts)), "cells": int(grid.rows * grid.cols), "cell_m": grid.cell,
           "methods": {}, "time_backproject_numpy_s": t_bp}
    dems = {"flight (back-projection + inverse filter)": (ours, t_ours),
            "flight back-projection only (dem_raw)": (raw, t_ours)}
    if shutil.which("gdal_grid") is None:
        res["gdal_missing"] = "gdal_grid not found (Debian gdal-bin; `make compare` installs it)"
        log("compare: " + res["gdal_missing"])
    else:
        r_avg = grid.cell  # search radius: one cell (the points are ~cell/2 apart after all frames)
        with tempfile.TemporaryDirectory() as td:
            for label, method in (
                    ("gdal_grid average", f"average:radius1={r_avg}:radius2={r_avg}:min_points=1:nodata=nan"),
                    ("gdal_grid invdistnn (power 2)",
                     f"invdistnn:power=2.0:radius={1.5 * r_avg}:max_points=16:min_points=1:nodata=nan")):
                try:
                    dems[label] = gdal_grid_dem(pts, grid, method, Path(td))
                except subprocess.CalledProcessError as e:
                    res.setdefault("errors", {})[label] = e.stderr.decode(errors="replace")[-400:]
    mask = (hits >= int(FLIGHT_HAA["c_req"])) & np.isfinite(t_dem)
    for z, _ in dems.values():
        mask &= np.isfinite(z)
    res["common_cells"] = int(mask.sum())
    for label, (z, t) in dems.items():
        e = (z - t_dem)[mask]
        res["methods"][label] = {"rms_error_m": float(np.sqrt(np.mean(e * e))), "time_s": float(t),
                                 "coverage_pct": 100.0 * float(np.mean(np.isfinite(z)))}
    return res


# ------------------------------------------------------------------ (b) registration
def _register_loop(sc, align, add_to_map):
    """Frame-to-map loop shared by the peers: frame 0 at its prior (the anchor), frame k started from
    E_{k-1} T_prior,k with E_{k-1} = T_est,k-1 T_prior,k-1^-1; align(points, init) -> T; add_to_map(points, T)."""
    dirs = sc.pixel_dirs()
    n = sc.n_frames
    poses = np.zeros((n, 7))
    dt = np.zeros(n)
    corr = np.eye(4)
    for k in range(n):
        p = frame_points(sc, k, dirs)
        prior = _pose_mat(sc.prior_pos[k], sc.prior_quat[k])
        init = corr @ prior
        t0 = time.perf_counter()
        t = init if k == 0 else align(p, init)
        add_to_map(p, t)
        dt[k] = time.perf_counter() - t0
        corr = t @ np.linalg.inv(prior)
        poses[k] = _mat_pose(t)
    return poses, dt


def reg_small_gicp(sc, max_corr=1.0, ds=0.25, map_frames=10):
    import small_gicp
    world = []

    def align(p, init):
        tgt = np.concatenate(world[-map_frames:])
        r = small_gicp.align(tgt, p, init, registration_type="GICP", downsampling_resolution=ds,
                             max_correspondence_distance=max_corr, num_threads=1, max_iterations=30)
        return np.asarray(r.T_target_source)

    def add(p, t):
        world.append(p @ t[:3, :3].T + t[:3, 3])

    return _register_loop(sc, align, add)


def reg_kiss_icp(sc, voxel=0.5, max_corr=1.0, kernel=0.3):
    from kiss_icp.mapping import VoxelHashMap
    from kiss_icp.registration import Registration
    vmap = VoxelHashMap(voxel_size=voxel, max_distance=5000.0, max_points_per_voxel=20)
    reg = Registration(max_num_iterations=500, convergence_criterion=1e-4, max_num_threads=1)

    def align(p, init):
        return np.asarray(reg.align_points_to_map(p, vmap, init, max_corr, kernel))

    def add(p, t):
        vmap.update(p, t)

    return _register_loop(sc, align, add)


def _reg_stats(sc, poses, dt) -> dict:
    dirs = sc.pixel_dirs()
    rel = relative_ground_errors(sc, poses, dirs)
    g = np.array([ground_error(poses[k, :3], poses[k, 3:], sc.truth_pos[k], sc.truth_quat[k], dirs,
                                  sc.range[k]) for k in range(sc.n_frames)])
    return {"rel_ground_rms_m": float(np.sqrt(np.nanmean(rel * rel))), "rel_ground_max_m": float(np.nanmax(rel)),
            "abs_ground_rms_m": float(np.sqrt(np.nanmean(g * g))),
            "time_per_frame_ms": 1e3 * float(np.mean(dt[1:])) if len(dt) > 1 else float("nan")}


def compare_registration(sc, flight_poses, t_flight_frame, t_grid_frame, log=print) -> dict:
    res = {"methods": {}}
    prior = np.concatenate([sc.prior_pos, sc.prior_quat], axis=1)
    res["methods"]["navigation prior (no registration)"] = _reg_stats(sc, prior, np.zeros(sc.n_frames))
    st = _reg_stats(sc, flight_poses, t_flight_frame)
    st["time_per_frame_ms_registration_only"] = 1e3 * float(np.mean((t_flight_frame - t_grid_frame)[1:]))
    res["methods"]["flight (hda_push_frame, incl. DEM update)"] = st
    for label, fn in (("small_gicp GICP", reg_small_gicp), ("KISS-ICP", reg_kiss_icp)):
        try:
            poses, dt = fn(sc)
        except ImportError as e:
            res.setdefault("missing", {})[label] = str(e)
            log(f"compare: {label} not installed ({e}); pip install -r sil/requirements-compare.txt")
            continue
        res["methods"][label] = _reg_stats(sc, poses, dt)
    return res


# ------------------------------------------------------------------ (c) HAA
def compare_haa(sc, fl, flight_poses) -> dict:
    maps = fl.maps()
    dem, hits = maps["dem"], maps["confidence"]
    params = haa_params(sc, flight_poses[-1, :3], flight_poses[-1, 3:])
    t0 = time.perf_counter()
    c_cls, c_safe, _ = hb.run_haa(dem, hits, sc.grid, **params)
    t_c = time.perf_counter() - t0
    t0 = time.perf_counter()
    r_cls, r_safe, _ = hazards.classify(dem, hits, sc.grid.cell, params["radius_m"], params["h_tol_m"],
                                   math.degrees(params["slope_tol_rad"]), c_req=int(params["c_req"]),
                                   margin=float(params["margin_m"]))
    t_r = time.perf_counter() - t0
    both = (c_safe != 255) | (r_safe != 255)
    agree = float(np.mean(c_safe[both] == r_safe[both])) if both.any() else float("nan")
    return {"cells": int(dem.size), "safe_map_agreement_pct": 100.0 * agree,
            "class_map_agreement_pct": 100.0 * float(np.mean(c_cls == r_cls)),
            "c_safe_where_ref_hazardous": int(np.sum((c_safe == 1) & (r_safe == 0))),
            "time_flight_s": t_c, "time_numpy_s": t_r}


# ------------------------------------------------------------------ driver
def machine() -> str:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def compare(sc, log=print) -> dict:
    fl, flight_poses, t_frame, t_fin = run_flight(sc)
    out = {"scenario": {"kind": sc.kind, "seed": int(sc.seed), "path": str(sc.path or ""), "frames": sc.n_frames,
                        "fpa": f"{sc.sensor['cols']}x{sc.sensor['rows']}",
                        "grid": f"{sc.grid.rows}x{sc.grid.cols} @ {sc.grid.cell} m"}, "machine": machine()}
    log("compare: (a) DEM gridding")
    out["gridding"] = compare_gridding(sc, flight_poses, log)
    _, _, t_grid, _ = run_flight(sc, priors=flight_poses, reg=False)
    log("compare: (b) registration")
    out["registration"] = compare_registration(sc, flight_poses, t_frame, t_grid, log)
    log("compare: (c) HAA")
    out["haa"] = compare_haa(sc, fl, flight_poses)
    return out


def table(res: dict) -> str:
    L = [f"Scenario {res['scenario']}", f"Machine: {res['machine']}", "",
         "(a) DEM gridding, same registered points "
         f"({res['gridding']['points']} points, {res['gridding']['common_cells']} common cells)",
         f"{'method':<46}{'RMS err (m)':>12}{'time (s)':>10}{'cover %':>9}"]
    for k, v in res["gridding"]["methods"].items():
        L.append(f"{k:<46}{v['rms_error_m']:>12.4f}{v['time_s']:>10.2f}{v['coverage_pct']:>9.1f}")
    L += ["", "(b) registration, frame to map",
          f"{'method':<46}{'rel RMS (m)':>12}{'rel max (m)':>12}{'abs RMS (m)':>12}{'ms/frame':>10}"]
    for k, v in res["registration"]["methods"].items():
        L.append(f"{k:<46}{v['rel_ground_rms_m']:>12.4f}{v['rel_ground_max_m']:>12.4f}{v['abs_ground_rms_m']:>12.4f}"
                 f"{v['time_per_frame_ms']:>10.2f}")
    fl = res["registration"]["methods"].get("flight (hda_push_frame, incl. DEM update)", {})
    if fl:
        L.append(f"  (flight registration alone, push time less the gridding-only push: "
                 f"{fl['time_per_frame_ms_registration_only']:.2f} ms/frame)")
    for k, v in res["registration"].get("missing", {}).items():
        L.append(f"{k}: not installed ({v})")
    h = res["haa"]
    L += ["", "(c) HAA on the flight DEM",
          f"safe map agreement {h['safe_map_agreement_pct']:.4f} %, class map agreement {h['class_map_agreement_pct']:.4f} %, "
          f"C safe where numpy hazardous: {h['c_safe_where_ref_hazardous']}",
          f"time: hda_haa_run {h['time_flight_s']:.3f} s, numpy classify {h['time_numpy_s']:.3f} s"]
    L += ["", "Ratios (ours / theirs):"]
    for k, v in ratios(res).items():
        L.append(f"  {k}: {v:.3g}")
    return "\n".join(L)


def ratios(res: dict) -> dict:
    out = {}
    g = res["gridding"]["methods"]
    ours = g.get("flight (back-projection + inverse filter)")
    for k, v in g.items():
        if k.startswith("gdal"):
            out[f"DEM RMS error, flight / {k}"] = ours["rms_error_m"] / v["rms_error_m"]
            out[f"DEM time, flight / {k}"] = ours["time_s"] / v["time_s"]
    r = res["registration"]["methods"]
    fl = r.get("flight (hda_push_frame, incl. DEM update)")
    for k, v in r.items():
        if k.startswith(("small", "KISS")):
            out[f"rel. ground error, flight / {k}"] = fl["rel_ground_rms_m"] / v["rel_ground_rms_m"]
            out[f"time per frame, flight (incl. DEM) / {k}"] = fl["time_per_frame_ms"] / v["time_per_frame_ms"]
    h = res["haa"]
    out["HAA time, hda_haa_run / numpy"] = h["time_flight_s"] / h["time_numpy_s"]
    return out


def add_arguments(p):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenario", help="scenario .npz (python -m sil scenario)")
    src.add_argument("--kind", choices=["lunar", "gantry"], help="generate a scenario of this kind")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--small", action="store_true", help="with --kind: the small scenario of sil.campaign")
    p.add_argument("--out", default=None, help="write DIR/compare.json")


def main(args) -> int:
    if args.scenario:
        sc = scn.load(args.scenario)
    else:
        sc = scn.generate(args.kind, args.seed, **(SMALL[args.kind] if args.small else {}))
    res = compare(sc, log=lambda m: print(m, file=sys.stderr))
    print(table(res))
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        res["ratios"] = ratios(res)
        Path(args.out, "compare.json").write_text(json.dumps(jsonable(res), indent=2) + "\n")
    return 0
