"""The flight library's hazard avoidance (fsw/include/hda/hda_haa.h) through ctypes: its parameters
(make_params), its result as a dict (result_dict), and the C HAA run on a numpy DEM (run_haa).

    from sil.flight.haa import run_haa
    cls, safe, res = run_haa(dem, hits, grid, radius_m=1.5, step=1)

grid: a sil.sim.grid.Grid, a dict with x0, y0, cell, rows, cols, or a tuple in
that order. Parameters not given take hda_haa_params_default's values.
The work struct is allocated here as a ctypes buffer of hda_haa_work_size()
bytes; the library and the struct mirrors are sil/flight/lib.py's.
"""
from __future__ import annotations

import ctypes as C

import numpy as np

from .lib import Grid, HaaParams, HaaResult, Quat, Site, Vec3, check, load

_work = None


def work_buffer():
    """The (module-wide) work struct, hda_haa_work_size() bytes, 8-aligned."""
    global _work
    if _work is None:
        n = load().hda_haa_work_size()
        _work = (C.c_double * ((n + 7) // 8))()
    return _work


def default_params() -> HaaParams:
    p = HaaParams()
    load().hda_haa_params_default(C.byref(p))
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


def make_params(**kw) -> HaaParams:
    p = default_params()
    for k, v in kw.items():
        if k == "vehicle_pos":
            p.vehicle_pos = Vec3(*[float(a) for a in v])
        elif k == "vehicle_att":
            p.vehicle_att = Quat(*[float(a) for a in v])
        elif k == "slope_deg":
            p.slope_tol_rad = float(np.radians(v))
        elif k in dict(HaaParams._fields_):
            setattr(p, k, v)
        else:
            raise TypeError(f"unknown HAA parameter {k}")
    return p


def check_params(grid, **params) -> int:
    return load().hda_haa_check_params(C.byref(make_params(**params)), C.byref(make_grid(grid)))


def result_dict(r: HaaResult) -> dict:
    sites = []
    for k in range(r.n_sites):
        s = r.sites[k]
        sites.append({f: getattr(s, f) for f, _ in Site._fields_})
    out = {f: getattr(r, f) for f, _ in HaaResult._fields_ if f != "sites"}
    out["sites"] = sites
    return out


def run_haa(dem, hits, grid, **params):
    """Run hda_haa_run. dem (rows, cols) float (NaN = no data); hits the same
    shape, integer counts, or None (full confidence). Returns (class_map uint8,
    safe_map uint8, result dict). Raises HdaError on a non-OK status."""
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
    res = HaaResult()
    st = load().hda_haa_run(work_buffer(), C.byref(g), z.ctypes.data, None if h is None else h.ctypes.data,
                           C.byref(p), cls.ctypes.data, safe.ctypes.data, C.byref(res))
    check("hda_haa_run", st)
    return cls, safe, result_dict(res)
