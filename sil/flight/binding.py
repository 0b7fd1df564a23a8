"""In-process binding of the flight library through ctypes: one context (`Fsw`) driven call by call.

The context is a caller-owned block of hda_ctx_size() bytes, allocated here once per Fsw object. The
library, its prototypes and the struct mirrors are sil/flight/lib.py's (checked against the C sizeof at
load). This is the raw binding: it passes the ranges it is given. Runs go through the flight interface
(sil/flight/interface.py, InprocFlight in sil/flight/inproc.py), which quantises them as the links do.
"""
from __future__ import annotations

import ctypes as C
from dataclasses import dataclass

import numpy as np

from . import haa
from .link import msg
from .lib import Config, Frame, FrameResult, HdaError, Pose, Reanchor, check, load

# Registration status (hda_reg_status_t)
REG_PRIOR_USED, REG_CONVERGED, REG_DEGENERATE, REG_NOT_CONVERGED = range(4)
REG_STATUS_NAMES = {0: "prior_used", 1: "converged", 2: "degenerate", 3: "not_converged"}


def default_config(lib: C.CDLL | None = None) -> Config:
    """hda_config_default's configuration."""
    cfg = Config()
    (lib or load()).hda_config_default(C.byref(cfg))
    return cfg


def config_struct(cfg: dict, lib: C.CDLL | None = None) -> Config:
    """hda_config_t of a configuration in the harness's one shape, {group: {field: value}} (the groups and
    fields of hda_config_t: sil/flight/config.py builds it): hda_config_default, then every field given."""
    out = default_config(lib)
    for grp, fields in cfg.items():
        sub = getattr(out, grp, None)
        if sub is None:
            raise KeyError(f"no config group {grp}")
        for name, val in fields.items():
            if not hasattr(sub, name):
                raise KeyError(f"no config field {grp}.{name}")
            setattr(sub, name, type(getattr(sub, name))(val))
    return out


def pose_struct(pos, quat) -> Pose:
    p = Pose()
    p.t.x, p.t.y, p.t.z = (float(v) for v in pos)
    p.q.w, p.q.x, p.q.y, p.q.z = (float(v) for v in quat)
    return p


REANCHOR_NONE, REANCHOR_PRIOR, REANCHOR_DONE = 0, 1, 2  # hda_reanchor_status_t


def _pose7(p) -> list:
    return [p.t.x, p.t.y, p.t.z, p.q.w, p.q.x, p.q.y, p.q.z]


def reanchor_dict(r) -> dict:
    """hda_reanchor_t as the harness keeps it (the ANCHOR telemetry's fields, docs/icd.md): the scalars,
    and anchor_prior / anchor_map as [x, y, z, qw, qx, qy, qz]."""
    out = {k: int(getattr(r, k)) for k in msg.ANCHOR_INTS}
    out.update({k: float(getattr(r, k)) for k in msg.ANCHOR_REALS})
    out["anchor_prior"] = [float(v) for v in _pose7(r.anchor_prior)]
    out["anchor_map"] = [float(v) for v in _pose7(r.anchor_map)]
    return out


def reanchor_pose(ra: dict | None):
    """The pose of frame 0 that defines the map frame: the re-anchored one when the flight found it, else
    None (the first frame's prior, as before the re-anchoring)."""
    if not ra or int(ra.get("status", REANCHOR_NONE)) != REANCHOR_DONE:
        return None
    return np.asarray(ra["anchor_map"], float)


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
        self.lib = load(lib_path)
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
        return check(func, code, allowed, self.lib)

    def reset(self):
        self._check("hda_reset", self.lib.hda_reset(self._ctx))

    def push_frame(self, number: int, time_s: float, rng: np.ndarray, flags: np.ndarray | None,
                   prior_pos, prior_quat, allowed=(0, -43)) -> PushResult:
        """hda_push_frame on these ranges as given (float32); a status outside allowed raises HdaError
        (allowed None: every status is returned)."""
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
        if allowed is not None:
            self._check("hda_push_frame", st, allowed)
        return PushResult.from_struct(st, res)

    def finish_dem(self):
        self._check("hda_finish_dem", self.lib.hda_finish_dem(self._ctx))

    def reanchor(self) -> dict:
        """hda_reanchor_result after the finish: the map frame against its anchor (reanchor_dict)."""
        r = Reanchor()
        self._check("hda_reanchor_result", self.lib.hda_reanchor_result(self._ctx, C.byref(r)))
        return reanchor_dict(r)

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
        """Run the HAA; params: a HaaParams struct (sil/flight/haa.py make_params), or its fields as kw."""
        p = params if params is not None else haa.make_params(**kw)
        res = haa.HaaResult()
        self._check("hda_run_haa", self.lib.hda_run_haa(self._ctx, C.byref(p), C.byref(res)))
        return haa.result_dict(res)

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
