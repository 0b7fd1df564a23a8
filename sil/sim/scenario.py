"""Scenario generation and the scenario file format (docs/scenarios.md)."""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
import sys
import time
from pathlib import Path
import zipfile
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from tqdm import tqdm

from . import lidar as lid
from . import terrain as ter
from . import trajectory as traj
from . import hazards
from .grid import Grid

FORMAT_VERSION = 1
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)

# independent random streams per component (seed, stream)
STREAM_TERRAIN, STREAM_TRAJ, STREAM_NAV, STREAM_SENSOR, STREAM_FRAMES = range(5)


def rng_for(seed: int, stream: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64([int(seed), int(stream)]))


DEFAULT_GRID = {
    "lunar": {"rows": 1024, "cols": 1024, "cell": 0.07},
    "lunar2": {"rows": 1024, "cols": 1024, "cell": 0.07},
    "gantry": {"rows": 512, "cols": 512, "cell": 0.03},
}
DEFAULT_HAA = {"radius": 1.5, "h_tol": 0.30, "slope_deg": 10.0}
SENSOR_OVERRIDES = {
    "lunar": {},
    # lunar family B (docs/scenarios.md): non-square 112 x 96 FPA, narrower beam
    "lunar2": {"cols": 112, "rows": 96, "beam_sigma_px": 0.3},
    "gantry": {"fov_deg": 20.0, "range_max_m": 100.0, "range_noise_m": 0.01},
}


# Trajectory defaults per kind (lunar family B: 820 m to 450 m altitude at 25 Hz, steeper line of sight)
TRAJECTORY_OVERRIDES = {
    "lunar2": {"glide_deg": 65.0, "r_start": 820.0 / math.sin(math.radians(65.0)), "alt_end": 450.0,
               "v_start": 35.0, "v_end": 18.0, "rate_hz": 25.0, "stride": 1, "azimuth_deg": 35.0},
}
KINDS = ("lunar", "lunar2", "gantry")


def _param_classes(kind):
    if kind == "lunar2":
        return {"terrain": ter.LunarBTerrainParams, "trajectory": traj.LunarTrajectoryParams,
                "sensor": lid.SensorParams, "nav": traj.NavErrorParams}
    if kind == "lunar":
        return {"terrain": ter.LunarTerrainParams, "trajectory": traj.LunarTrajectoryParams,
                "sensor": lid.SensorParams, "nav": traj.NavErrorParams}
    if kind == "gantry":
        return {"terrain": ter.GantryTerrainParams, "trajectory": traj.GantryTrajectoryParams,
                "sensor": lid.SensorParams, "nav": traj.NavErrorParams}
    raise ValueError(f"unknown scenario kind {kind!r} (lunar | lunar2 | gantry)")


def option_names(kind) -> dict:
    """Every option accepted by generate() for a kind -> its group."""
    out = {}
    for grp, cls in _param_classes(kind).items():
        for f in dataclasses.fields(cls):
            out[f.name] = grp
    for k in ("grid_rows", "grid_cols", "grid_cell"):
        out[k] = "grid"
    for k in DEFAULT_HAA:
        out["haa_" + k] = "haa"
    return out


def _build_params(kind, opts):
    classes = _param_classes(kind)
    names = option_names(kind)
    groups = {g: {} for g in list(classes) + ["grid", "haa"]}
    for k, v in opts.items():
        if v is None:
            continue
        if k not in names:
            raise ValueError(f"unknown option {k!r} for kind {kind}")
        groups[names[k]][k] = v
    sensor_kw = dict(SENSOR_OVERRIDES[kind])
    sensor_kw.update(groups["sensor"])
    params = {
        "terrain": classes["terrain"](**groups["terrain"]),
        "trajectory": classes["trajectory"](**{**TRAJECTORY_OVERRIDES.get(kind, {}), **groups["trajectory"]}),
        "sensor": classes["sensor"](**sensor_kw),
        "nav": classes["nav"](**groups["nav"]),
    }
    g = dict(DEFAULT_GRID[kind])
    for k, v in groups["grid"].items():
        g[k[len("grid_"):]] = v
    params["grid"] = Grid.centred(int(g["rows"]), int(g["cols"]), float(g["cell"]))
    haa = dict(DEFAULT_HAA)
    for k, v in groups["haa"].items():
        haa[k[len("haa_"):]] = float(v)
    params["haa"] = haa
    return params


@dataclass
class Scenario:
    meta: dict
    range: np.ndarray          # float32 [N, rows, cols], metres, 0 = no return
    flags: np.ndarray          # uint8 [N, rows, cols]
    t: np.ndarray              # float64 [N], s
    prior_pos: np.ndarray      # float64 [N, 3]
    prior_quat: np.ndarray     # float64 [N, 4] (w, x, y, z)
    truth_pos: np.ndarray
    truth_quat: np.ndarray
    truth_dem: np.ndarray      # float32 [grid rows, cols]
    truth_class: np.ndarray    # uint8
    truth_safe: np.ndarray     # uint8 (0, 1, 255)
    terrain: np.ndarray        # float32 fine height field
    terrain_meta: dict
    rocks: np.ndarray          # float64 [K, 4] x, y, diameter, height
    craters: np.ndarray        # float64 [M, 5] x, y, diameter, depth, rim height
    terrain_coarse: np.ndarray | None = None
    terrain_coarse_meta: dict | None = None
    path: str | None = None

    @property
    def kind(self) -> str:
        return self.meta["kind"]

    @property
    def seed(self) -> int:
        return self.meta["seed"]

    @property
    def n_frames(self) -> int:
        return int(self.range.shape[0])

    @property
    def sensor(self) -> dict:
        return self.meta["sensor"]

    @property
    def grid(self) -> Grid:
        g = self.meta["grid"]
        return Grid(g["x0"], g["y0"], g["cell"], g["rows"], g["cols"])

    @property
    def haa(self) -> dict:
        return self.meta["haa"]

    def sensor_params(self) -> lid.SensorParams:
        names = {f.name for f in dataclasses.fields(lid.SensorParams)}
        return lid.SensorParams(**{k: v for k, v in self.sensor.items() if k in names})

    def pixel_dirs(self) -> np.ndarray:
        """Sensor-frame unit directions of the pixel centres (rows, cols, 3)."""
        return lid.pixel_dirs(self.sensor_params())

    def terrain_model(self) -> ter.Terrain:
        m = self.terrain_meta
        fine = ter.HeightField(m["x0"], m["y0"], m["cell"], self.terrain)
        coarse = None
        if self.terrain_coarse is not None:
            c = self.terrain_coarse_meta
            coarse = ter.HeightField(c["x0"], c["y0"], c["cell"], self.terrain_coarse)
        return ter.Terrain(fine, coarse)


# ------------------------------------------------------------------ file I/O
def _json(d) -> np.ndarray:
    return np.array(json.dumps(d, sort_keys=True))


def save_npz_deterministic(path, arrays: dict):
    """Like np.savez_compressed, but with fixed zip timestamps and member
    order, so identical arrays give a byte-identical file."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(name + ".npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            buf = io.BytesIO()
            arr = np.asarray(arr)
            if not arr.flags.c_contiguous:
                arr = arr.copy(order="C")
            np.lib.format.write_array(buf, arr, allow_pickle=False)
            zf.writestr(info, buf.getvalue())


def save(sc: Scenario, path):
    arrays = {
        "meta": _json(sc.meta),
        "range": sc.range.astype(np.float32),
        "flags": sc.flags.astype(np.uint8),
        "t": sc.t.astype(np.float64),
        "prior_pos": sc.prior_pos.astype(np.float64),
        "prior_quat": sc.prior_quat.astype(np.float64),
        "truth_pos": sc.truth_pos.astype(np.float64),
        "truth_quat": sc.truth_quat.astype(np.float64),
        "truth_dem": sc.truth_dem.astype(np.float32),
        "truth_class": sc.truth_class.astype(np.uint8),
        "truth_safe": sc.truth_safe.astype(np.uint8),
        "terrain": sc.terrain.astype(np.float32),
        "terrain_meta": _json(sc.terrain_meta),
        "rocks": sc.rocks.astype(np.float64),
        "craters": sc.craters.astype(np.float64),
    }
    if sc.terrain_coarse is not None:
        arrays["terrain_coarse"] = sc.terrain_coarse.astype(np.float32)
        arrays["terrain_coarse_meta"] = _json(sc.terrain_coarse_meta)
    save_npz_deterministic(path, arrays)


def load(path) -> Scenario:
    with np.load(path, allow_pickle=False) as z:
        get = lambda k: z[k] if k in z.files else None
        meta = json.loads(str(z["meta"][()]))
        sc = Scenario(
            meta=meta, range=z["range"], flags=z["flags"], t=z["t"],
            prior_pos=z["prior_pos"], prior_quat=z["prior_quat"],
            truth_pos=z["truth_pos"], truth_quat=z["truth_quat"],
            truth_dem=z["truth_dem"], truth_class=z["truth_class"], truth_safe=z["truth_safe"],
            terrain=z["terrain"], terrain_meta=json.loads(str(z["terrain_meta"][()])),
            rocks=z["rocks"], craters=z["craters"],
            terrain_coarse=get("terrain_coarse"),
            terrain_coarse_meta=(json.loads(str(z["terrain_coarse_meta"][()]))
                                 if "terrain_coarse_meta" in z.files else None),
            path=str(path))
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: scenario format {meta.get('format_version')} != {FORMAT_VERSION}")
    return sc


# ------------------------------------------------------------------ generate
def generator_digest() -> str:
    """Hash of the simulator's sources (stored in every scenario's meta): a cached scenario made by
    other generator code is regenerated, not silently reused (sil demo, the test fixtures)."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in ("scenario.py", "terrain.py", "trajectory.py", "lidar.py", "hazards.py", "grid.py", "geometry.py"):
        h.update((here / f).read_bytes())
    return h.hexdigest()[:12]


def generate(kind: str, seed: int, progress: bool = False, log: Callable[[str], None] | None = None,
             **opts) -> Scenario:
    """Generate a scenario. opts: any field of the kind's terrain,
    trajectory, sensor or navigation-error parameters (see option_names),
    plus grid_rows, grid_cols, grid_cell, haa_radius, haa_h_tol,
    haa_slope_deg."""
    t_start = time.perf_counter()
    P = _build_params(kind, opts)
    say = log or (lambda s: None)
    rng_t = rng_for(seed, STREAM_TERRAIN)
    if kind == "lunar":
        terr, rocks, craters = ter.make_lunar_terrain(rng_t, P["terrain"], progress=lambda s: say(f"terrain: {s}"))
        t, pos, quat = traj.lunar_trajectory(P["trajectory"], rng_for(seed, STREAM_TRAJ))
    elif kind == "lunar2":
        terr, rocks, craters = ter.make_lunar_b_terrain(rng_t, P["terrain"], progress=lambda s: say(f"terrain: {s}"))
        t, pos, quat = traj.lunar_trajectory(P["trajectory"], rng_for(seed, STREAM_TRAJ))
    else:
        terr, rocks, craters = ter.make_gantry_terrain(rng_t, P["terrain"])
        t, pos, quat = traj.gantry_trajectory(P["trajectory"], rng_for(seed, STREAM_TRAJ))
    say(f"terrain ready ({time.perf_counter() - t_start:.1f} s)")
    prior_pos, prior_quat = traj.nav_prior(t, pos, quat, P["nav"], rng_for(seed, STREAM_NAV))
    grid = P["grid"]
    haa = P["haa"]
    # truth maps from the DEM as stored (float32), so they can be recomputed from the file
    dem = hazards.truth_dem(terr.fine, grid).astype(np.float32)
    cls, safe, _ = hazards.classify(dem, None, grid.cell, haa["radius"], haa["h_tol"], haa["slope_deg"])
    say("truth maps ready")
    sensor = lid.FlashLidar(P["sensor"], rng_for(seed, STREAM_SENSOR))
    rng_f = rng_for(seed, STREAM_FRAMES)
    sp = P["sensor"]
    n = t.size
    rng_img = np.zeros((n, sp.rows, sp.cols), dtype=np.float32)
    flags = np.zeros((n, sp.rows, sp.cols), dtype=np.uint8)
    it = range(n)
    if progress:
        it = tqdm(it, desc=f"{kind} frames", unit="frame")
    for k in it:
        rng_img[k], flags[k] = sensor.frame(terr, pos[k], quat[k], rng_f)
    tp = P["trajectory"]
    meta = {
        "format_version": FORMAT_VERSION,
        "generator": "sil.scenario",
        "generator_digest": generator_digest(),
        "kind": kind,
        "seed": int(seed),
        "n_frames": int(n),
        "rate_hz": float(tp.rate_hz),
        "stride": int(tp.stride),
        "effective_rate_hz": float(tp.rate_hz / max(int(tp.stride), 1)),
        "sensor": sp.meta(),
        "grid": grid.as_dict(),
        "haa": haa,
        "params": {
            "terrain": ter.params_dict(P["terrain"]),
            "trajectory": traj.params_dict(tp),
            "nav": traj.params_dict(P["nav"]),
        },
        "dead_pixels": int(sensor.dead.sum()),
    }
    sc = Scenario(
        meta=meta, range=rng_img, flags=flags, t=t, prior_pos=prior_pos, prior_quat=prior_quat,
        truth_pos=pos, truth_quat=quat, truth_dem=dem, truth_class=cls,
        truth_safe=safe, terrain=terr.fine.z.astype(np.float32), terrain_meta=terr.fine.meta(),
        rocks=np.asarray(rocks, float).reshape(-1, 4), craters=np.asarray(craters, float).reshape(-1, 5),
        terrain_coarse=None if terr.coarse is None else terr.coarse.z.astype(np.float32),
        terrain_coarse_meta=None if terr.coarse is None else terr.coarse.meta())
    say(f"generated in {time.perf_counter() - t_start:.1f} s")
    return sc


# ------------------------------------------------------------------ CLI
_CLI_OPTS = [
    # flag, option name, type, help
    ("--frames", "max_frames", int, "keep only the first N frames (after --stride)"),
    ("--stride", "stride", int, "keep every K-th frame of the 30 Hz stream"),
    ("--rate", "rate_hz", float, "lidar frame rate (Hz)"),
    ("--cols", "cols", int, "FPA columns"),
    ("--rows", "rows", int, "FPA rows"),
    ("--fov", "fov_deg", float, "field of view across the columns (deg)"),
    ("--subrays", "subrays", int, "sub-rays per pixel side"),
    ("--beam-sigma", "beam_sigma_px", float, "beam profile sigma (pixels)"),
    ("--noise", "range_noise_m", float, "range noise 1 sigma (m)"),
    ("--quant", "quant_m", float, "range quantisation (m)"),
    ("--range-max", "range_max_m", float, "maximum range (m)"),
    ("--dead-frac", "dead_frac", float, "fraction of dead pixels"),
    ("--dropout", "dropout_rate", float, "dropout probability per pixel per frame"),
    ("--outliers", "outlier_rate", float, "outlier probability per pixel per frame"),
    ("--pos-bias", "pos_bias_m", float, "prior position bias (m)"),
    ("--pos-rw", "pos_rw_m", float, "prior position random walk (m/sqrt(s))"),
    ("--att-bias", "att_bias_deg", float, "prior attitude bias (deg)"),
    ("--att-rw", "att_rw_deg", float, "prior attitude random walk (deg/sqrt(s))"),
]


def _parse_value(s):
    try:
        return json.loads(s)
    except json.JSONDecodeError:
        return s


def add_arguments(p):
    """Generate a scenario file (lunar | gantry)."""
    p.add_argument("--kind", choices=list(KINDS), default="lunar",
                   help="lunar (default family), lunar2 (lunar family B: other published models, docs/scenarios.md), gantry")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True, help="output .npz")
    for flag, name, typ, hlp in _CLI_OPTS:
        p.add_argument(flag, dest="opt_" + name, type=typ, default=None, help=hlp)
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="any generator option (see docs/scenarios.md), value as JSON; repeatable")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def main(args) -> int:
    opts = {k[4:]: v for k, v in vars(args).items() if k.startswith("opt_") and v is not None}
    for s in args.set:
        k, _, v = s.partition("=")
        opts[k.strip()] = _parse_value(v)
    t0 = time.perf_counter()
    log = None if args.quiet else (lambda s: print(s, file=sys.stderr))
    sc = generate(args.kind, args.seed, progress=not args.quiet, log=log, **opts)
    save(sc, args.out)
    dt = time.perf_counter() - t0
    print(f"{args.out}: {args.kind} seed {args.seed}, {sc.n_frames} frames "
          f"{sc.sensor['cols']}x{sc.sensor['rows']}, grid {sc.grid.rows}x{sc.grid.cols} @ {sc.grid.cell} m, "
          f"{len(sc.rocks)} rocks, {len(sc.craters)} craters, {dt:.1f} s")
    return 0
