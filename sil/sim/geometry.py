"""Geometry helpers: unit quaternions (w, x, y, z), Hamilton product, active
rotation (sensor -> landing-site frame L), poses p_L = R p_S + t.

All functions accept stacked inputs (leading dimensions broadcast) and work
in float64.
"""
from __future__ import annotations

import math

import numpy as np


def normalize(v, axis=-1):
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    return v / np.where(n == 0.0, 1.0, n)


def quat_normalize(q):
    """Unit quaternion with w >= 0 (the same rotation)."""
    q = normalize(q)
    return np.where(q[..., :1] < 0.0, -q, q)


def quat_mul(a, b):
    """Hamilton product a * b (apply b first, then a)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)


def quat_conj(q):
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_to_rot(q):
    """Rotation matrix R (active) of unit quaternion(s) q, shape (..., 3, 3)."""
    q = normalize(q)
    w, x, y, z = np.moveaxis(q, -1, 0)
    r = np.empty(q.shape[:-1] + (3, 3))
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - w * z)
    r[..., 0, 2] = 2 * (x * z + w * y)
    r[..., 1, 0] = 2 * (x * y + w * z)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - w * x)
    r[..., 2, 0] = 2 * (x * z - w * y)
    r[..., 2, 1] = 2 * (y * z + w * x)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def rot_to_quat(r):
    """Unit quaternion (w >= 0) of rotation matrix/matrices r (Shepperd)."""
    r = np.asarray(r, dtype=np.float64)
    shp = r.shape[:-2]
    r = r.reshape(-1, 3, 3)
    q = np.empty((r.shape[0], 4))
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    diag = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    k = np.argmax(diag, axis=1)
    for n in range(r.shape[0]):
        m = r[n]
        if k[n] == 0:
            s = 2.0 * np.sqrt(max(1.0 + tr[n], 0.0))
            q[n] = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
        elif k[n] == 1:
            s = 2.0 * np.sqrt(max(1.0 + m[0, 0] - m[1, 1] - m[2, 2], 0.0))
            q[n] = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
        elif k[n] == 2:
            s = 2.0 * np.sqrt(max(1.0 + m[1, 1] - m[0, 0] - m[2, 2], 0.0))
            q[n] = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
        else:
            s = 2.0 * np.sqrt(max(1.0 + m[2, 2] - m[0, 0] - m[1, 1], 0.0))
            q[n] = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    return quat_normalize(q).reshape(shp + (4,))


def quat_from_rotvec(w):
    """Exp map: rotation vector (axis * angle, rad) -> unit quaternion."""
    w = np.asarray(w, dtype=np.float64)
    ang = np.linalg.norm(w, axis=-1, keepdims=True)
    half = 0.5 * ang
    # sin(half)/ang with a series near zero
    k = np.where(ang > 1e-12, np.sin(half) / np.where(ang > 1e-12, ang, 1.0), 0.5 - ang * ang / 48.0)
    return np.concatenate([np.cos(half), w * k], axis=-1)


def quat_from_axis_angle(axis, ang):
    """Unit quaternion (w, x, y, z) of a rotation by ang (rad) about axis (any length, not zero)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    return np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * a])


def quat_to_rotvec(q):
    """Log map: unit quaternion -> rotation vector with angle in [0, pi]."""
    q = quat_normalize(q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    ang = 2.0 * np.arctan2(s, q[..., :1])
    k = np.where(s > 1e-12, ang / np.where(s > 1e-12, s, 1.0), 2.0)
    return v * k


def quat_angle_between(a, b):
    """Rotation angle (rad, [0, pi]) between unit quaternions a and b."""
    d = np.abs(np.sum(normalize(a) * normalize(b), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def rotate(q, v):
    """Rotate vector(s) v by quaternion(s) q."""
    return np.einsum("...ij,...j->...i", quat_to_rot(q), np.asarray(v, dtype=np.float64))


def look_at(pos, target, heading):
    """Rotation matrix (sensor -> L) whose +z boresight points from pos to
    target; sensor +x is horizontal-ish, perpendicular to the boresight and to
    `heading` (x = z cross heading); +y = z cross x completes the right-handed
    frame (for a nadir view with heading north: x east, y south)."""
    z = normalize(np.asarray(target, float) - np.asarray(pos, float))
    x = np.cross(z, np.asarray(heading, float))
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, np.array([0.0, 1.0, 0.0]))
        if np.linalg.norm(x) < 1e-9:
            x = np.cross(z, np.array([1.0, 0.0, 0.0]))
    x = normalize(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def pose_apply(q, t, p_s):
    """p_L = R(q) p_S + t, p_s shape (..., 3)."""
    return rotate(q, p_s) + np.asarray(t, dtype=np.float64)
