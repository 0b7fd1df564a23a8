"""The in-process flight adapter: the library through ctypes (sil/flight/binding.py) behind the flight
interface (sil/flight/interface.py), fed the ranges the links would carry (sil/flight/quantise.py)."""
from __future__ import annotations

from . import haa
from .binding import Fsw, config_struct
from .interface import MAP_NAMES, Flight
from .link import msg
from .quantise import as_decoded

POSE_FIELDS = ("reg_status", "degenerate_dirs", "iterations", "residual_rms_m", "inlier_frac", "correction_m",
               "correction_rad", "px_used", "px_flagged", "px_no_return", "px_off_dem", "px_outlier", "cells_hit")


def pose_dict(r) -> dict:
    """A push result (binding.PushResult) as the POSE telemetry's dict (msg.decode_pose's keys)."""
    t = tuple(float(v) for v in r.pos)
    q = tuple(float(v) for v in r.quat)
    out = {"status": int(r.status), "number": int(r.number), "pose": t + q, "t": t, "q": q, "cov": r.cov}
    out.update({k: getattr(r, k) for k in POSE_FIELDS})
    return out


class InprocFlight(Flight):
    """The flight library in this process, with the flight interface."""

    link = "inproc"

    def __init__(self, lib_path=None):
        self.fsw = None
        self.lib_path = lib_path

    def configure(self, cfg: dict):
        """hda_init with this configuration ({group: {field: value}}); HdaError if it is refused."""
        self.fsw = Fsw(config_struct(cfg), self.lib_path)

    def push_frame(self, number, time_s, ranges_m, prior, flags=None, fmt=msg.RANGE_U16, scale=None):
        rf = as_decoded(ranges_m, fmt, scale)
        r = self.fsw.push_frame(number, time_s, rf, flags, prior[:3], prior[3:], allowed=None)
        return pose_dict(r)

    def finish(self) -> dict:
        self.fsw.finish_dem()
        return self.fsw.reanchor()

    def run_haa(self, params: dict) -> dict:
        return self.fsw.run_haa(haa.make_params(**params))

    def maps(self) -> dict:
        get = {"dem": self.fsw.dem, "dem_raw": self.fsw.dem_raw, "confidence": self.fsw.confidence,
               "class": self.fsw.class_map, "safe": self.fsw.safe_map}
        return {name: get[name]() for name in MAP_NAMES}

    def status(self) -> dict:
        return {}

    def alive(self) -> bool:
        return self.fsw is not None

    def close(self):
        self.fsw = None
