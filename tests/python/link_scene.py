"""Small analytic scene for the link end-to-end tests: flat ground z = 0 with one box rock,
a 32x32 flash lidar looking straight down from 30 m, DEM 128x128 at 0.1 m."""
import numpy as np

FPA = 32
F_PX = 80.0
ALT = 30.0
ROCK = (1.5, 2.5, 0.5, 1.5, 0.5)  # x0, x1, y0, y1, height (m)
Q_NADIR = (0.0, 1.0, 0.0, 0.0)    # 180 deg about x: sensor +z straight down

CONFIG = {
    "sensor": dict(cols=FPA, rows=FPA, f=F_PX, cx=(FPA - 1) / 2.0, cy=(FPA - 1) / 2.0, range_min=1.0,
                   range_max=100.0, beam_sigma_px=0.4),
    "grid": dict(x0=-6.4, y0=-6.4, cell=0.1, rows=128, cols=128),
    "reg": dict(enable=0),
}

HAA = dict(radius_m=1.0, h_tol_m=0.2, vehicle_pos=(0.0, 0.0, ALT), vehicle_att=Q_NADIR, divert_max_m=6.0, n_sites=3)


def render(tx, ty):
    """Ranges (FPA x FPA, m) from the sensor at (tx, ty, ALT), nadir."""
    v, u = np.mgrid[0:FPA, 0:FPA].astype(np.float64)
    c = (FPA - 1) / 2.0
    d = np.stack([(u - c) / F_PX, (v - c) / F_PX, np.ones_like(u)], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    dl = np.stack([d[..., 0], -d[..., 1], -d[..., 2]], axis=-1)  # R(180 deg about x) d
    x0, x1, y0, y1, h = ROCK
    r_ground = ALT / -dl[..., 2]
    r_top = (ALT - h) / -dl[..., 2]
    px = tx + r_top * dl[..., 0]
    py = ty + r_top * dl[..., 1]
    on_top = (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
    return np.where(on_top, r_top, r_ground)


def frames(n=6):
    out = []
    for k in range(n):
        tx, ty = 0.013 * k, 0.029 * k
        out.append(dict(number=k + 1, time_s=0.1 * (k + 1), ranges=render(tx, ty),
                        prior=dict(t=(tx, ty, ALT), q=Q_NADIR)))
    return out


def run(client, n=6):
    client.configure(CONFIG)
    poses = [client.push_frame(f["number"], f["time_s"], f["ranges"], f["prior"]) for f in frames(n)]
    client.finish_dem()
    sites = client.run_haa(HAA)
    maps = {m: client.download_map(m) for m in ("dem", "confidence", "class", "safe")}
    return poses, sites, maps
