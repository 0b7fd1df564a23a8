"""Super-resolution on the default lunar scenario with truth poses (issue 4):
the multi-frame DEM against a single frame on the same grid, the inverse
filter on rocks and on flat ground. Truth: the simulator's truth DEM."""
from __future__ import annotations

import numpy as np
import pytest

from sil.score import demeval as de
from sil.flight.config import flight_config
from sil.flight.inproc import InprocFlight
from sil.run import push_frames

FLAT_BOUND_M = 0.20  # stated bound: 99.9th percentile of |DEM - truth| on flat, rock-free ground


@pytest.fixture(scope="module")
def sr(lunar_default):
    sc = lunar_default
    f = InprocFlight()
    f.configure(flight_config(sc, {"reg": {"enable": 0}}))
    push_frames(f, sc, poses="truth")
    f.finish()
    maps = f.maps()
    out = {"raw": maps["dem_raw"], "dem": maps["dem"], "hits": maps["confidence"], "psf": f.fsw.psf()}
    singles = []
    for k in (sc.n_frames - 1, sc.n_frames - 2, sc.n_frames // 2):
        f1 = InprocFlight()
        f1.configure(flight_config(sc, {"reg": {"enable": 0}, "sr": {"filter_iters": 0}}))
        f1.push_frame(1, 0.0, sc.range[k], tuple(sc.truth_pos[k]) + tuple(sc.truth_quat[k]), sc.flags[k])
        f1.finish()
        singles.append(f1.maps()["dem_raw"])
    out["singles"] = singles
    out["mask"] = de.valid_mask(out["raw"], out["hits"], min_hits=3, border=25)
    return out


def test_multi_frame_dem_at_least_2x_better_than_any_single_frame(sr, lunar_default):
    truth = lunar_default.truth_dem
    m = sr["mask"]
    rms_sr = de.rms_error(sr["raw"], truth, m)
    for single in sr["singles"]:
        ms = m & np.isfinite(single)
        assert ms.mean() > 0.5
        rms_1 = de.rms_error(single, truth, ms)
        rms_sr_same = de.rms_error(sr["raw"], truth, ms)
        assert rms_sr_same <= 0.5 * rms_1, (rms_sr_same, rms_1)
    assert rms_sr < 0.05


def test_confidence_counts_accepted_hits(sr, lunar_default):
    hits = sr["hits"]
    # every cell is seen by most of the 110 frames; dead pixels and outliers leave no hole
    assert np.percentile(hits[sr["mask"]], 1) >= 20
    assert np.all(np.isfinite(sr["raw"][hits > 0]))
    assert np.all(np.isnan(sr["raw"][hits == 0]))


def test_psf_estimate_is_a_normalised_symmetric_kernel(sr):
    psf = sr["psf"].astype(np.float64)
    assert psf.sum() == pytest.approx(1.0, abs=1e-4)
    assert np.allclose(psf, psf[::-1, ::-1], atol=1e-5)
    c = psf.shape[0] // 2
    assert psf[c, c] == psf.max()


def test_inverse_filter_sharpens_rocks_and_stays_bounded_on_flat_ground(sr, lunar_default):
    sc = lunar_default
    rp = de.rock_peaks({"raw": sr["raw"], "dem": sr["dem"]}, sc.truth_dem, sc.rocks, sc.grid,
                       dmin=0.45, dmax=0.8, hmin=0.2)
    assert rp["n"] >= 3
    assert rp["dem"]["median"] > rp["raw"]["median"] + 0.05, rp
    fo = de.flat_overshoot(sr["dem"], sc.truth_dem, sr["mask"], sc.rocks, sc.grid)
    assert fo["cells"] > 500
    assert fo["p999_m"] <= FLAT_BOUND_M, fo
    # no-data stays no-data
    assert np.all(np.isnan(sr["dem"][sr["hits"] == 0]))
