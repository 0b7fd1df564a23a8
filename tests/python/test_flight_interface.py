"""The one flight interface (sil/flight/interface.py, issue 17): the in-process and the serial adapters take
the same calls and give the same types and the same values; `compare` drives the flight the way a run does,
so its poses and maps are the run's."""
from __future__ import annotations

import numpy as np

from sil import compare
from sil import run as R
from sil.flight.adapters import open_flight
from sil.flight.config import flight_config, haa_params
from sil.flight.interface import MAP_NAMES


def _drive(link, sc):
    with open_flight(link) as fl:
        fl.configure(flight_config(sc))
        poses = [fl.push_frame(k + 1, float(sc.t[k]), sc.range[k], R.frame_prior(sc, k), sc.flags[k])
                 for k in range(sc.n_frames)]
        anchor = fl.finish()
        last = poses[-1]
        # the elevation tolerance as given (h_tol_psf 0): on this small map the onboard operating point
        # leaves no safe site, and the sites are what is compared
        haa = fl.run_haa(haa_params(sc, last["t"], last["q"], {"h_tol_psf": 0}))
        maps = fl.maps()
        # the requirement-derived operating point (every field of it set), after the maps of the run above
        haa_req = fl.run_haa(haa_params(sc, last["t"], last["q"], {"h_tol_psf": 2}))
        alive = fl.alive()
    return poses, dict(haa, req=haa_req), maps, alive, anchor


def test_inproc_and_serial_adapters_agree(lunar_small):
    sc = lunar_small
    a_poses, a_haa, a_maps, a_alive, a_anchor = _drive("inproc", sc)
    b_poses, b_haa, b_maps, b_alive, b_anchor = _drive("serial", sc)
    assert a_alive and b_alive
    # the map frame against its anchor (the ANCHOR telemetry): the same record, re-anchored, the anchor's
    # prior the first frame's
    assert a_anchor == b_anchor and a_anchor["status"] == 2 and a_anchor["number"] == 1
    assert a_anchor["anchor_prior"] == list(R.frame_prior(sc, 0))
    for a, b in zip(a_poses, b_poses):
        assert set(a) == set(b)                     # the POSE telemetry's fields, from both
        assert a["status"] == b["status"] == 0 and a["number"] == b["number"]
        assert a["t"] == b["t"] and a["q"] == b["q"]  # bit for bit: the same quantised ranges
        assert a["reg_status"] == b["reg_status"] and a["px_used"] == b["px_used"]
        assert np.array_equal(a["cov"], b["cov"])
    assert isinstance(a_haa["sites"], list) and a_haa["n_sites"] == b_haa["n_sites"] == len(a_haa["sites"]) == 5
    assert a_haa["sites"] == b_haa["sites"]
    # the operating point: the SITES telemetry carries all of it, bit for bit what the library returned
    for a, b in ((a_haa, b_haa), (a_haa["req"], b_haa["req"])):
        for k in R.OP_FIELDS:
            assert k in b and a[k] == b[k], k
        assert R.operating_point(a, {"h_tol_psf": 2}) == R.operating_point(b, {"h_tol_psf": 2})
    req = b_haa["req"]
    assert req["status"] == 0 and 0.0 < req["p_detect"] <= 1.0 and req["ref_peak_m"] > 0.0
    assert req["sigma_dem_m"] > 0.0 and req["sigma_dem_p50_m"] > 0.0 and req["sigma_slope_rad"] > 0.0
    assert req["op_met"] in (0, 1) and req["h_tol_used_m"] != a_haa["h_tol_used_m"]
    assert a_haa["p_detect"] == 0.0 and a_haa["margin_used_m"] == 0.0  # h_tol_psf 0: as given
    assert tuple(a_maps) == tuple(b_maps) == MAP_NAMES
    for name in MAP_NAMES:
        assert a_maps[name].dtype == b_maps[name].dtype and a_maps[name].shape == b_maps[name].shape
        assert a_maps[name].tobytes() == b_maps[name].tobytes(), name


def test_frame_errors_are_statuses_not_exceptions(lunar_small):
    """A frame the library rejects (time not increasing) comes back as its status over every adapter."""
    sc = lunar_small
    for link in ("inproc", "serial"):
        with open_flight(link) as fl:
            fl.configure(flight_config(sc))
            ok = fl.push_frame(1, float(sc.t[0]), sc.range[0], R.frame_prior(sc, 0), sc.flags[0])
            bad = fl.push_frame(2, float(sc.t[0]), sc.range[1], R.frame_prior(sc, 1), sc.flags[1])
            assert ok["status"] == 0 and bad["status"] < 0, link


def test_compare_flight_is_the_run(lunar_small, tmp_path):
    sc = lunar_small
    R.run_scenario(sc, link="inproc", out_dir=tmp_path, progress=False, figures=False)
    run_maps = np.load(tmp_path / "maps.npz")
    fl, poses, _, _ = compare.run_flight(sc)
    assert poses.tobytes() == run_maps["poses"].tobytes()
    maps = fl.maps()
    for name in ("dem", "dem_raw", "confidence"):
        assert maps[name].tobytes() == run_maps[name].tobytes(), name
