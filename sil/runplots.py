"""Figures of a SIL run, after the paper's figures 4 and 5: the SR DEM, the
confidence map, and the classification map with the hazard-free zones and
the chosen landing sites (beside the truth)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .plots import CLASS_COLOURS, class_rgb, extent_grid, hillshade, pyplot
from .sim import hazards as tr


def _safe_rgb(sm, truth=None):
    rgb = np.zeros(sm.shape + (3,))
    rgb[sm == tr.SAFE_YES] = (0.2, 0.75, 0.3)
    rgb[sm == tr.SAFE_NO] = (0.85, 0.2, 0.2)
    rgb[sm == tr.SAFE_UNSCORED] = (0.55, 0.55, 0.55)
    if truth is not None:
        fp = (truth == tr.SAFE_YES) & (sm == tr.SAFE_NO)
        rgb[fp] = (0.55, 0.1, 0.1)  # safe ground lost (false positives), darker than true hazards
        fn = (truth == tr.SAFE_NO) & (sm == tr.SAFE_YES)
        rgb[fn] = (1.0, 0.0, 1.0)  # false negatives stand out
    return rgb


def plot_run(sc, maps: dict, sites: list, out_dir, truth_safe=None) -> list:
    """truth_safe: the truth safe-centre map the run was scored against (the map frame, sil/score/metrics.py
    score); default the scenario's own (the landing-site frame)."""
    plt = pyplot()
    from matplotlib.patches import Circle, Patch
    out = Path(out_dir)
    g = sc.grid
    ext = extent_grid(g)
    paths = []

    dem = np.asarray(maps["dem"], float)
    fig, ax = plt.subplots(1, 2, figsize=(13, 6))
    z = np.where(np.isfinite(dem), dem, np.nanmin(dem) if np.isfinite(dem).any() else 0.0)
    ax[0].imshow(hillshade(z, g.cell), cmap="gray", origin="lower", extent=ext)
    im = ax[0].imshow(np.ma.masked_invalid(dem), cmap="terrain", origin="lower", extent=ext, alpha=0.45)
    fig.colorbar(im, ax=ax[0], shrink=0.8, label="elevation (m)")
    ax[0].set_title("super-resolution DEM (after the inverse filter)")
    conf = np.asarray(maps["confidence"], float)
    im = ax[1].imshow(conf, cmap="viridis", origin="lower", extent=ext)
    fig.colorbar(im, ax=ax[1], shrink=0.8, label="accepted hits")
    ax[1].set_title("confidence map")
    for a in ax:
        a.set_xlabel("x east (m)")
        a.set_ylabel("y north (m)")
    fig.tight_layout()
    p = out / "dem_confidence.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(str(p))

    fig, ax = plt.subplots(1, 3, figsize=(19, 6.5))
    ax[0].imshow(class_rgb(maps["class"]), origin="lower", extent=ext, interpolation="nearest")
    ax[0].legend(handles=[Patch(color=c, label=l) for _, c, l in CLASS_COLOURS], loc="lower right", fontsize=8)
    ax[0].set_title("classification map (flight)")
    ts = sc.truth_safe if truth_safe is None else truth_safe
    frame = "landing-site frame" if truth_safe is None else "map frame, as scored"
    ax[1].imshow(_safe_rgb(maps["safe"], ts), origin="lower", extent=ext, interpolation="nearest")
    ax[1].set_title("hazard-free zones (flight) and landing sites")
    ax[2].imshow(_safe_rgb(ts), origin="lower", extent=ext, interpolation="nearest")
    ax[2].set_title(f"truth safe-centre map ({frame})")
    r = float(sc.haa["radius"])
    for k, s in enumerate(sites):
        for a in (ax[1], ax[2]):
            a.add_patch(Circle((s["x"], s["y"]), r, fill=False, ec="white" if k else "yellow", lw=2))
            a.text(s["x"], s["y"], str(k + 1), color="black", ha="center", va="center", fontsize=9,
                   fontweight="bold")
    ax[1].legend(handles=[Patch(color=(0.2, 0.75, 0.3), label="safe"), Patch(color=(0.85, 0.2, 0.2), label="hazard"),
                          Patch(color=(0.55, 0.1, 0.1), label="safe ground lost (FP)"),
                          Patch(color=(1.0, 0.0, 1.0), label="false negative"),
                          Patch(color=(0.55, 0.55, 0.55), label="not evaluated")], loc="lower right", fontsize=8)
    for a in ax:
        a.set_xlabel("x east (m)")
    ax[0].set_ylabel("y north (m)")
    fig.tight_layout()
    p = out / "classification_sites.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(str(p))
    return paths
