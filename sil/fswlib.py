"""In-process binding of the flight library (build/host/libhda.so) through ctypes.

The context is a caller-owned block of hda_ctx_size() bytes, allocated here
once per Fsw object. Every ctypes mirror of a public struct is checked
against the C sizeof at load time, so a header change that is not mirrored
here fails loudly instead of corrupting memory.
"""
from __future__ import annotations

import ctypes as C
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_LIB = ROOT / "build" / "host" / "libhda.so"

# Registration status (hda_reg_status_t)
REG_PRIOR_USED, REG_CONVERGED, REG_DEGENERATE, REG_NOT_CONVERGED = range(4)
REG_STATUS_NAMES = {0: "prior_used", 1: "converged", 2: "degenerate", 3: "not_converged"}


class Vec3(C.Structure):
    _fields_ = [("x", C.c_double), ("y", C.c_double), ("z", C.c_double)]


class Quat(C.Structure):
    _fields_ = [("w", C.c_double), ("x", C.c_double), ("y", C.c_double), ("z", C.c_double)]


class Pose(C.Structure):
    _fields_ = [("q", Quat), ("t", Vec3)]


class SensorCfg(C.Structure):
    _fields_ = [("cols", C.c_uint32), ("rows", C.c_uint32), ("f", C.c_double), ("cx", C.c_double),
                ("cy", C.c_double), ("range_min", C.c_double), ("range_max", C.c_double),
                ("beam_sigma_px", C.c_double)]


class Grid(C.Structure):
    _fields_ = [("x0", C.c_double), ("y0", C.c_double), ("cell", C.c_double), ("rows", C.c_uint32),
                ("cols", C.c_uint32)]


class SrCfg(C.Structure):
    _fields_ = [("outlier_min_hits", C.c_uint32), ("outlier_abs_m", C.c_double),
                ("outlier_k_sigma", C.c_double), ("min_weight", C.c_double),
                ("footprint_scale", C.c_double), ("filter_iters", C.c_uint32),
                ("filter_gain", C.c_double), ("filter_min_hits", C.c_uint32),
                ("res_weight_power", C.c_double)]


class RegCfg(C.Structure):
    _fields_ = [("enable", C.c_uint32), ("anchor_frames", C.c_uint32), ("min_hits", C.c_uint32),
                ("levels", C.c_uint32), ("max_iter", C.c_uint32), ("pixel_stride", C.c_uint32),
                ("tol_rot_rad", C.c_double), ("tol_trans_m", C.c_double), ("huber_k_m", C.c_double),
                ("degeneracy_ratio", C.c_double), ("max_correction_m", C.c_double),
                ("max_correction_rad", C.c_double), ("min_inlier_frac", C.c_double),
                ("pred_rw_m", C.c_double), ("pred_rw_rad", C.c_double), ("noise_sigma_m", C.c_double)]


class Config(C.Structure):
    _fields_ = [("sensor", SensorCfg), ("grid", Grid), ("sr", SrCfg), ("reg", RegCfg)]


class Frame(C.Structure):
    _fields_ = [("number", C.c_uint32), ("time_s", C.c_double), ("cols", C.c_uint32), ("rows", C.c_uint32),
                ("range", C.POINTER(C.c_float)), ("flags", C.POINTER(C.c_uint8)), ("prior", Pose)]


class FrameResult(C.Structure):
    _fields_ = [("number", C.c_uint32), ("pose", Pose), ("cov", C.c_double * 36),
                ("reg_status", C.c_uint32), ("degenerate_dirs", C.c_uint32), ("iterations", C.c_uint32),
                ("residual_rms_m", C.c_double), ("inlier_frac", C.c_double), ("correction_m", C.c_double),
                ("correction_rad", C.c_double), ("px_used", C.c_uint32), ("px_flagged", C.c_uint32),
                ("px_no_return", C.c_uint32), ("px_off_dem", C.c_uint32), ("px_outlier", C.c_uint32),
                ("px_coarse", C.c_uint32), ("cells_hit", C.c_uint32)]


class HdaError(RuntimeError):
    def __init__(self, func: str, code: int, name: str):
        super().__init__(f"{func} failed: {name} ({code})")
        self.func, self.code, self.name = func, code, name


def _struct_to_dict(s) -> dict:
    out = {}
    for name, _ in s._fields_:
        v = getattr(s, name)
        if isinstance(v, C.Structure):
            v = _struct_to_dict(v)
        elif isinstance(v, C.Array):
            v = list(v)
        out[name] = v
    return out


_LIBS: dict[str, C.CDLL] = {}


def load_library(path: str | os.PathLike | None = None) -> C.CDLL:
    path = str(path or os.environ.get("HDA_LIB", DEFAULT_LIB))
    if path in _LIBS:
        return _LIBS[path]
    if not Path(path).exists():
        raise FileNotFoundError(f"{path} not found: run `make` first")
    lib = C.CDLL(path)
    for fn in ("hda_ctx_size", "hda_config_size", "hda_frame_size", "hda_frame_result_size", "hda_psf_side"):
        getattr(lib, fn).restype = C.c_size_t
        getattr(lib, fn).argtypes = []
    for mirror, fn in ((Config, "hda_config_size"), (Frame, "hda_frame_size"),
                       (FrameResult, "hda_frame_result_size")):
        if C.sizeof(mirror) != getattr(lib, fn)():
            raise RuntimeError(f"ctypes mirror {mirror.__name__} ({C.sizeof(mirror)} B) != C "
                               f"({getattr(lib, fn)()} B): update sil/fswlib.py")
    lib.hda_status_str.restype = C.c_char_p
    lib.hda_status_str.argtypes = [C.c_int]
    lib.hda_config_default.argtypes = [C.POINTER(Config)]
    lib.hda_config_default.restype = None
    for fn, args in (("hda_init", [C.c_void_p, C.POINTER(Config)]), ("hda_reset", [C.c_void_p]),
                     ("hda_push_frame", [C.c_void_p, C.POINTER(Frame), C.POINTER(FrameResult)]),
                     ("hda_finish_dem", [C.c_void_p]),
                     ("hda_load_dem", [C.c_void_p, C.POINTER(C.c_float), C.POINTER(C.c_uint16), C.c_uint32, C.c_uint32]),
                     ("hda_run_haa", [C.c_void_p, C.c_void_p, C.c_void_p])):
        getattr(lib, fn).argtypes = args
        getattr(lib, fn).restype = C.c_int
    for fn, rt in (("hda_dem", C.POINTER(C.c_float)), ("hda_dem_raw", C.POINTER(C.c_float)),
                   ("hda_confidence", C.POINTER(C.c_uint16)), ("hda_class_map", C.POINTER(C.c_uint8)),
                   ("hda_safe_map", C.POINTER(C.c_uint8))):
        getattr(lib, fn).argtypes = [C.c_void_p]
        getattr(lib, fn).restype = rt
    lib.hda_psf.argtypes = [C.c_void_p, C.POINTER(C.c_uint32)]
    lib.hda_psf.restype = C.POINTER(C.c_float)
    _LIBS[path] = lib
    return lib


def default_config(lib: C.CDLL | None = None) -> Config:
    lib = lib or load_library()
    cfg = Config()
    lib.hda_config_default(C.byref(cfg))
    return cfg


def config_from_scenario(sc, lib: C.CDLL | None = None, **overrides) -> Config:
    """Configuration of the flight library for a scenario (sil.scenario.Scenario).

    overrides: 'sr.filter_iters'=0, 'reg.enable'=0 ... (dotted names)."""
    cfg = default_config(lib)
    s = sc.sensor
    cfg.sensor.cols, cfg.sensor.rows = int(s["cols"]), int(s["rows"])
    cfg.sensor.f, cfg.sensor.cx, cfg.sensor.cy = float(s["f"]), float(s["cx"]), float(s["cy"])
    cfg.sensor.range_min = 1.0
    cfg.sensor.range_max = float(s["range_max_m"])
    cfg.sensor.beam_sigma_px = float(s["beam_sigma_px"])
    g = sc.meta["grid"]
    cfg.grid.x0, cfg.grid.y0, cfg.grid.cell = float(g["x0"]), float(g["y0"]), float(g["cell"])
    cfg.grid.rows, cfg.grid.cols = int(g["rows"]), int(g["cols"])
    apply_overrides(cfg, overrides)
    return cfg


def apply_overrides(cfg: Config, overrides: dict) -> Config:
    for key, val in overrides.items():
        part, _, name = key.replace("__", ".").partition(".")
        sub = getattr(cfg, part)
        if not hasattr(sub, name):
            raise KeyError(f"no config field {key}")
        setattr(sub, name, type(getattr(sub, name))(val))
    return cfg


def pose_struct(pos, quat) -> Pose:
    p = Pose()
    p.t.x, p.t.y, p.t.z = (float(v) for v in pos)
    p.q.w, p.q.x, p.q.y, p.q.z = (float(v) for v in quat)
    return p


@dataclass
class PushResult:
    status: int
    number: int
    pos: np.ndarray
    quat: np.ndarray
    cov: np.ndarray
    reg_status: int
    degenerate_dirs: int
    iterations: int
    residual_rms_m: float
    inlier_frac: float
    correction_m: float
    correction_rad: float
    px_used: int
    px_flagged: int
    px_no_return: int
    px_off_dem: int
    px_outlier: int
    px_coarse: int
    cells_hit: int

    @staticmethod
    def from_struct(status: int, r: FrameResult) -> "PushResult":
        return PushResult(
            status=status, number=r.number,
            pos=np.array([r.pose.t.x, r.pose.t.y, r.pose.t.z]),
            quat=np.array([r.pose.q.w, r.pose.q.x, r.pose.q.y, r.pose.q.z]),
            cov=np.array(list(r.cov)).reshape(6, 6), reg_status=r.reg_status,
            degenerate_dirs=r.degenerate_dirs, iterations=r.iterations,
            residual_rms_m=r.residual_rms_m, inlier_frac=r.inlier_frac,
            correction_m=r.correction_m, correction_rad=r.correction_rad,
            px_used=r.px_used, px_flagged=r.px_flagged, px_no_return=r.px_no_return,
            px_off_dem=r.px_off_dem, px_outlier=r.px_outlier, px_coarse=r.px_coarse,
            cells_hit=r.cells_hit)


class Fsw:
    """One flight-library context, driven frame by frame from Python."""

    def __init__(self, cfg: Config, lib_path=None):
        self.lib = load_library(lib_path)
        self._ctx = C.create_string_buffer(self.lib.hda_ctx_size())
        self.cfg = cfg
        self._check("hda_init", self.lib.hda_init(self._ctx, C.byref(cfg)))
        self.rows, self.cols = int(cfg.grid.rows), int(cfg.grid.cols)

    @property
    def ctx_size(self) -> int:
        return self.lib.hda_ctx_size()

    def status_name(self, code: int) -> str:
        return self.lib.hda_status_str(code).decode()

    def _check(self, func: str, code: int, allowed=(0,)) -> int:
        if code not in allowed:
            raise HdaError(func, code, self.status_name(code))
        return code

    def reset(self):
        self._check("hda_reset", self.lib.hda_reset(self._ctx))

    def push_frame(self, number: int, time_s: float, rng: np.ndarray, flags: np.ndarray | None,
                   prior_pos, prior_quat, allowed=(0, -43)) -> PushResult:
        rng = np.ascontiguousarray(rng, dtype=np.float32)
        fr = Frame()
        fr.number, fr.time_s = int(number), float(time_s)
        fr.rows, fr.cols = rng.shape
        fr.range = rng.ctypes.data_as(C.POINTER(C.c_float))
        if flags is not None:
            flags = np.ascontiguousarray(flags, dtype=np.uint8)
            fr.flags = flags.ctypes.data_as(C.POINTER(C.c_uint8))
        fr.prior = pose_struct(prior_pos, prior_quat)
        res = FrameResult()
        st = self.lib.hda_push_frame(self._ctx, C.byref(fr), C.byref(res))
        self._check("hda_push_frame", st, allowed)
        return PushResult.from_struct(st, res)

    def finish_dem(self):
        self._check("hda_finish_dem", self.lib.hda_finish_dem(self._ctx))

    def load_dem(self, dem: np.ndarray, hits: np.ndarray | None = None):
        dem = np.ascontiguousarray(dem, dtype=np.float32)
        if dem.ndim != 2:
            raise ValueError("load_dem: a 2-D DEM (rows x cols), got shape %s" % (dem.shape,))
        hp = None
        if hits is not None:
            hits = np.ascontiguousarray(hits, dtype=np.uint16)
            hp = hits.ctypes.data_as(C.POINTER(C.c_uint16))
        self._check("hda_load_dem", self.lib.hda_load_dem(
            self._ctx, dem.ctypes.data_as(C.POINTER(C.c_float)), hp, dem.shape[0], dem.shape[1]))

    def run_haa(self, params=None, **kw):
        """Run the HAA; params is a sil.haa_binding params struct (defaults + kw)."""
        from . import haa_binding as hb
        p = params if params is not None else hb.make_params(**kw)
        res = hb.Result()
        self._check("hda_run_haa", self.lib.hda_run_haa(self._ctx, C.byref(p), C.byref(res)))
        return hb.result_dict(res)

    def _grid_array(self, fn, dtype) -> np.ndarray:
        ptr = getattr(self.lib, fn)(self._ctx)
        if not ptr:
            raise HdaError(fn, -2, "HDA_ERR_NOT_INIT")
        n = self.rows * self.cols
        return np.ctypeslib.as_array(ptr, shape=(n,)).astype(dtype, copy=True).reshape(self.rows, self.cols)

    def dem(self) -> np.ndarray:
        return self._grid_array("hda_dem", np.float32)

    def dem_raw(self) -> np.ndarray:
        return self._grid_array("hda_dem_raw", np.float32)

    def confidence(self) -> np.ndarray:
        return self._grid_array("hda_confidence", np.uint16)

    def class_map(self) -> np.ndarray:
        return self._grid_array("hda_class_map", np.uint8)

    def safe_map(self) -> np.ndarray:
        return self._grid_array("hda_safe_map", np.uint8)

    def psf(self) -> np.ndarray:
        half = C.c_uint32()
        ptr = self.lib.hda_psf(self._ctx, C.byref(half))
        side = int(self.lib.hda_psf_side())
        full = np.ctypeslib.as_array(ptr, shape=(side * side,)).reshape(side, side)
        h, c = int(half.value), side // 2
        return full[c - h:c + h + 1, c - h:c + h + 1].copy()


def run_frames(fsw: Fsw, sc, poses: str = "prior", progress=None, start: int = 0, stop: int | None = None):
    """Push a scenario's frames; poses 'prior' (the navigation prior) or 'truth'."""
    n = sc.n_frames if stop is None else min(stop, sc.n_frames)
    out = []
    it = range(start, n)
    if progress is not None:
        it = progress(it)
    for k in it:
        pos = sc.truth_pos[k] if poses == "truth" else sc.prior_pos[k]
        quat = sc.truth_quat[k] if poses == "truth" else sc.prior_quat[k]
        out.append(fsw.push_frame(k + 1, float(sc.t[k]), sc.range[k], sc.flags[k], pos, quat))
    return out
