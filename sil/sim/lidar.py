"""Flash lidar model: pinhole FPA, sub-ray beam footprint, range noise,
quantisation, maximum range, dead pixels, dropouts and outliers."""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict

import numpy as np

from . import geometry as geo

FLAG_DEAD = 1        # known non-responsive pixel (fixed for the run)
FLAG_NO_RETURN = 2   # no return (range 0)
FLAG_LOW_SNR = 4     # reserved: saturated / low SNR (not modelled)


@dataclass
class SensorParams:
    cols: int = 128
    rows: int = 128
    fov_deg: float = 8.0            # full field of view across the columns
    beam_sigma_px: float = 0.5      # Gaussian beam profile sigma (pixels)
    subrays: int = 3                # subrays x subrays per pixel
    range_noise_m: float = 0.05     # 1 sigma
    quant_m: float = 0.01           # range quantisation step (0: none)
    range_max_m: float = 1500.0
    dead_frac: float = 0.005        # fraction of non-responsive pixels
    dead_cluster_share: float = 0.5 # share of the dead pixels that sit in clusters
    dead_cluster_size: int = 12     # pixels per cluster (about)
    dropout_rate: float = 0.002     # per pixel per frame (range 0, flag 2)
    outlier_rate: float = 0.0005    # per pixel per frame (range spike, no flag)
    outlier_min_m: float = 2.0
    outlier_max_m: float = 10.0

    @property
    def f(self) -> float:
        return (self.cols / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)

    @property
    def cx(self) -> float:
        return (self.cols - 1) / 2.0

    @property
    def cy(self) -> float:
        return (self.rows - 1) / 2.0

    def meta(self) -> dict:
        d = asdict(self)
        d.update(f=self.f, cx=self.cx, cy=self.cy)
        return d


def pixel_dirs(s: SensorParams, du=0.0, dv=0.0):
    """Unit directions (rows, cols, 3) in the sensor frame of the points
    (u + du, v + dv) of every pixel (u = column, v = row)."""
    u = np.arange(s.cols, dtype=np.float64)[None, :] + du
    v = np.arange(s.rows, dtype=np.float64)[:, None] + dv
    x = np.broadcast_to((u - s.cx) / s.f, (s.rows, s.cols))
    y = np.broadcast_to((v - s.cy) / s.f, (s.rows, s.cols))
    d = np.stack([x, y, np.ones((s.rows, s.cols))], axis=-1)
    return geo.normalize(d)


def subray_pattern(s: SensorParams):
    """Sub-ray offsets (du, dv) inside the pixel (pixel corners at +-0.5) and
    normalised Gaussian beam weights."""
    n = max(int(s.subrays), 1)
    o = (np.arange(n) + 0.5) / n - 0.5
    du, dv = np.meshgrid(o, o)
    du, dv = du.ravel(), dv.ravel()
    if s.beam_sigma_px > 0:
        w = np.exp(-(du * du + dv * dv) / (2.0 * s.beam_sigma_px ** 2))
    else:
        w = np.ones_like(du)
    return du, dv, w / w.sum()


def make_dead_mask(s: SensorParams, rng):
    """Fixed non-responsive pixels: round(dead_frac * N) in total, a share of
    them grown as compact random clusters, the rest scattered."""
    n_pix = s.rows * s.cols
    n_dead = int(round(s.dead_frac * n_pix))
    dead = np.zeros((s.rows, s.cols), dtype=bool)
    n_cl = int(round(n_dead * s.dead_cluster_share))
    nbr = ((0, 1), (1, 0), (0, -1), (-1, 0))
    count = 0
    while count < n_cl:
        size = min(max(int(s.dead_cluster_size), 2), n_cl - count + 1)
        if n_cl - count < 2 and count > 0:
            # too few left for a new cluster: grow an existing one
            cand = np.argwhere(dead)
            seed = tuple(int(v) for v in cand[int(rng.integers(len(cand)))])
            size = 1 + n_cl - count
        else:
            seed = (int(rng.integers(s.rows)), int(rng.integers(s.cols)))
        cl = [seed]
        if not dead[seed]:
            dead[seed] = True
            count += 1
        tries = 0
        while len(cl) < size and count < n_cl and tries < 50 * size:
            tries += 1
            r, c = cl[int(rng.integers(len(cl)))]
            dr, dc = nbr[int(rng.integers(4))]
            q = (r + dr, c + dc)
            if 0 <= q[0] < s.rows and 0 <= q[1] < s.cols and not dead[q]:
                dead[q] = True
                cl.append(q)
                count += 1
    rest = n_dead - int(dead.sum())
    if rest > 0:
        free = np.flatnonzero(~dead.ravel())
        pick = rng.choice(free, size=rest, replace=False)
        dead.ravel()[pick] = True
    return dead


class FlashLidar:
    """One sensor for a run: the dead-pixel map is fixed at construction."""

    def __init__(self, params: SensorParams, rng):
        self.p = params
        self.dead = make_dead_mask(params, rng)
        du, dv, self.w = subray_pattern(params)
        self.sub_dirs = np.stack([pixel_dirs(params, a, b) for a, b in zip(du, dv)], axis=2)
        self.centre_dirs = pixel_dirs(params)

    def true_range(self, terrain, pos, quat):
        """Noise-free beam-weighted range per pixel (NaN = no return)."""
        p = self.p
        R = geo.quat_to_rot(quat)
        d = self.sub_dirs.reshape(-1, 3) @ R.T
        t = terrain.cast(np.broadcast_to(np.asarray(pos, float), d.shape), d, t_max=p.range_max_m)
        t = t.reshape(p.rows, p.cols, -1)
        ok = np.isfinite(t) & (t <= p.range_max_m)
        w = np.where(ok, self.w[None, None, :], 0.0)
        wsum = w.sum(axis=2)
        r = np.where(ok, t, 0.0)
        rng_ = (w * r).sum(axis=2) / np.where(wsum > 0, wsum, 1.0)
        return np.where(wsum >= 0.5, rng_, np.nan)

    def frame(self, terrain, pos, quat, rng):
        """One frame: (range float32 [rows, cols] m, 0 = no return; flags
        uint8). Random draws in a fixed order: noise, dropouts, outliers."""
        p = self.p
        r = self.true_range(terrain, pos, quat)
        shape = r.shape
        noise = rng.standard_normal(shape) * p.range_noise_m
        drop = rng.random(shape) < p.dropout_rate
        out = rng.random(shape) < p.outlier_rate
        mag = rng.uniform(p.outlier_min_m, p.outlier_max_m, shape) * np.where(rng.random(shape) < 0.5, -1.0, 1.0)
        meas = r + noise + np.where(out, mag, 0.0)
        if p.quant_m > 0:
            meas = np.round(meas / p.quant_m) * p.quant_m
        none = ~np.isfinite(r) | drop | self.dead | (meas <= 0) | (meas > p.range_max_m)
        rng_img = np.where(none, 0.0, meas).astype(np.float32)
        flags = np.zeros(shape, dtype=np.uint8)
        flags[self.dead] |= FLAG_DEAD
        flags[rng_img == 0] |= FLAG_NO_RETURN
        return rng_img, flags
