"""Truth terrain: height fields with exact ray casting, and the lunar and
gantry terrain generators.

Height-field convention (same as the DEM grid): origin (x0, y0) is the
south-west corner, sample (i, j) (row i northward, column j eastward) sits at
x = x0 + (j + 0.5) cell, y = y0 + (i + 0.5) cell.  For area averaging
(sil.truth.truth_dem) a sample stands for its cell of side `cell`; for ray
casting the surface is the bilinear interpolant of the samples, defined over
the rectangle spanned by the sample centres.  Within one bilinear patch the
height along a ray is a quadratic in the ray parameter, so the first hit is
found by solving that quadratic exactly (no iteration), after a two-level
cell-by-cell march (blocks of BLOCK x BLOCK patches bounded by their maximum
height, then the patches inside candidate blocks).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, asdict

import numpy as np

BLOCK = 8          # patches per side of a max-height block of the ray marcher
_EPS_T = 1e-7      # metres: nudge along the ray to pick the next cell


class HeightField:
    """Regular height-field samples z[row, col] with bilinear surface."""

    def __init__(self, x0: float, y0: float, cell: float, z: np.ndarray):
        self.x0 = float(x0)
        self.y0 = float(y0)
        self.cell = float(cell)
        self.z = np.ascontiguousarray(z, dtype=np.float64)
        if self.z.ndim != 2 or min(self.z.shape) < 2:
            raise ValueError("height field needs at least 2x2 samples")
        self._zmin = float(np.nanmin(self.z))
        self._zmax = float(np.nanmax(self.z))
        self._build_blocks()

    @property
    def rows(self) -> int:
        return self.z.shape[0]

    @property
    def cols(self) -> int:
        return self.z.shape[1]

    def meta(self) -> dict:
        return {"x0": self.x0, "y0": self.y0, "cell": self.cell,
                "rows": self.rows, "cols": self.cols}

    def sample_x(self):
        return self.x0 + (np.arange(self.cols) + 0.5) * self.cell

    def sample_y(self):
        return self.y0 + (np.arange(self.rows) + 0.5) * self.cell

    def inside(self, x, y):
        """True where (x, y) lies within the bilinear surface's domain."""
        gx = (np.asarray(x) - self.x0) / self.cell - 0.5
        gy = (np.asarray(y) - self.y0) / self.cell - 0.5
        return (gx >= 0) & (gx <= self.cols - 1) & (gy >= 0) & (gy <= self.rows - 1)

    def height(self, x, y):
        """Bilinear height at (x, y) (clamped to the domain)."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        gx = np.clip((x - self.x0) / self.cell - 0.5, 0.0, self.cols - 1.0)
        gy = np.clip((y - self.y0) / self.cell - 0.5, 0.0, self.rows - 1.0)
        j = np.minimum(np.floor(gx).astype(np.int64), self.cols - 2)
        i = np.minimum(np.floor(gy).astype(np.int64), self.rows - 2)
        fx = gx - j
        fy = gy - i
        z = self.z
        return (z[i, j] * (1 - fx) * (1 - fy) + z[i, j + 1] * fx * (1 - fy)
                + z[i + 1, j] * (1 - fx) * fy + z[i + 1, j + 1] * fx * fy)

    # ------------------------------------------------------------------ rays
    def _build_blocks(self):
        b = BLOCK
        pr, pc = self.rows - 1, self.cols - 1          # patches
        nbr, nbc = -(-pr // b), -(-pc // b)
        zp = np.full((nbr * b + 1, nbc * b + 1), -np.inf)
        zp[:self.rows, :self.cols] = self.z
        a = zp[:nbr * b].reshape(nbr, b, -1).max(axis=1)
        a = np.maximum(a, zp[b::b])                      # shared top row
        c = a[:, :nbc * b].reshape(nbr, nbc, b).max(axis=2)
        c = np.maximum(c, a[:, b::b])                    # shared right column
        self._bmax = c
        self._nbr, self._nbc = nbr, nbc

    def cast(self, o, d, t_max=np.inf):
        """First intersection of rays o + t d (d unit) with the surface: t (metres along d), NaN for a
        miss."""
        return self.cast_entry(o, d, t_max)[0]

    def cast_entry(self, o, d, t_max=np.inf):
        """cast, and per ray whether it entered the domain's vertical boundary below the surface (the hit
        is then reported at the entry): (t, entry_below)."""
        o = np.atleast_2d(np.asarray(o, dtype=np.float64))
        d = np.atleast_2d(np.asarray(d, dtype=np.float64))
        o, d = np.broadcast_arrays(o, d)
        c = self.cell
        gx0 = (o[:, 0] - self.x0) / c - 0.5
        gy0 = (o[:, 1] - self.y0) / c - 0.5
        ax = d[:, 0] / c
        ay = d[:, 1] / c
        t_lo, t_hi, t_lo_xy, zlo = self._clip(o, d, gx0, gy0, ax, ay, t_max)
        n = o.shape[0]
        hit = np.full(n, np.nan)
        below = np.zeros(n, dtype=bool)
        act = np.nonzero(t_lo <= t_hi)[0]
        if act.size:
            act = self._entries_below(o, d, act, t_lo_xy, zlo, t_hi, hit, below)
        self._march(o, d, gx0, gy0, ax, ay, act, t_lo.copy(), t_hi, hit)
        return hit, below

    def _clip(self, o, d, gx0, gy0, ax, ay, t_max):
        """Slab clip of each ray to the x, y domain and the z band of the surface: (t_lo, t_hi, the x, y
        entry t_lo_xy, the band's entry zlo)."""
        n = o.shape[0]
        oz, dz = o[:, 2], d[:, 2]
        t_lo = np.zeros(n)
        t_hi = np.full(n, float(t_max))
        with np.errstate(divide="ignore", invalid="ignore"):
            for g0, a, hi in ((gx0, ax, self.cols - 1.0), (gy0, ay, self.rows - 1.0)):
                ta = (0.0 - g0) / a
                tb = (hi - g0) / a
                lo = np.where(a != 0, np.minimum(ta, tb), np.where((g0 >= 0) & (g0 <= hi), -np.inf, np.inf))
                up = np.where(a != 0, np.maximum(ta, tb), np.where((g0 >= 0) & (g0 <= hi), np.inf, -np.inf))
                t_lo = np.maximum(t_lo, lo)
                t_hi = np.minimum(t_hi, up)
            zlo_b, zhi_b = self._zmin - 1e-6, self._zmax + 1e-6     # band never of zero thickness
            tz1 = (zlo_b - oz) / dz
            tz2 = (zhi_b - oz) / dz
            zlo = np.where(dz != 0, np.minimum(tz1, tz2),
                           np.where((oz >= zlo_b) & (oz <= zhi_b), -np.inf, np.inf))
            zhi = np.where(dz != 0, np.maximum(tz1, tz2),
                           np.where((oz >= zlo_b) & (oz <= zhi_b), np.inf, -np.inf))
        # rays below zmin never hit from above; keep the band's upper entry
        t_lo_xy = t_lo.copy()
        t_lo = np.maximum(t_lo, zlo)
        t_hi = np.minimum(t_hi, zhi)
        return t_lo, t_hi, t_lo_xy, zlo

    def _entries_below(self, o, d, act, t_lo_xy, zlo, t_hi, hit, below):
        """The rays of act that enter the x, y boundary already below the surface: hit at the entry, marked
        in below; returns the other rays of act."""
        te = t_lo_xy[act]
        fin = np.isfinite(te) & (te >= 0) & (te >= zlo[act]) & (te <= t_hi[act])
        if not np.any(fin):
            return act
        k = act[fin]
        px = o[k, 0] + te[fin] * d[k, 0]
        py = o[k, 1] + te[fin] * d[k, 1]
        under = (o[k, 2] + te[fin] * d[k, 2]) < self.height(px, py)
        kb = k[under]
        hit[kb] = t_lo_xy[kb]
        below[kb] = True
        return act[~np.isin(act, kb)]

    def _march(self, o, d, gx0, gy0, ax, ay, act, t, t_hi, hit):
        """Block march of the rays act from t to t_hi: each block whose maximum height the ray reaches is
        searched patch by patch (_fine); the first hit goes into hit."""
        oz, dz = o[:, 2], d[:, 2]
        b = float(BLOCK)
        bmax = self._bmax
        # per-ray inverse slopes (a zero slope gets a huge inverse: boundary never reached)
        tiny = 1e-300
        iax = 1.0 / np.where(ax == 0, tiny, ax)
        iay = 1.0 / np.where(ay == 0, tiny, ay)
        sx = (ax >= 0).astype(np.float64)
        sy = (ay >= 0).astype(np.float64)
        idz = 1.0 / np.where(dz == 0, tiny, dz)
        while act.size:
            tt = t[act]
            te = tt + _EPS_T
            g0x, g0y = gx0[act], gy0[act]
            bj = np.clip(np.floor((g0x + ax[act] * te) / b), 0, self._nbc - 1)
            bi = np.clip(np.floor((g0y + ay[act] * te) / b), 0, self._nbr - 1)
            tnx = ((bj + sx[act]) * b - g0x) * iax[act]
            tny = ((bi + sy[act]) * b - g0y) * iay[act]
            tb_ = np.minimum(np.maximum(np.minimum(tnx, tny), te), t_hi[act])   # always progress
            zb = bmax[bi.astype(np.int64), bj.astype(np.int64)]
            dzz = dz[act]
            tz = (zb - oz[act]) * idz[act]
            # sub-interval of [tt, tb_] where the ray is at or below the block's max height
            s0 = np.where(dzz < 0, np.maximum(tt, tz), tt)
            s1 = np.where(dzz > 0, np.minimum(tb_, tz), tb_)
            flat = dzz == 0
            if np.any(flat):
                above = flat & (oz[act] > zb)
                s0 = np.where(above, np.inf, s0)
            cand = np.nonzero(s0 <= s1)[0]
            found = np.zeros(act.size, dtype=bool)
            if cand.size:
                th = self._fine(o, d, gx0, gy0, ax, ay, act[cand], s0[cand], s1[cand])
                ok = ~np.isnan(th)
                hit[act[cand[ok]]] = th[ok]
                found[cand[ok]] = True
            t[act] = tb_
            keep = (~found) & (tb_ < t_hi[act])
            act = act[keep]

    def _fine(self, o, d, gx0, gy0, ax, ay, idx, s0, s1):
        """Patch-by-patch exact search over [s0, s1] for rays idx."""
        res = np.full(idx.size, np.nan)
        sub = np.arange(idx.size)
        t = s0.copy()
        z = self.z
        cm2, rm2 = self.cols - 2, self.rows - 2
        while sub.size:
            k = idx[sub]
            tt = t[sub]
            te = tt + _EPS_T
            g0x, g0y, aax, aay = gx0[k], gy0[k], ax[k], ay[k]
            j = np.clip(np.floor(g0x + aax * te), 0, cm2).astype(np.int64)
            i = np.clip(np.floor(g0y + aay * te), 0, rm2).astype(np.int64)
            with np.errstate(divide="ignore", invalid="ignore"):
                tnx = np.where(aax > 0, (j + 1 - g0x) / aax, np.where(aax < 0, (j - g0x) / aax, np.inf))
                tny = np.where(aay > 0, (i + 1 - g0y) / aay, np.where(aay < 0, (i - g0y) / aay, np.inf))
            tb = np.minimum(np.maximum(np.minimum(tnx, tny), te), s1[sub])
            fx0 = g0x + aax * tt - j
            fy0 = g0y + aay * tt - i
            z00 = z[i, j]
            z01 = z[i, j + 1]
            z10 = z[i + 1, j]
            z11 = z[i + 1, j + 1]
            B = z01 - z00
            C = z10 - z00
            D = z00 - z01 - z10 + z11
            c0 = o[k, 2] + d[k, 2] * tt - (z00 + B * fx0 + C * fy0 + D * fx0 * fy0)
            c1 = d[k, 2] - B * aax - C * aay - D * (fx0 * aay + fy0 * aax)
            c2 = -D * aax * aay
            tau = _first_root(c0, c1, c2)
            L = tb - tt
            hitm = tau <= L * (1 + 1e-12) + 1e-12
            res[sub[hitm]] = tt[hitm] + tau[hitm]
            t[sub] = tb
            keep = (~hitm) & (tb < s1[sub])
            sub = sub[keep]
        return res


def _first_root(c0, c1, c2):
    """Smallest tau >= 0 with c0 + c1 tau + c2 tau^2 = 0 (inf if none); 0
    when c0 <= 0 (already at/below the surface)."""
    out = np.full(c0.shape, np.inf)
    out[c0 <= 0] = 0.0
    m = c0 > 0
    a, b, c = c2[m], c1[m], c0[m]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = b * b - 4 * a * c
        sq = np.sqrt(np.maximum(disc, 0.0))
        q = -0.5 * (b + np.where(b >= 0, sq, -sq))
        r1 = np.where(a != 0, q / a, np.inf)
        r2 = np.where(q != 0, c / q, np.inf)
        r1 = np.where((r1 >= 0) & np.isfinite(r1), r1, np.inf)
        r2 = np.where((r2 >= 0) & np.isfinite(r2), r2, np.inf)
        r = np.minimum(r1, r2)
        # linear case handled by r2 = c/q = -c/b when a == 0
        r = np.where(disc < 0, np.inf, r)
    out[m] = r
    return out


class Terrain:
    """Composite terrain: a fine height field, optionally embedded in a
    coarser one that covers the far field. A ray takes its fine hit; the
    coarse field is cast for rays that miss the fine one or enter its side
    below its surface (then the nearer hit wins). This assumes the far field
    does not occlude a ray before it reaches the fine patch, which holds
    unless a far-field slope next to the patch is steeper than the ray's
    elevation (60 degrees and more for the default lunar approach)."""

    def __init__(self, fine: HeightField, coarse: HeightField | None = None):
        self.fine = fine
        self.coarse = coarse

    def cast(self, o, d, t_max=np.inf):
        t, entry_below = self.fine.cast_entry(o, d, t_max)
        if self.coarse is None:
            return t
        need = np.isnan(t) | entry_below
        if np.any(need):
            o2 = np.atleast_2d(o)
            d2 = np.atleast_2d(d)
            o2, d2 = np.broadcast_arrays(o2, d2)
            tc = self.coarse.cast(o2[need], d2[need], t_max)
            t[need] = np.fmin(t[need], tc)
        return t

    def height(self, x, y):
        h = self.fine.height(x, y)
        if self.coarse is not None:
            h = np.where(self.fine.inside(x, y), h, self.coarse.height(x, y))
        return h


# ===================================================================== models
CRATER_A = 29174.0      # N(>D) = A D^-B per km^2, D in metres
CRATER_B = 1.92


def crater_cum_density(d, scale=1.0):
    """Cumulative crater density N(>D) per m^2."""
    return scale * CRATER_A * np.asarray(d, dtype=float) ** (-CRATER_B) * 1e-6


def sample_craters(rng, area_m2, d_min, d_max, scale=1.0):
    """Diameters of craters with d_min <= D <= d_max over area_m2, from the
    truncated power law N(>D) (Poisson count, inverse-CDF sizes)."""
    n_mean = (crater_cum_density(d_min, scale) - crater_cum_density(d_max, scale)) * area_m2
    n = rng.poisson(n_mean)
    u = rng.random(n)
    lo, hi = d_min ** (-CRATER_B), d_max ** (-CRATER_B)
    return (lo - u * (lo - hi)) ** (-1.0 / CRATER_B)


def rock_q(k):
    return 1.79 + 0.152 / k


def rock_cum_area(d, k):
    """Golombek-Rapp cumulative fractional area F_k(D) = k exp(-q D)."""
    return k * np.exp(-rock_q(k) * np.asarray(d, dtype=float))


def _rock_table(k, d_min, d_max=20.0, n=4000):
    """Cumulative number per m^2 N(>D) on a grid of D, from
    n(D) = -dF/dD / (pi D^2 / 4) = 4 k q exp(-q D) / (pi D^2)."""
    q = rock_q(k)
    dd = np.geomspace(d_min, d_max, n)
    dens = 4.0 * k * q * np.exp(-q * dd) / (math.pi * dd * dd)
    seg = 0.5 * (dens[1:] + dens[:-1]) * np.diff(dd)          # trapezoid
    # log-trapezoid is more accurate for the steep density: use it
    with np.errstate(divide="ignore", invalid="ignore"):
        r = dens[1:] / dens[:-1]
        lg = np.diff(dd) * (dens[1:] - dens[:-1]) / np.log(r)
        seg = np.where(np.isfinite(lg) & (r != 1), lg, seg)
    cum = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    return dd, cum


def rock_cum_number(d, k, d_min=0.05):
    """Cumulative number of rocks per m^2 with diameter > d (numerical)."""
    dd, cum = _rock_table(k, min(d_min, float(np.min(d))))
    return np.interp(d, dd, cum)


def sample_rocks(rng, area_m2, k, d_min, d_max=20.0):
    """Diameters of rocks with D >= d_min over area_m2 (Poisson count,
    inverse-CDF on the tabulated N(>D))."""
    dd, cum = _rock_table(k, d_min, d_max)
    n = rng.poisson(cum[0] * area_m2)
    u = rng.random(n) * cum[0]
    # cum decreasing in dd: invert
    return np.interp(u, cum[::-1], dd[::-1])


# ---------------------------------------------------------------- fractal
def _fbm_spectrum(shape, cell, hurst):
    ny, nx = shape
    kx = np.fft.fftfreq(nx, d=cell)
    ky = np.fft.fftfreq(ny, d=cell)
    kk = np.sqrt(kx[None, :] ** 2 + ky[:, None] ** 2)
    with np.errstate(divide="ignore"):
        s = np.where(kk > 0, kk ** (-(2.0 * hurst + 2.0)), 0.0)
    return kx, ky, kk, s


def fbm(rng, shape, cell, hurst, s0, k_min=0.0, k_max=np.inf):
    """fBm by spectral synthesis: PSD S(k) = s0 |k|^-(2H+2) (m^2 m^2) for
    k_min < |k| <= k_max, on a periodic grid."""
    kx, ky, kk, s = _fbm_spectrum(shape, cell, hurst)
    s = np.where((kk > k_min) & (kk <= k_max), s * s0, 0.0)
    w = rng.standard_normal(shape)
    zf = np.fft.fft2(w) * np.sqrt(s) / cell
    return np.fft.ifft2(zf).real


def fbm_structure(shape, cell, hurst, lag, k_min=0.0, k_max=np.inf):
    """Expected mean-square height difference at an x lag for s0 = 1."""
    kx, ky, kk, s = _fbm_spectrum(shape, cell, hurst)
    s = np.where((kk > k_min) & (kk <= k_max), s, 0.0)
    dk2 = 1.0 / (shape[0] * cell) / (shape[1] * cell)
    return float(np.sum(2.0 * s * (1.0 - np.cos(2 * np.pi * kx[None, :] * lag))) * dk2)


# ---------------------------------------------------------------- features
def crater_profile(r, diam, depth, rim):
    """Height of a crater at radial distance r: parabolic bowl from the rim
    crest (height rim) down to rim - depth at the centre; outside, ejecta
    rim * (R/r)^3 tapered smoothly to zero between 2R and 3R."""
    R = 0.5 * diam
    rr = np.asarray(r, dtype=float) / R
    inside = rim + depth * (rr * rr - 1.0)
    with np.errstate(divide="ignore"):
        ej = rim * np.where(rr > 0, rr, 1.0) ** -3.0
    tap = np.clip((3.0 - rr), 0.0, 1.0)
    tap = tap * tap * (3 - 2 * tap)
    return np.where(rr <= 1.0, inside, ej * tap)


def crater_depth_ratio(rng, diam):
    """Depth/diameter by size: small craters degrade fastest, so the mean
    ratio grows from 0.10 at D <= 1 m to 0.20 at D >= 50 m (log-linear),
    with +-0.02 uniform scatter, clipped to [0.1, 0.2]."""
    f = np.clip(np.log10(np.maximum(diam, 1e-9)) / math.log10(50.0), 0.0, 1.0)
    return np.clip(0.10 + 0.10 * f + rng.uniform(-0.02, 0.02, diam.size), 0.10, 0.20)


def _window(shape, x0, y0, cell, cx, cy, ext, pad):
    """Index window [i0, i1) x [j0, j1) of a grid around (cx, cy) reaching ext (plus pad cells at the far
    ends), and the cell-centre offsets xs, ys from (cx, cy); None when it misses the grid."""
    ny, nx = shape
    j0 = max(int(math.floor((cx - ext - x0) / cell)), 0)
    j1 = min(int(math.ceil((cx + ext - x0) / cell)) + pad, nx)
    i0 = max(int(math.floor((cy - ext - y0) / cell)), 0)
    i1 = min(int(math.ceil((cy + ext - y0) / cell)) + pad, ny)
    if j0 >= j1 or i0 >= i1:
        return None
    xs = x0 + (np.arange(j0, j1) + 0.5) * cell - cx
    ys = y0 + (np.arange(i0, i1) + 0.5) * cell - cy
    return i0, i1, j0, j1, xs, ys


def _stamp_crater(hf_z, x0, y0, cell, cx, cy, diam, depth, rim, profile=None):
    """Add a crater (profile(r, diam, depth, rim), default crater_profile) out to 1.5 diameters."""
    w = _window(hf_z.shape, x0, y0, cell, cx, cy, 1.5 * diam, 0)
    if w is None:
        return
    i0, i1, j0, j1, xs, ys = w
    r = np.sqrt(xs[None, :] ** 2 + ys[:, None] ** 2)
    hf_z[i0:i1, j0:j1] += (profile or crater_profile)(r, diam, depth, rim)


def rock_shape(xl, yl, a, b, height, p):
    """Superellipsoid cap: z = H (1 - rho^p)^(1/p), rho the elliptic radius
    in the rock's own axes (semi-axes a, b)."""
    rho = np.sqrt((xl / a) ** 2 + (yl / b) ** 2)
    return np.where(rho < 1.0, height * np.maximum(1.0 - rho ** p, 0.0) ** (1.0 / p), 0.0)


def _stamp_cap(z, base, x0, y0, cell, cx, cy, theta, ext, cap_fn):
    """Raise z to base + cap_fn(xl, yl) where the cap is positive, (xl, yl) the offsets in the object's axes
    (rotated by theta), over the window reaching ext."""
    w = _window(z.shape, x0, y0, cell, cx, cy, ext, 1)
    if w is None:
        return
    i0, i1, j0, j1, xs, ys = w
    ct, st = math.cos(theta), math.sin(theta)
    xl = ct * xs[None, :] + st * ys[:, None]
    yl = -st * xs[None, :] + ct * ys[:, None]
    cap = cap_fn(xl, yl)
    blk = z[i0:i1, j0:j1]
    np.maximum(blk, np.where(cap > 0, base[i0:i1, j0:j1] + cap, -np.inf), out=blk)


def _stamp_rock(z, base, x0, y0, cell, rk):
    cx, cy, a, b, theta, height, p = rk
    _stamp_cap(z, base, x0, y0, cell, cx, cy, theta, max(a, b), lambda xl, yl: rock_shape(xl, yl, a, b, height, p))


def random_rock_shapes(rng, diam):
    """Per rock: semi-axes (a, b) with aspect 0.6-1 and area-equivalent
    diameter diam, orientation, height = diam * U(0.35, 0.65) (mean D/2),
    superellipsoid exponent U(1.6, 4)."""
    n = diam.size
    asp = rng.uniform(0.6, 1.0, n)
    a = 0.5 * diam / np.sqrt(asp)
    b = 0.5 * diam * np.sqrt(asp)
    theta = rng.uniform(0, np.pi, n)
    h = diam * rng.uniform(0.35, 0.65, n)
    p = rng.uniform(1.6, 4.0, n)
    return a, b, theta, h, p


# ===================================================================== lunar
@dataclass
class LunarTerrainParams:
    fine_cell: float = 0.035          # truth sample spacing (DEM cell / 2)
    fine_half: float = 43.82          # half side of the fine patch (m)
    coarse_cell: float = 0.35
    coarse_half: float = 200.0        # half side of the far-field terrain
    rock_k: float = 0.07              # Golombek-Rapp rock abundance
    rock_d_min: float = 0.1
    rock_d_min_far: float = 1.0       # rocks rendered in the far field
    crater_scale: float = 1.0         # multiplies N(>D)
    crater_d_min: float = 0.5
    crater_d_max: float = 80.0
    crater_keep_target: float = 0.0   # if > 0: no crater centre within this distance of the target
    rough_hurst: float = 0.8
    rough_sigma_1m: float = 0.02      # RMS height difference at 1 m lag (m)
    regional_slope_deg: float = 2.0   # regional slope
    slope_azimuth_deg: float = 30.0   # direction of steepest ascent, from east, counter-clockwise


def _grid_coords(x0, y0, cell, n):
    return x0 + (np.arange(n) + 0.5) * cell


def _base_surface(rng, p, progress=None):
    """Fine and coarse grids of a lunar family (p: fine_cell, fine_half, coarse_cell, coarse_half, rough_hurst,
    rough_sigma_1m, regional_slope_deg, slope_azimuth_deg): fBm roughness (the coarse band on the coarse grid,
    the detail band on the fine grid: fine = interpolated coarse + detail) plus the regional slope.
    Returns (nf, fx0, fxs, zf, ncs, cx0, zc)."""
    nf = int(round(2 * p.fine_half / p.fine_cell))
    fx0 = -0.5 * nf * p.fine_cell
    ncs = int(round(2 * p.coarse_half / p.coarse_cell))
    cx0 = -0.5 * ncs * p.coarse_cell
    kc = 0.5 / p.coarse_cell
    msd = (fbm_structure((ncs, ncs), p.coarse_cell, p.rough_hurst, 1.0, k_max=kc)
           + fbm_structure((nf, nf), p.fine_cell, p.rough_hurst, 1.0, k_min=kc))
    s0 = p.rough_sigma_1m ** 2 / msd if msd > 0 else 0.0
    zc = fbm(rng, (ncs, ncs), p.coarse_cell, p.rough_hurst, s0, k_max=kc)
    zd = fbm(rng, (nf, nf), p.fine_cell, p.rough_hurst, s0, k_min=kc)
    if progress:
        progress("roughness")
    coarse_base = HeightField(cx0, cx0, p.coarse_cell, zc)
    fxs = _grid_coords(fx0, fx0, p.fine_cell, nf)
    zf = coarse_base.height(fxs[None, :], fxs[:, None]) + zd
    az = math.radians(p.slope_azimuth_deg)
    g = math.tan(math.radians(p.regional_slope_deg))
    cxs = _grid_coords(cx0, cx0, p.coarse_cell, ncs)
    zc += g * (math.cos(az) * cxs[None, :] + math.sin(az) * cxs[:, None])
    zf += g * (math.cos(az) * fxs[None, :] + math.sin(az) * fxs[:, None])
    return nf, fx0, fxs, zf, ncs, cx0, zc


def _terrain_of(zf, zc, fx0, cx0, p):
    """The Terrain of a lunar family's fine and coarse grids (float32)."""
    return Terrain(HeightField(fx0, fx0, p.fine_cell, zf.astype(np.float32)),
                   HeightField(cx0, cx0, p.coarse_cell, zc.astype(np.float32)))


def _stamp_rock_sets(zf, zc, fx0, cx0, p, sets, shapes, stamp):
    """Stamp rock sets on the fine (zf) and coarse (zc) grids, each on the ground before any rock: sets of
    (diameters, positions, fine) — a fine-patch set goes on the fine grid, and its rocks of at least
    rock_d_min_far on the coarse one too; a far-field set on the coarse grid only. shapes(diameters) gives the
    per-rock shape tuples (after x, y) and the [diameter, height] columns of the rock table. Returns the
    table [K, 4] (x, y, diameter, height)."""
    base_f = zf.copy()
    base_c = zc.copy()
    rocks = []
    for dset, xys, fine in sets:
        shp, cols = shapes(dset)
        for r in range(dset.size):
            rk = (xys[r, 0], xys[r, 1]) + tuple(shp[r])
            if fine:
                stamp(zf, base_f, fx0, fx0, p.fine_cell, rk)
                if dset[r] >= p.rock_d_min_far:
                    stamp(zc, base_c, cx0, cx0, p.coarse_cell, rk)
            else:
                stamp(zc, base_c, cx0, cx0, p.coarse_cell, rk)
        rocks.append(np.column_stack([xys, cols]))
    return np.concatenate(rocks) if rocks else np.zeros((0, 4))


def make_lunar_terrain(rng, p: LunarTerrainParams, progress=None):
    """Build the lunar truth terrain. Returns (Terrain, rocks [K,4] (x, y,
    diameter, height), craters [M,5] (x, y, diameter, depth, rim height))."""
    nf, fx0, fxs, zf, ncs, cx0, zc = _base_surface(rng, p, progress)
    # craters over the coarse domain (+ margin for large ejecta blankets)
    half_c = p.coarse_half + 1.5 * p.crater_d_max
    area = (2 * half_c) ** 2
    diam = np.sort(sample_craters(rng, area, p.crater_d_min, p.crater_d_max, p.crater_scale))[::-1]
    n = diam.size
    xy = rng.uniform(-half_c, half_c, (n, 2))
    dd = crater_depth_ratio(rng, diam)
    depth = dd * diam
    rim = 0.036 * diam * (dd / 0.2)               # shallower (older) craters: lower rims
    if p.crater_keep_target > 0:
        keep = np.hypot(xy[:, 0], xy[:, 1]) > p.crater_keep_target + 0.5 * diam
        diam, xy, depth, rim = diam[keep], xy[keep], depth[keep], rim[keep]
    for m in range(diam.size):
        D = diam[m]
        if D >= 3 * p.coarse_cell:
            _stamp_crater(zc, cx0, cx0, p.coarse_cell, xy[m, 0], xy[m, 1], D, depth[m], rim[m])
        if abs(xy[m, 0]) < p.fine_half + 1.5 * D and abs(xy[m, 1]) < p.fine_half + 1.5 * D:
            _stamp_crater(zf, fx0, fx0, p.fine_cell, xy[m, 0], xy[m, 1], D, depth[m], rim[m])
    craters = np.column_stack([xy, diam, depth, rim]) if diam.size else np.zeros((0, 5))
    if progress:
        progress("craters")
    # rocks: all sizes over the fine patch, big ones over the far field
    ext = p.fine_half + 1.0
    d_f = sample_rocks(rng, (2 * ext) ** 2, p.rock_k, p.rock_d_min)
    xy_f = rng.uniform(-ext, ext, (d_f.size, 2))
    d_c = sample_rocks(rng, (2 * p.coarse_half) ** 2, p.rock_k, p.rock_d_min_far)
    xy_c = rng.uniform(-p.coarse_half, p.coarse_half, (d_c.size, 2))
    outside = (np.abs(xy_c[:, 0]) > ext) | (np.abs(xy_c[:, 1]) > ext)
    d_c, xy_c = d_c[outside], xy_c[outside]

    def rock_default(dset):
        a, b, th, h, pe = random_rock_shapes(rng, dset)
        return [(a[r], b[r], th[r], h[r], pe[r]) for r in range(dset.size)], np.column_stack([dset, h])

    rocks = _stamp_rock_sets(zf, zc, fx0, cx0, p, ((d_f, xy_f, True), (d_c, xy_c, False)), rock_default,
                             _stamp_rock)
    if progress:
        progress("rocks")
    return _terrain_of(zf, zc, fx0, cx0, p), rocks, craters


# ============================================================ lunar family B
# A second lunar terrain family, built from other published models than the default (docs/scenarios.md,
# "Lunar family B"): power-law block sizes (Cintala and McBride 1995, Surveyor-site block counts) in place of
# the Golombek-Rapp exponential; partly buried ellipsoidal boulders (vertical walls where more than half is
# exposed) in place of superellipsoid caps on the ground; craters from the Trask (1966) equilibrium density,
# N(>D) = 10^-1.1 D^-2 per m^2, in place of the VIPER production function, with flat-floored conical profiles
# (fresh d/D 0.2 and rim height 0.04 D after Pike 1977, degraded to d/D 0.08) and an exponential ejecta
# fall-off in place of the parabolic bowl and (R/r)^3 ejecta.
@dataclass
class LunarBTerrainParams:
    fine_cell: float = 0.035
    fine_half: float = 43.82
    coarse_cell: float = 0.35
    coarse_half: float = 200.0
    block_a: float = 0.008            # N(>D) = block_a D^-block_b per m^2 (D in m)
    block_b: float = 2.5
    rock_d_min: float = 0.1
    rock_d_max: float = 8.0
    rock_d_min_far: float = 1.0
    burial_min: float = 0.15          # buried fraction of the boulder's vertical extent, uniform
    burial_max: float = 0.65
    flatness_min: float = 0.55        # vertical / horizontal semi-axis of the boulder, uniform
    flatness_max: float = 1.0
    crater_log_a: float = -1.1        # Trask equilibrium: log10 N(>D) = crater_log_a - 2 log10 D (per m^2)
    crater_d_min: float = 0.5
    crater_d_max: float = 60.0
    crater_floor_frac: float = 0.3    # floor diameter / D
    rough_hurst: float = 0.65
    rough_sigma_1m: float = 0.025
    regional_slope_deg: float = 3.0
    slope_azimuth_deg: float = 120.0


def block_cum_density(d, a, b):
    """Power-law block density N(>D) = a D^-b per m^2."""
    return a * np.asarray(d, dtype=float) ** (-b)


def sample_power_law(rng, area_m2, n_at_1, b, d_min, d_max):
    """Sizes D in [d_min, d_max] from N(>D) = n_at_1 D^-b per m^2 (Poisson count, inverse CDF)."""
    n_mean = (n_at_1 * d_min ** (-b) - n_at_1 * d_max ** (-b)) * area_m2
    n = rng.poisson(n_mean)
    u = rng.random(n)
    lo, hi = d_min ** (-b), d_max ** (-b)
    return (lo - u * (lo - hi)) ** (-1.0 / b)


def crater_profile_b(r, diam, depth, rim, floor_frac):
    """Flat-floored conical crater: floor at rim - depth out to floor_frac R, straight wall up to the rim
    crest at R; outside, ejecta rim exp(-(r - R) / (R / 3)), cut at 3 R."""
    R = 0.5 * diam
    rr = np.asarray(r, dtype=float) / R
    wall = np.clip((rr - floor_frac) / (1.0 - floor_frac), 0.0, 1.0)
    inside = rim - depth * (1.0 - wall)
    ej = rim * np.exp(-3.0 * (rr - 1.0))
    return np.where(rr <= 1.0, inside, np.where(rr < 3.0, ej, 0.0))


def crater_depth_ratio_b(rng, diam):
    """Depth/diameter uniform between degraded (0.08) and fresh (0.20), independent of size."""
    return rng.uniform(0.08, 0.20, diam.size)


def buried_boulder(xl, yl, a, b, c, exposed):
    """Top surface of an ellipsoid (semi-axes a, b horizontal, c vertical) whose centre lies c - exposed
    below the ground: z = c sqrt(1 - rho^2) - (c - exposed) where positive; where more than half is
    exposed the widest section shows as a vertical wall of height exposed - c."""
    rho2 = (xl / a) ** 2 + (yl / b) ** 2
    z = c * np.sqrt(np.maximum(1.0 - rho2, 0.0)) - (c - exposed)
    return np.where((rho2 < 1.0) & (z > 0), z, 0.0)


def random_boulders(rng, diam, p: LunarBTerrainParams):
    """Per boulder (diam = horizontal area-equivalent diameter of the whole body): semi-axes with aspect
    0.5-1, orientation, vertical semi-axis flatness x mean horizontal one, buried fraction of the height."""
    n = diam.size
    asp = rng.uniform(0.5, 1.0, n)
    a = 0.5 * diam / np.sqrt(asp)
    b = 0.5 * diam * np.sqrt(asp)
    theta = rng.uniform(0, np.pi, n)
    c = 0.5 * diam * rng.uniform(p.flatness_min, p.flatness_max, n)
    burial = rng.uniform(p.burial_min, p.burial_max, n)
    exposed = 2.0 * c * (1.0 - burial)
    return a, b, theta, c, exposed


def exposed_diameter(a, b, c, exposed):
    """Area-equivalent diameter of a boulder's exposed outline (the widest section when more than half shows)."""
    f = np.where(exposed >= c, 1.0, np.sqrt(np.maximum(1.0 - ((c - exposed) / c) ** 2, 0.0)))
    return 2.0 * np.sqrt(a * b) * f


def _stamp_boulder(z, base, x0, y0, cell, bk):
    cx, cy, a, b, theta, c, exposed = bk
    _stamp_cap(z, base, x0, y0, cell, cx, cy, theta, max(a, b),
               lambda xl, yl: buried_boulder(xl, yl, a, b, c, exposed))


def _stamp_crater_b(hf_z, x0, y0, cell, cx, cy, diam, depth, rim, floor_frac):
    _stamp_crater(hf_z, x0, y0, cell, cx, cy, diam, depth, rim,
                  profile=lambda r, d, dp, rm: crater_profile_b(r, d, dp, rm, floor_frac))


def make_lunar_b_terrain(rng, p: LunarBTerrainParams, progress=None):
    """Lunar family B truth terrain. Returns (Terrain, rocks [K, 4] (x, y, exposed area-equivalent diameter,
    exposed height), craters [M, 5] (x, y, diameter, depth, rim height))."""
    nf, fx0, fxs, zf, ncs, cx0, zc = _base_surface(rng, p, progress)
    half_c = p.coarse_half + 1.5 * p.crater_d_max
    diam = np.sort(sample_power_law(rng, (2 * half_c) ** 2, 10.0 ** p.crater_log_a, 2.0, p.crater_d_min,
                                    p.crater_d_max))[::-1]
    xy = rng.uniform(-half_c, half_c, (diam.size, 2))
    dd = crater_depth_ratio_b(rng, diam)
    depth = dd * diam
    rim = 0.04 * diam * (dd / 0.2)
    for m in range(diam.size):
        D = diam[m]
        if D >= 3 * p.coarse_cell:
            _stamp_crater_b(zc, cx0, cx0, p.coarse_cell, xy[m, 0], xy[m, 1], D, depth[m], rim[m], p.crater_floor_frac)
        if abs(xy[m, 0]) < p.fine_half + 1.5 * D and abs(xy[m, 1]) < p.fine_half + 1.5 * D:
            _stamp_crater_b(zf, fx0, fx0, p.fine_cell, xy[m, 0], xy[m, 1], D, depth[m], rim[m], p.crater_floor_frac)
    craters = np.column_stack([xy, diam, depth, rim]) if diam.size else np.zeros((0, 5))
    if progress:
        progress("craters")
    ext = p.fine_half + 1.0
    d_f = sample_power_law(rng, (2 * ext) ** 2, p.block_a, p.block_b, p.rock_d_min, p.rock_d_max)
    xy_f = rng.uniform(-ext, ext, (d_f.size, 2))
    d_c = sample_power_law(rng, (2 * p.coarse_half) ** 2, p.block_a, p.block_b, p.rock_d_min_far, p.rock_d_max)
    xy_c = rng.uniform(-p.coarse_half, p.coarse_half, (d_c.size, 2))
    outside = (np.abs(xy_c[:, 0]) > ext) | (np.abs(xy_c[:, 1]) > ext)
    d_c, xy_c = d_c[outside], xy_c[outside]

    def boulder(dset):
        a, b, th, c, ex = random_boulders(rng, dset, p)
        return ([(a[r], b[r], th[r], c[r], ex[r]) for r in range(dset.size)],
                np.column_stack([exposed_diameter(a, b, c, ex), ex]))

    rocks = _stamp_rock_sets(zf, zc, fx0, cx0, p, ((d_f, xy_f, True), (d_c, xy_c, False)), boulder,
                             _stamp_boulder)
    if progress:
        progress("rocks")
    return _terrain_of(zf, zc, fx0, cx0, p), rocks, craters


# ==================================================================== gantry
@dataclass
class GantryTerrainParams:
    cell: float = 0.015               # truth sample spacing (DEM cell / 2)
    half: float = 12.0                # 24 m x 24 m flat floor
    rough_sigma_1m: float = 0.003
    rough_hurst: float = 0.8


# Calibrated objects (landing-site frame, metres).  Rocks: x, y, width
# (area-equivalent diameter), height, aspect b/a, orientation (deg), exponent.
GANTRY_ROCKS = [
    (-5.5, 5.0, 0.60, 0.36, 1.0, 0.0, 4.0),
    (-3.5, 5.0, 0.60, 0.36, 1.0, 0.0, 2.0),
    (-1.5, 5.0, 0.60, 0.36, 0.7, 30.0, 3.0),
    (0.5, 5.0, 0.60, 0.36, 0.8, 60.0, 6.0),
    (2.5, 5.0, 0.60, 0.35, 1.0, 0.0, 4.0),
    (4.5, 5.0, 0.60, 0.60, 0.9, 10.0, 3.0),
    (-5.5, 2.0, 0.20, 0.10, 1.0, 0.0, 2.0),
    (-3.5, 2.0, 0.30, 0.15, 0.8, 45.0, 2.5),
    (-1.5, 2.0, 0.40, 0.20, 1.0, 0.0, 2.0),
    (0.5, 2.0, 0.50, 0.24, 0.7, 120.0, 3.0),
    (2.5, 2.0, 0.50, 0.40, 1.0, 0.0, 5.0),
    (4.5, 2.0, 0.80, 0.45, 0.6, 80.0, 2.5),
]
# Craters: x, y, diameter, depth (rim to floor), rim height.
GANTRY_CRATERS = [
    (-4.5, -1.2, 2.0, 0.52, 0.07),
    (-0.5, -1.2, 1.2, 0.20, 0.04),
    (3.8, -1.2, 3.0, 0.45, 0.10),
]
# Ramps (planar, rising along +x): x_start, y_min, y_max, angle (deg), run (m),
# plateau length (m); a 45 degree back slope returns to the floor and the two
# sides (at y_min, y_max) are 45 degree walls.
GANTRY_RAMPS = [
    (-6.5, -6.5, -3.5, 15.0, 4.0, 1.0),
    (1.0, -6.5, -3.5, 8.0, 4.0, 0.8),
]


def ramp_height(x, y, x_start, y_min, y_max, ang, run, plateau):
    g = math.tan(math.radians(ang))
    top = g * run
    u = np.asarray(x, float) - x_start
    h = np.where(u < 0, 0.0, np.where(u < run, g * u, np.where(u < run + plateau, top,
                 np.maximum(top - (u - run - plateau), 0.0))))
    # 45 degree side walls inside [y_min, y_max]
    yy = np.asarray(y, float)
    side = np.maximum(np.minimum(yy - y_min, y_max - yy), 0.0)
    return np.minimum(h, side)


def make_gantry_terrain(rng, p: GantryTerrainParams):
    n = int(round(2 * p.half / p.cell))
    x0 = -0.5 * n * p.cell
    s0 = 0.0
    if p.rough_sigma_1m > 0:
        s0 = p.rough_sigma_1m ** 2 / fbm_structure((n, n), p.cell, p.rough_hurst, 1.0)
    z = fbm(rng, (n, n), p.cell, p.rough_hurst, s0) if s0 > 0 else np.zeros((n, n))
    xs = _grid_coords(x0, x0, p.cell, n)
    for rp in GANTRY_RAMPS:
        z += ramp_height(xs[None, :], xs[:, None], *rp)
    for c in GANTRY_CRATERS:
        _stamp_crater(z, x0, x0, p.cell, *c)
    base = z.copy()
    rocks = []
    for (x, y, w, h, asp, th, pe) in GANTRY_ROCKS:
        a = 0.5 * w / math.sqrt(asp)
        b = 0.5 * w * math.sqrt(asp)
        _stamp_rock(z, base, x0, x0, p.cell, (x, y, a, b, math.radians(th), h, pe))
        rocks.append((x, y, w, h))
    terr = Terrain(HeightField(x0, x0, p.cell, z.astype(np.float32)))
    return terr, np.array(rocks, float), np.array(GANTRY_CRATERS, float)


def params_dict(p) -> dict:
    return asdict(p)
