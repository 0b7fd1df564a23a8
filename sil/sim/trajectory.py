"""Sensor trajectories (truth poses) and navigation priors."""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict

import numpy as np

from . import geometry as geo


@dataclass
class LunarTrajectoryParams:
    """Straight approach toward the target along a fixed line of sight of
    elevation glide_deg (seen from the target), decelerating uniformly from
    v_start at slant range r_start to v_end at altitude alt_end. The sensor
    boresight points at the target (aim point), plus a slow sinusoidal
    attitude oscillation on each axis and white per-frame jitter."""
    glide_deg: float = 60.0
    azimuth_deg: float = 0.0        # vehicle comes from this direction (0 = from the south, heading north)
    r_start: float = 1100.0
    alt_end: float = 480.0
    v_start: float = 40.0
    v_end: float = 20.0
    rate_hz: float = 30.0
    stride: int = 1                 # keep every stride-th frame of the 30 Hz stream (1: every frame)
    max_frames: int = 0             # 0: all kept frames; else the first max_frames of them
    osc_amp_deg: float = 0.3        # amplitude of the slow attitude oscillation, per axis
    osc_period_s: tuple = (9.0, 13.0, 17.0)
    jitter_deg: float = 0.01        # 1 sigma per frame, per axis


@dataclass
class GantryTrajectoryParams:
    """Sensor lowered at constant speed from z_start to z_end, looking at
    nadir, with a random pendulum-like lateral swing (two sinusoids per axis
    with random phases) and the matching tilt, plus jitter."""
    z_start: float = 50.0
    z_end: float = 25.0
    speed: float = 2.5
    rate_hz: float = 30.0
    stride: int = 3
    max_frames: int = 0
    swing_m: float = 0.8            # lateral swing amplitude (each axis)
    swing_period_s: float = 6.0
    tilt_deg: float = 0.5           # tilt amplitude accompanying the swing
    jitter_deg: float = 0.01


@dataclass
class NavErrorParams:
    """Navigation prior = truth + error. Position: a constant bias of
    magnitude pos_bias_m in a random direction plus a random walk of
    pos_rw_m per sqrt(s) per axis. Attitude: a bias rotation of att_bias_deg
    about a random axis plus a random walk of att_rw_deg per sqrt(s) per axis,
    applied on the left (R_prior = R_err R_true)."""
    pos_bias_m: float = 0.5
    pos_rw_m: float = 0.05
    att_bias_deg: float = 0.05
    att_rw_deg: float = 0.01


def _frame_times(duration, rate_hz, stride, max_frames):
    n_all = int(math.floor(duration * rate_hz)) + 1
    idx = np.arange(0, n_all, max(int(stride), 1))
    if max_frames and max_frames > 0:
        idx = idx[:max_frames]
    return idx / rate_hz


def _small_rot(angles):
    """Rotation matrices of small rotation vectors (n, 3)."""
    return geo.quat_to_rot(geo.quat_from_rotvec(angles))


def lunar_trajectory(p: LunarTrajectoryParams, rng, target=(0.0, 0.0, 0.0)):
    """Returns t [N], pos [N,3], quat [N,4] (sensor -> L, truth)."""
    target = np.asarray(target, float)
    g = math.radians(p.glide_deg)
    az = math.radians(p.azimuth_deg)
    # unit vector from target to vehicle: comes from the azimuth direction
    horiz = np.array([-math.sin(az), -math.cos(az), 0.0])     # az 0: south of the target
    los = horiz * math.cos(g) + np.array([0.0, 0.0, math.sin(g)])
    r_end = p.alt_end / math.sin(g)
    path = p.r_start - r_end
    if path <= 0:
        raise ValueError("r_start must exceed the slant range at alt_end")
    acc = (p.v_start ** 2 - p.v_end ** 2) / (2.0 * path)
    dur = (p.v_start - p.v_end) / acc if acc > 0 else path / p.v_start
    t = _frame_times(dur, p.rate_hz, p.stride, p.max_frames)
    s = p.v_start * t - 0.5 * acc * t * t
    r = p.r_start - s
    pos = target + r[:, None] * los
    heading = -horiz
    n = t.size
    amp = math.radians(p.osc_amp_deg)
    ph = rng.uniform(0, 2 * np.pi, 3)
    per = np.asarray(p.osc_period_s, float)
    osc = amp * np.sin(2 * np.pi * t[:, None] / per[None, :] + ph[None, :])
    jit = rng.standard_normal((n, 3)) * math.radians(p.jitter_deg)
    Rp = _small_rot(osc + jit)          # perturbation in the sensor frame
    R = np.empty((n, 3, 3))
    for k in range(n):
        R[k] = geo.look_at(pos[k], target, heading) @ Rp[k]
    return t, pos, geo.rot_to_quat(R)


def gantry_trajectory(p: GantryTrajectoryParams, rng):
    dur = (p.z_start - p.z_end) / p.speed
    t = _frame_times(dur, p.rate_hz, p.stride, p.max_frames)
    n = t.size
    z = p.z_start - p.speed * t
    ph = rng.uniform(0, 2 * np.pi, 4)
    w = 2 * np.pi / p.swing_period_s
    k2 = rng.uniform(1.3, 1.9)
    sx = 0.7 * np.sin(w * t + ph[0]) + 0.3 * np.sin(k2 * w * t + ph[1])
    sy = 0.7 * np.sin(w * t * 0.83 + ph[2]) + 0.3 * np.sin(k2 * w * t * 0.9 + ph[3])
    pos = np.column_stack([p.swing_m * sx, p.swing_m * sy, z])
    tilt = math.radians(p.tilt_deg)
    # nadir-looking: sensor z = -L z, sensor x = L x, sensor y = -L y
    R0 = np.diag([1.0, -1.0, -1.0])
    rv = np.column_stack([-tilt * sy, tilt * sx, np.zeros(n)]) \
        + rng.standard_normal((n, 3)) * math.radians(p.jitter_deg)
    R = _small_rot(rv) @ R0
    return t, pos, geo.rot_to_quat(R)


def nav_prior(t, pos, quat, p: NavErrorParams, rng):
    """Prior poses = truth + bias + random walk (see NavErrorParams)."""
    n = t.size
    dt = np.diff(t, prepend=t[0])
    u = rng.standard_normal(3)
    u /= np.linalg.norm(u)
    pb = p.pos_bias_m * u
    prw = np.cumsum(rng.standard_normal((n, 3)) * p.pos_rw_m * np.sqrt(dt)[:, None], axis=0)
    a = rng.standard_normal(3)
    a /= np.linalg.norm(a)
    ab = math.radians(p.att_bias_deg) * a
    arw = np.cumsum(rng.standard_normal((n, 3)) * math.radians(p.att_rw_deg) * np.sqrt(dt)[:, None], axis=0)
    qe = geo.quat_from_rotvec(ab[None, :] + arw)
    q = geo.quat_normalize(geo.quat_mul(qe, quat))
    return pos + pb + prw, q


def params_dict(p) -> dict:
    d = asdict(p)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
