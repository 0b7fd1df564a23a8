"""Write PNG figures of a scenario file (terrain, frames, trajectory, truth maps)."""
from __future__ import annotations

import os

import numpy as np

from .sim import geometry as geo
from .sim import hazards as tr
from .sim.grid import Grid
from .sim.scenario import load
from .score.metrics import pose_error


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def hillshade(z, cell, az_deg=315.0, alt_deg=35.0):
    gy, gx = np.gradient(np.asarray(z, float), cell)
    slope = np.arctan(np.hypot(gx, gy))
    aspect = np.arctan2(-gx, gy)
    az, alt = np.radians(az_deg), np.radians(alt_deg)
    hs = np.sin(alt) * np.cos(slope) + np.cos(alt) * np.sin(slope) * np.cos(az - aspect)
    return np.clip(hs, 0, 1)


CLASS_COLOURS = [  # (bit, colour, label) in drawing priority (last wins)
    (tr.CLASS_SLOPE, (0.95, 0.75, 0.2), "slope"),
    (tr.CLASS_HOLE, (0.2, 0.4, 0.95), "hole"),
    (tr.CLASS_ROCK, (0.9, 0.1, 0.1), "rock"),
    (tr.CLASS_LOWCONF, (0.6, 0.2, 0.8), "low conf."),
    (tr.CLASS_OUTSIDE, (0.55, 0.55, 0.55), "outside"),
]


def class_rgb(cls):
    img = np.ones(cls.shape + (3,)) * 0.92
    for bit, col, _ in CLASS_COLOURS:
        img[(cls & bit) != 0] = col
    return img


def extent_grid(g: Grid):
    return [g.x0, g.x0 + g.cols * g.cell, g.y0, g.y0 + g.rows * g.cell]


def extent_hf(m):
    return [m["x0"], m["x0"] + m["cols"] * m["cell"], m["y0"], m["y0"] + m["rows"] * m["cell"]]


def plot_terrain(sc, path):
    plt = pyplot()
    m = sc.terrain_meta
    z = np.asarray(sc.terrain, float)
    step = max(1, z.shape[0] // 1500)
    zs = z[::step, ::step]
    g = sc.grid
    fig, ax = plt.subplots(1, 2, figsize=(13, 6))
    ext = extent_hf(m)
    ax[0].imshow(hillshade(zs, m["cell"] * step), cmap="gray", origin="lower", extent=ext)
    im = ax[0].imshow(zs, cmap="terrain", origin="lower", extent=ext, alpha=0.45)
    fig.colorbar(im, ax=ax[0], label="height (m)", shrink=0.8)
    x0, x1, y0, y1 = extent_grid(g)
    ax[0].plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "k--", lw=1, label="DEM grid")
    ax[0].plot(0, 0, "r+", ms=12, label="target")
    ax[0].set_title(f"{sc.kind} truth terrain ({m['cell'] * 100:.1f} cm samples), "
                    f"{len(sc.rocks)} rocks, {len(sc.craters)} craters")
    ax[0].set_xlabel("x east (m)")
    ax[0].set_ylabel("y north (m)")
    ax[0].legend(loc="lower right", fontsize=8)
    dem = np.asarray(sc.truth_dem, float)
    ax[1].imshow(hillshade(dem, g.cell), cmap="gray", origin="lower", extent=extent_grid(g))
    im = ax[1].imshow(dem, cmap="terrain", origin="lower", extent=extent_grid(g), alpha=0.45)
    fig.colorbar(im, ax=ax[1], label="height (m)", shrink=0.8)
    ax[1].set_title(f"truth DEM {g.rows}x{g.cols} @ {g.cell * 100:.0f} cm")
    ax[1].set_xlabel("x east (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_frames(sc, path):
    plt = pyplot()
    n = sc.n_frames
    ks = sorted(set([0, n // 2, n - 1]))
    fig, ax = plt.subplots(2, len(ks), figsize=(4.6 * len(ks), 8.5), squeeze=False)
    for c, k in enumerate(ks):
        r = np.where(sc.range[k] > 0, sc.range[k], np.nan)
        lo, hi = (np.nanpercentile(r, [1, 99]) if np.isfinite(r).any() else (0, 1))
        im = ax[0, c].imshow(r, cmap="viridis", origin="lower", vmin=lo, vmax=hi)
        fig.colorbar(im, ax=ax[0, c], shrink=0.8, label="range (m)")
        alt = sc.truth_pos[k, 2]
        ax[0, c].set_title(f"frame {k}, t={sc.t[k]:.2f} s, alt {alt:.0f} m")
        ax[0, c].set_xlabel("u (column)")
        ax[0, c].set_ylabel("v (row)")
        fl = sc.flags[k]
        rgb = np.ones(fl.shape + (3,))
        rgb[(fl & 2) != 0] = (0.2, 0.4, 1.0)
        rgb[(fl & 1) != 0] = (0.0, 0.0, 0.0)
        ax[1, c].imshow(rgb, origin="lower", interpolation="nearest")
        nd = int(((fl & 1) != 0).sum())
        nr = int(((fl & 3) == 2).sum())
        ax[1, c].set_title(f"flags: dead {nd} (black), no return {nr} (blue)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_trajectory(sc, path):
    plt = pyplot()
    t = sc.t
    p = sc.truth_pos
    fig, ax = plt.subplots(2, 2, figsize=(12, 8.5))
    slant = np.linalg.norm(p, axis=1)
    ax[0, 0].plot(t, p[:, 2], label="altitude")
    ax[0, 0].plot(t, slant, label="slant range to target")
    ax[0, 0].set_xlabel("t (s)")
    ax[0, 0].set_ylabel("m")
    ax[0, 0].legend()
    ax[0, 0].set_title(f"{sc.kind}: {sc.n_frames} frames")
    ax[0, 1].plot(p[:, 0], p[:, 1], ".-", ms=2)
    ax[0, 1].plot(0, 0, "r+", ms=12)
    ax[0, 1].set_aspect("equal", "datalim")
    ax[0, 1].set_xlabel("x east (m)")
    ax[0, 1].set_ylabel("y north (m)")
    ax[0, 1].set_title("ground track (truth)")
    # boresight ground intercept offset from target, and pointing angle
    R = geo.quat_to_rot(sc.truth_quat)
    bz = R[:, :, 2]
    s_hit = -p[:, 2] / bz[:, 2]
    gp = p + s_hit[:, None] * bz
    ax[1, 0].plot(t, gp[:, 0], label="boresight x on z=0")
    ax[1, 0].plot(t, gp[:, 1], label="boresight y on z=0")
    ax[1, 0].set_xlabel("t (s)")
    ax[1, 0].set_ylabel("m")
    ax[1, 0].legend()
    ax[1, 0].set_title("attitude variation: boresight ground point")
    dp, da = pose_error(sc.prior_pos, sc.prior_quat, sc.truth_pos, sc.truth_quat)
    ax[1, 1].plot(t, dp, label="|prior - truth| position (m)")
    ax2 = ax[1, 1].twinx()
    ax2.plot(t, da, "C1", label="attitude error (deg)")
    ax[1, 1].set_xlabel("t (s)")
    ax[1, 1].set_ylabel("m")
    ax2.set_ylabel("deg")
    ax[1, 1].set_title("navigation prior error")
    ax[1, 1].legend(loc="upper left")
    ax2.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_truth(sc, path):
    plt = pyplot()
    from matplotlib.patches import Patch
    g = sc.grid
    fig, ax = plt.subplots(1, 2, figsize=(13, 6))
    ax[0].imshow(class_rgb(sc.truth_class), origin="lower", extent=extent_grid(g), interpolation="nearest")
    ax[0].legend(handles=[Patch(color=c, label=l) for _, c, l in CLASS_COLOURS], loc="lower right", fontsize=8)
    ax[0].set_title("truth classification map")
    ax[0].set_xlabel("x east (m)")
    ax[0].set_ylabel("y north (m)")
    sm = sc.truth_safe
    rgb = np.zeros(sm.shape + (3,))
    rgb[sm == 1] = (0.2, 0.75, 0.3)
    rgb[sm == 0] = (0.85, 0.2, 0.2)
    rgb[sm == 255] = (0.55, 0.55, 0.55)
    ax[1].imshow(rgb, origin="lower", extent=extent_grid(g), interpolation="nearest")
    sc_n = int((sm != 255).sum())
    ax[1].set_title(f"truth safe-centre map: {100.0 * (sm == 1).sum() / max(sc_n, 1):.1f}% of scored nodes safe "
                    f"(r={sc.haa['radius']} m)")
    ax[1].legend(handles=[Patch(color=(0.2, 0.75, 0.3), label="safe"), Patch(color=(0.85, 0.2, 0.2), label="unsafe"),
                          Patch(color=(0.55, 0.55, 0.55), label="not scored")], loc="lower right", fontsize=8)
    ax[1].set_xlabel("x east (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_all(sc, out_dir, prefix=None):
    os.makedirs(out_dir, exist_ok=True)
    prefix = prefix or sc.kind
    paths = []
    for name, fn in (("terrain", plot_terrain), ("frame", plot_frames),
                     ("trajectory", plot_trajectory), ("truth", plot_truth)):
        p = os.path.join(out_dir, f"{prefix}_{name}.png")
        fn(sc, p)
        paths.append(p)
    return paths


def add_arguments(p):
    """Write PNG figures of a scenario file (terrain, frames, trajectory, truth maps)."""
    p.add_argument("file", help="scenario .npz")
    p.add_argument("--out", default="out/figures", help="output directory")
    p.add_argument("--prefix", default=None, help="file name prefix (default: the scenario kind)")


def main(args) -> int:
    sc = load(args.file)
    for p in plot_all(sc, args.out, args.prefix):
        print(p)
    return 0
