"""The one loader of the flight library (build/host/libhda.so, or $HDA_LIB) and the ctypes mirrors of
its public structs (fsw/include/hda/hda.h, hda_haa.h).

`load()` opens the library once per path, declares every function the harness calls and checks every
mirror against the C sizeof, so a header change that is not mirrored here fails loudly at load
instead of corrupting memory. Every call that returns an hda_status_t is checked with `check`, which
raises HdaError (the one error class of the binding)."""
from __future__ import annotations

import ctypes as C
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_LIB = ROOT / "build" / "host" / "libhda.so"

HDA_MAX_SITES = 16  # must match hda_limits.h (checked through sizeof(hda_haa_result_t))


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


class HaaParams(C.Structure):
    _fields_ = [("radius_m", C.c_double), ("h_tol_m", C.c_double), ("slope_tol_rad", C.c_double),
                ("c_req", C.c_uint32), ("step", C.c_uint32), ("margin_m", C.c_double),
                ("vehicle_pos", Vec3), ("vehicle_att", Quat), ("divert_max_m", C.c_double),
                ("w_rough", C.c_double), ("w_slope", C.c_double), ("w_margin", C.c_double),
                ("w_divert", C.c_double), ("n_sites", C.c_uint32), ("h_tol_psf", C.c_uint32),
                ("clear_m", C.c_double)]


class Site(C.Structure):
    _fields_ = [("x", C.c_double), ("y", C.c_double), ("z", C.c_double),
                ("row", C.c_uint32), ("col", C.c_uint32), ("slope_rad", C.c_double),
                ("roughness_m", C.c_double), ("margin", C.c_uint32), ("confidence", C.c_double),
                ("divert_m", C.c_double), ("score", C.c_double), ("clearance_m", C.c_double)]


class HaaResult(C.Structure):
    _fields_ = [("n_sites", C.c_uint32), ("sites", Site * HDA_MAX_SITES), ("aim_x", C.c_double),
                ("aim_y", C.c_double), ("n_evaluated", C.c_uint32), ("n_safe", C.c_uint32),
                ("n_candidates", C.c_uint32), ("n_rock", C.c_uint32), ("n_hole", C.c_uint32),
                ("n_slope", C.c_uint32), ("n_lowconf", C.c_uint32), ("n_outside", C.c_uint32),
                ("h_tol_used_m", C.c_double), ("margin_used_m", C.c_double),
                ("slope_tol_used_rad", C.c_double), ("p_detect", C.c_double), ("ref_peak_m", C.c_double),
                ("sigma_dem_m", C.c_double), ("sigma_dem_p50_m", C.c_double), ("sigma_slope_rad", C.c_double),
                ("op_met", C.c_uint32)]


class Reanchor(C.Structure):
    _fields_ = [("status", C.c_uint32), ("reg_status", C.c_uint32), ("number", C.c_uint32),
                ("iterations", C.c_uint32), ("anchor_prior", Pose), ("anchor_map", Pose), ("offset_m", C.c_double),
                ("offset_rad", C.c_double), ("residual_rms_m", C.c_double), ("inlier_frac", C.c_double),
                ("cov", C.c_double * 36)]


class HdaError(RuntimeError):
    """A library call returned an error status: func, code (hda_status_t), name (hda_status_str)."""

    def __init__(self, func: str, code: int, name: str):
        super().__init__(f"{func} failed: {name} ({code})")
        self.func, self.code, self.name = func, code, name

    @property
    def status(self) -> int:
        return self.code


# (function, argument types, return type) of every library function the harness calls
_SIZE_FNS = ("hda_ctx_size", "hda_config_size", "hda_frame_size", "hda_frame_result_size", "hda_psf_side",
             "hda_haa_work_size", "hda_reanchor_size")
_PROTOTYPES = (
    ("hda_status_str", [C.c_int], C.c_char_p),
    ("hda_config_default", [C.POINTER(Config)], None),
    ("hda_init", [C.c_void_p, C.POINTER(Config)], C.c_int),
    ("hda_reset", [C.c_void_p], C.c_int),
    ("hda_push_frame", [C.c_void_p, C.POINTER(Frame), C.POINTER(FrameResult)], C.c_int),
    ("hda_finish_dem", [C.c_void_p], C.c_int),
    ("hda_reanchor_result", [C.c_void_p, C.POINTER(Reanchor)], C.c_int),
    ("hda_load_dem", [C.c_void_p, C.POINTER(C.c_float), C.POINTER(C.c_uint16), C.c_uint32, C.c_uint32], C.c_int),
    ("hda_run_haa", [C.c_void_p, C.c_void_p, C.c_void_p], C.c_int),
    ("hda_dem", [C.c_void_p], C.POINTER(C.c_float)),
    ("hda_dem_raw", [C.c_void_p], C.POINTER(C.c_float)),
    ("hda_confidence", [C.c_void_p], C.POINTER(C.c_uint16)),
    ("hda_class_map", [C.c_void_p], C.POINTER(C.c_uint8)),
    ("hda_safe_map", [C.c_void_p], C.POINTER(C.c_uint8)),
    ("hda_psf", [C.c_void_p, C.POINTER(C.c_uint32)], C.POINTER(C.c_float)),
    ("hda_haa_struct_size", [C.c_uint32], C.c_size_t),
    ("hda_haa_params_default", [C.POINTER(HaaParams)], None),
    ("hda_haa_check_params", [C.POINTER(HaaParams), C.POINTER(Grid)], C.c_int),
    ("hda_haa_run", [C.c_void_p, C.POINTER(Grid), C.c_void_p, C.c_void_p, C.POINTER(HaaParams), C.c_void_p,
                     C.c_void_p, C.POINTER(HaaResult)], C.c_int),
)
# mirror -> size function; the HAA structs by their index in hda_haa_struct_size
_MIRRORS = ((Config, "hda_config_size"), (Frame, "hda_frame_size"), (FrameResult, "hda_frame_result_size"),
            (Reanchor, "hda_reanchor_size"))
_HAA_MIRRORS = (Grid, HaaParams, Site, HaaResult)

_LIBS: dict[str, C.CDLL] = {}


def lib_path(path: str | os.PathLike | None = None) -> Path:
    """The library a load would open: path, else $HDA_LIB, else build/host/libhda.so."""
    return Path(path or os.environ.get("HDA_LIB") or DEFAULT_LIB)


def load(path: str | os.PathLike | None = None) -> C.CDLL:
    """The library at lib_path(path), loaded once, its functions declared and its mirrors checked."""
    key = str(lib_path(path))
    if key in _LIBS:
        return _LIBS[key]
    if not Path(key).exists():
        raise FileNotFoundError(f"{key} not found: run `make` first")
    lib = C.CDLL(key)
    for fn in _SIZE_FNS:
        getattr(lib, fn).restype = C.c_size_t
        getattr(lib, fn).argtypes = []
    for fn, args, res in _PROTOTYPES:
        getattr(lib, fn).argtypes = args
        getattr(lib, fn).restype = res
    _check_mirrors(lib)
    _LIBS[key] = lib
    return lib


def _check_mirrors(lib: C.CDLL) -> None:
    sizes = [(m, getattr(lib, fn)()) for m, fn in _MIRRORS]
    sizes += [(m, lib.hda_haa_struct_size(k)) for k, m in enumerate(_HAA_MIRRORS)]
    for mirror, c_size in sizes:
        if C.sizeof(mirror) != c_size:
            raise RuntimeError(f"ctypes mirror {mirror.__name__} ({C.sizeof(mirror)} B) != C ({c_size} B): "
                               "update sil/flight/lib.py")


def status_name(code: int, lib: C.CDLL | None = None) -> str:
    return (lib or load()).hda_status_str(int(code)).decode()


def check(func: str, code: int, allowed=(0,), lib: C.CDLL | None = None) -> int:
    """code when it is one of allowed, else HdaError."""
    if code not in allowed:
        raise HdaError(func, code, status_name(code, lib))
    return code
