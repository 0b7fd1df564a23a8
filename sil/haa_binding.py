"""ctypes binding of the flight library's hazard avoidance algorithm
(fsw/include/hda/hda_haa.h): run the C HAA on a numpy DEM.

    from sil.haa_binding import run_haa
    cls, safe, res = run_haa(dem, hits, grid, radius_m=1.5, step=1)

grid: a sil.truth.Grid, a dict with x0, y0, cell, rows, cols, or a tuple in
that order. Parameters not given take hda_haa_params_default's values.
The work struct is allocated here as a ctypes buffer of hda_haa_work_size()
bytes; the struct mirrors are checked against the C sizeof at load time.
"""
from __future__ import annotations

import ctypes as C
import os
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
LIB_PATH = Path(os.environ.get("HDA_LIB", ROOT / "build" / "host" / "libhda.so"))

HDA_MAX_SITES = 16  # must match hda_limits.h (checked through sizeof(hda_haa_result_t))


class Grid(C.Structure):
    _fields_ = [("x0", C.c_double), ("y0", C.c_double), ("cell", C.c_double),
                ("rows", C.c_uint32), ("cols", C.c_uint32)]


class Vec3(C.Structure):
    _fields_ = [("x", C.c_double), ("y", C.c_double), ("z", C.c_double)]


class Quat(C.Structure):
    _fields_ = [("w", C.c_double), ("x", C.c_double), ("y", C.c_double), ("z", C.c_double)]


class Params(C.Structure):
    _fields_ = [("radius_m", C.c_double), ("h_tol_m", C.c_double), ("slope_tol_rad", C.c_double),
                ("c_req", C.c_uint32), ("step", C.c_uint32), ("margin_m", C.c_double),
                ("vehicle_pos", Vec3), ("vehicle_att", Quat), ("divert_max_m", C.c_double),
                ("w_rough", C.c_double), ("w_slope", C.c_double), ("w_margin", C.c_double),
                ("w_divert", C.c_double), ("n_sites", C.c_uint32), ("h_tol_psf", C.c_uint32)]


class Site(C.Structure):
    _fields_ = [("x", C.c_double), ("y", C.c_double), ("z", C.c_double),
                ("row", C.c_uint32), ("col", C.c_uint32), ("slope_rad", C.c_double),
                ("roughness_m", C.c_double), ("margin", C.c_uint32), ("confidence", C.c_double),
                ("divert_m", C.c_double), ("score", C.c_double)]


class Result(C.Structure):
    _fields_ = [("n_sites", C.c_uint32), ("sites", Site * HDA_MAX_SITES), ("aim_x", C.c_double),
                ("aim_y", C.c_double), ("n_evaluated", C.c_uint32), ("n_safe", C.c_uint32),
                ("n_candidates", C.c_uint32), ("n_rock", C.c_uint32), ("n_hole", C.c_uint32),
                ("n_slope", C.c_uint32), ("n_lowconf", C.c_uint32), ("n_outside", C.c_uint32),
                ("h_tol_used_m", C.c_double), ("margin_used_m", C.c_double),
                ("slope_tol_used_rad", C.c_double), ("p_detect", C.c_double), ("ref_peak_m", C.c_double),
                ("sigma_dem_m", C.c_double), ("sigma_dem_p50_m", C.c_double), ("sigma_slope_rad", C.c_double), ("op_met", C.c_uint32)]


class HaaError(RuntimeError):
    def __init__(self, status, name):
        super().__init__(f"hda_haa_run: {name} ({status})")
        self.status = status
        self.name = name


_lib = None
_work = None


def lib():
    """The loaded library, struct sizes verified."""
    global _lib
    if _lib is None:
        L = C.CDLL(str(LIB_PATH))
        L.hda_haa_work_size.restype = C.c_size_t
        L.hda_haa_work_size.argtypes = []
        L.hda_haa_struct_size.restype = C.c_size_t
        L.hda_haa_struct_size.argtypes = [C.c_uint32]
        L.hda_haa_params_default.restype = None
        L.hda_haa_params_default.argtypes = [C.POINTER(Params)]
        L.hda_haa_check_params.restype = C.c_int
        L.hda_haa_check_params.argtypes = [C.POINTER(Params), C.POINTER(Grid)]
        L.hda_haa_run.restype = C.c_int
        L.hda_haa_run.argtypes = [C.c_void_p, C.POINTER(Grid), C.c_void_p, C.c_void_p, C.POINTER(Params),
                                  C.c_void_p, C.c_void_p, C.POINTER(Result)]
        L.hda_status_str.restype = C.c_char_p
        L.hda_status_str.argtypes = [C.c_int]
        for k, s in enumerate((Grid, Params, Site, Result)):
            cs = L.hda_haa_struct_size(k)
            if cs != C.sizeof(s):
                raise RuntimeError(f"ctypes {s.__name__} is {C.sizeof(s)} bytes, C says {cs}")
        _lib = L
    return _lib


def work_buffer():
    """The (module-wide) work struct, hda_haa_work_size() bytes, 8-aligned."""
    global _work
    if _work is None:
        n = lib().hda_haa_work_size()
        _work = (C.c_double * ((n + 7) // 8))()
    return _work


def default_params() -> Params:
    p = Params()
    lib().hda_haa_params_default(C.byref(p))
    return p


def make_grid(grid) -> Grid:
    if isinstance(grid, Grid):
        return grid
    if isinstance(grid, dict):
        d = grid
    elif isinstance(grid, (tuple, list)):
        d = dict(zip(("x0", "y0", "cell", "rows", "cols"), grid))
    else:
        d = {k: getattr(grid, k) for k in ("x0", "y0", "cell", "rows", "cols")}
    return Grid(float(d["x0"]), float(d["y0"]), float(d["cell"]), int(d["rows"]), int(d["cols"]))


def make_params(**kw) -> Params:
    p = default_params()
    for k, v in kw.items():
        if k == "vehicle_pos":
            p.vehicle_pos = Vec3(*[float(a) for a in v])
        elif k == "vehicle_att":
            p.vehicle_att = Quat(*[float(a) for a in v])
        elif k == "slope_deg":
            p.slope_tol_rad = float(np.radians(v))
        elif k in dict(Params._fields_):
            setattr(p, k, v)
        else:
            raise TypeError(f"unknown HAA parameter {k}")
    return p


def check_params(grid, **params) -> int:
    return lib().hda_haa_check_params(C.byref(make_params(**params)), C.byref(make_grid(grid)))


def result_dict(r: Result) -> dict:
    sites = []
    for k in range(r.n_sites):
        s = r.sites[k]
        sites.append({f: getattr(s, f) for f, _ in Site._fields_})
    out = {f: getattr(r, f) for f, _ in Result._fields_ if f != "sites"}
    out["sites"] = sites
    return out


def run_haa(dem, hits, grid, **params):
    """Run hda_haa_run. dem (rows, cols) float (NaN = no data); hits the same
    shape, integer counts, or None (full confidence). Returns (class_map uint8,
    safe_map uint8, result dict). Raises HaaError on a non-OK status."""
    g = make_grid(grid)
    p = make_params(**params)
    z = np.ascontiguousarray(dem, dtype=np.float32)
    if z.shape != (g.rows, g.cols):
        raise ValueError(f"dem shape {z.shape} differs from the grid {(g.rows, g.cols)}")
    h = None
    if hits is not None:
        h = np.ascontiguousarray(np.clip(hits, 0, 65535), dtype=np.uint16)
        if h.shape != z.shape:
            raise ValueError("hits shape differs from the dem")
    cls = np.zeros(z.shape, dtype=np.uint8)
    safe = np.zeros(z.shape, dtype=np.uint8)
    res = Result()
    st = lib().hda_haa_run(work_buffer(), C.byref(g), z.ctypes.data, None if h is None else h.ctypes.data,
                           C.byref(p), cls.ctypes.data, safe.ctypes.data, C.byref(res))
    if st != 0:
        raise HaaError(st, lib().hda_status_str(st).decode())
    return cls, safe, result_dict(res)
