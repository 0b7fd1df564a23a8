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


def plot_opcurve(curve: dict, bound: dict | None, out_dir, title: str = "") -> str:
    """The flight's operating curve (safe identified against FN over elevation tolerances, the flight's
    HAA replayed on the run's finished map, sil/opcurve.py) beside the resolution bound's curve (the
    band-limited truth, sil/score/bound.py), the flight's operating point and the bound's best point
    marked, the FN requirement as a vertical line. FN on a symmetric-log axis (0 is a value)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 6))
    fn_max = float(curve.get("fn_max_pct", 0.01))
    pts = curve["points"]
    ax.plot([p["false_negative_pct"] for p in pts], [p["safe_identified_pct"] for p in pts], "o-", ms=3,
            color="tab:blue", label="flight map, elevation tolerance swept")
    for p in pts:
        if abs(round(p["h_tol_m"] / 0.05) * 0.05 - p["h_tol_m"]) < 1e-9:
            ax.annotate(f"{p['h_tol_m']:.2f}", (p["false_negative_pct"], p["safe_identified_pct"]), fontsize=7,
                        color="tab:blue", xytext=(3, -9), textcoords="offset points")
    f = curve["flight"]
    ax.plot([f["false_negative_pct"]], [f["safe_identified_pct"]], "*", ms=16, color="tab:red", mec="k",
            label=f"flight operating point (h_tol {f['h_tol_m']:.3f} m): {f['safe_identified_pct']:.1f} % safe, "
                  f"FN {f['false_negative_pct']:.4f} %")
    b = curve.get("best_at_fn_max")
    if b:
        ax.plot([b["false_negative_pct"]], [b["safe_identified_pct"]], "D", ms=7, mfc="none", mec="tab:blue",
                label=f"flight map's best at FN <= {fn_max:g} % (h_tol {b['h_tol_m']:.2f} m): "
                      f"{b['safe_identified_pct']:.1f} %")
    if bound and bound.get("curve"):
        bp = bound["curve"]
        ax.plot([p["false_negative_pct"] for p in bp], [p["safe_identified_pct"] for p in bp], "s--", ms=3,
                color="tab:green", label=f"resolution bound (truth band-limited at 1/{bound['pixel_m']:.3f} m, "
                                         f"margin {bound['best']['margin_m']:.1f} m)")
        bb = bound["best"]
        ax.plot([bb["false_negative_pct"]], [bb["safe_identified_pct"]], "P", ms=11, color="tab:green", mec="k",
                label=f"bound's best at FN <= {fn_max:g} % (h_tol {bb['h_tol_m']:.2f} m): "
                      f"{bb['safe_identified_pct']:.1f} %")
    ax.axvline(fn_max, color="0.3", ls=":", lw=1)
    ax.text(fn_max, 2, f" FN {fn_max:g} %", fontsize=8, color="0.3")
    ax.set_xscale("symlog", linthresh=1e-3, linscale=0.5)
    ax.set_xlim(left=0)
    ax.set_ylim(0, 100)
    ax.set_xlabel("false negatives (% of scored nodes)")
    ax.set_ylabel("safe identified (% of truth-safe nodes)")
    ax.set_title(title or "operating curve of the flight map beside the resolution bound")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=7.5)
    fig.tight_layout()
    p = Path(out_dir) / "operating_curve.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return str(p)
