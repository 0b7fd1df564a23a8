"""The truth terrain carried into the map frame (sil/score/truth.py truth_dem_in_map_frame): exact on an
analytic plane under a rotation and translation, and equal to the translated truth DEM when the
anchor transform is a pure translation."""
from __future__ import annotations

import types

import numpy as np

from sil.sim import geometry as geo
from sil.score.truth import truth_dem_in_map_frame
from sil.sim import terrain as ter
from sil.sim import hazards as hz
from sil.sim.grid import Grid


def _scene(z_fn, cell_fine=0.05, half=12.0, grid_n=200, grid_cell=0.1):
    n = int(round(2 * half / cell_fine))
    x0 = -half
    xs = x0 + (np.arange(n) + 0.5) * cell_fine
    z = z_fn(xs[None, :], xs[:, None]).astype(np.float32)
    hf = ter.HeightField(x0, x0, cell_fine, z)
    grid = Grid.centred(grid_n, grid_n, grid_cell)
    model = types.SimpleNamespace(fine=hf)
    return types.SimpleNamespace(grid=grid, terrain_model=lambda: model), hf


def test_rotated_plane_is_exact():
    a, b, c = 0.10, -0.05, 2.0
    sc, _ = _scene(lambda x, y: a * x + b * y + c + 0 * x * y)
    e_r = geo.quat_to_rot(geo.quat_from_rotvec(np.radians(0.3) * np.array([0.6, -0.8, 0.0])))
    e_t = np.array([0.7, -0.4, 0.25])
    dem = truth_dem_in_map_frame(sc, e_r, e_t)
    # the plane n . p = c with n = (-a, -b, 1) maps to (R n) . (p - t) = c
    n = e_r @ np.array([-a, -b, 1.0])
    g = sc.grid
    xs = g.x0 + (np.arange(g.cols) + 0.5) * g.cell
    ys = g.y0 + (np.arange(g.rows) + 0.5) * g.cell
    xm, ym = np.meshgrid(xs, ys)
    want = e_t[2] + (c - n[0] * (xm - e_t[0]) - n[1] * (ym - e_t[1])) / n[2]
    ok = np.isfinite(dem)
    assert ok.mean() > 0.95
    assert np.max(np.abs(dem[ok] - want[ok])) < 2e-4


def test_pure_translation_matches_the_shifted_truth_dem():
    sc, hf = _scene(lambda x, y: 0.3 * np.sin(1.7 * x) * np.cos(1.1 * y) + 0.02 * x)
    e_t = np.array([0.37, -0.21, 0.05])
    dem = truth_dem_in_map_frame(sc, np.eye(3), e_t)
    g = sc.grid
    shifted = Grid(g.x0 - e_t[0], g.y0 - e_t[1], g.cell, g.rows, g.cols)
    ref = hz.truth_dem(hf, shifted) + e_t[2]
    ok = np.isfinite(dem) & np.isfinite(ref)
    assert ok.mean() > 0.95
    # bilinear sub-samples against the area mean: equal to the curvature of the surface
    assert np.sqrt(np.mean((dem[ok] - ref[ok]) ** 2)) < 2e-3
