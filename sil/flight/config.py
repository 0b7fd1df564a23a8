"""The one configuration builder of the harness, and the flight HAA parameters.

A configuration has one shape from the scenario to the C struct: {group: {field: value}} with the
groups and fields of hda_config_t (sensor, grid, sr, reg), the layout the CONFIGURE message carries
(docs/icd.md, sil/flight/link/msg.py). flight_config builds it from a scenario; the links encode it,
the in-process adapter writes it into hda_config_t (sil/flight/binding.py config_struct).

The HAA tolerance policy is the flight software's (issue 15): the harness passes the scenario's
criteria and selects the onboard operating point (h_tol_psf 2), nothing more."""
from __future__ import annotations

import math

from .link import msg

# Flight HAA parameters beyond the scenario's criteria (radius, h_tol, slope): the same for every
# scenario kind. h_tol_psf 2 makes the flight derive its elevation tolerance, margin and slope
# tolerance onboard from the design-reference hazard (a rock h_tol high, height / diameter
# HDA_HAA_REF_HD_RATIO, flagged with probability HDA_HAA_DETECT_PROB) and the finished map's own PSF
# and per-cell noise (docs/algorithms.md, "Operating point from a detection requirement"); the harness
# only selects that policy. margin_m is an extra allowance added onboard (none).
FLIGHT_HAA = {"c_req": 2, "step": 1, "margin_m": 0.0, "h_tol_psf": 2, "divert_max_m": 30.0, "n_sites": 5}


def flight_config(sc, overrides: dict | None = None) -> dict:
    """The configuration of a scenario: the defaults (msg.config_default, equal to hda_config_default),
    the scenario's sensor and grid, then overrides ({group: {field: value}})."""
    s, g = sc.sensor, sc.meta["grid"]
    cfg = {"sensor": dict(cols=int(s["cols"]), rows=int(s["rows"]), f=float(s["f"]), cx=float(s["cx"]),
                          cy=float(s["cy"]), range_min=1.0, range_max=float(s["range_max_m"]),
                          beam_sigma_px=float(s["beam_sigma_px"])),
           "grid": dict(x0=float(g["x0"]), y0=float(g["y0"]), cell=float(g["cell"]), rows=int(g["rows"]),
                        cols=int(g["cols"]))}
    for grp, fields in (overrides or {}).items():
        cfg.setdefault(grp, {}).update(fields)
    return msg.merge_config(cfg)


def haa_params(sc, last_pos, last_quat, extra: dict | None = None) -> dict:
    """The HAA parameters of a run: the scenario's criteria, the vehicle pose (the last frame's), FLIGHT_HAA,
    then extra."""
    h = sc.haa
    p = dict(radius_m=float(h["radius"]), h_tol_m=float(h["h_tol"]), slope_tol_rad=math.radians(float(h["slope_deg"])),
             vehicle_pos=tuple(float(v) for v in last_pos), vehicle_att=tuple(float(v) for v in last_quat))
    p.update(FLIGHT_HAA)
    p.update(extra or {})
    return p


def parse_value(v: str):
    """A command-line value: a float when it has '.', 'e' or 'E', else an int."""
    return float(v) if any(c in v for c in ".eE") else int(v)


def parse_assignments(items) -> dict:
    """['NAME=VALUE', ...] -> {NAME: value} (--haa)."""
    out = {}
    for it in items:
        k, _, v = it.partition("=")
        out[k] = parse_value(v)
    return out


def parse_overrides(items) -> dict:
    """['GROUP.FIELD=VALUE', ...] (--set) -> {group: {field: value}}, the configuration's shape."""
    out: dict = {}
    for key, val in parse_assignments(items).items():
        grp, dot, name = key.partition(".")
        if not dot:
            raise ValueError(f"--set {key}: expected GROUP.FIELD=VALUE")
        out.setdefault(grp, {})[name] = val
    return out
