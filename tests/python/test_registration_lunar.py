"""Registration on the default lunar scenario with navigation priors (issue 5):
registered poses against truth relative to the first frame, the DEM built with
registered poses against the one built with truth poses and with priors only,
and a large prior error: converged and right, or reported as not converged."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from sil.flight.binding import REG_CONVERGED, REG_DEGENERATE, REG_NOT_CONVERGED
from sil.flight.config import flight_config
from sil.flight.inproc import InprocFlight
from sil.sim import geometry as geo
from sil import run as R
from sil.score import metrics as mt
from sil.sim import trajectory as traj
from sil.score import metrics as mt


@pytest.fixture(scope="module")
def runs(lunar_default):
    sc = lunar_default
    out = {}
    for label, poses, ov in (("truth", "truth", {"reg": {"enable": 0}}), ("registered", "prior", {}),
                             ("prior_only", "prior", {"reg": {"enable": 0}})):
        out[label] = R.run_scenario(sc, link="inproc", poses=poses, config_overrides=ov, progress=False,
                                    figures=False)
    return out


@pytest.fixture(scope="module")
def big_prior_runs(lunar_default):
    """The same frames with navigation priors off by up to 2 m and 0.3 degree (issue 5): a
    1.5 m / 0.25 degree bias plus a 0.05 m/sqrt(s) / 0.01 deg/sqrt(s) random walk, drawn by the
    simulator's own error model (sil.sim.trajectory.nav_prior) with a fixed seed."""
    sc = copy.copy(lunar_default)
    p = traj.NavErrorParams(pos_bias_m=1.5, pos_rw_m=0.05, att_bias_deg=0.25, att_rw_deg=0.01)
    sc.prior_pos, sc.prior_quat = traj.nav_prior(sc.t, sc.truth_pos, sc.truth_quat, p,
                                                 np.random.default_rng(20261212))
    err_pos = np.linalg.norm(sc.prior_pos - sc.truth_pos, axis=1)
    err_att = np.array([mt.pose_error(sc.prior_pos[k], sc.prior_quat[k], sc.truth_pos[k], sc.truth_quat[k])[1]
                        for k in range(sc.n_frames)])
    out = {"max_pos_err": float(err_pos.max()), "max_att_err_deg": float(err_att.max())}
    for label, ov in (("registered", {}), ("prior_only", {"reg": {"enable": 0}})):
        out[label] = R.run_scenario(sc, link="inproc", poses="prior", config_overrides=ov, progress=False,
                                    figures=False)
    return out


def test_registration_beats_the_prior(runs):
    reg, pri = runs["registered"], runs["prior_only"]
    assert reg["reg_status_counts"]["converged"] + reg["reg_status_counts"]["degenerate"] >= 0.9 * reg["frames"]
    assert reg["pose_error_rel_ground_rms_m"] < 0.25 * pri["pose_error_rel_ground_rms_m"]
    # the goal: 0.1 pixel footprint on the ground (about 5 cm at 500 m)
    assert reg["pose_error_rel_ground_px_rms"] < 0.1
    assert reg["pose_error_rel_ground_rms_m"] < 0.05


def test_dem_with_registered_poses_close_to_truth_poses(runs):
    t, reg, pri = runs["truth"], runs["registered"], runs["prior_only"]
    print(f"DEM RMS: truth poses {t['dem_rms_error_m']:.4f} (raw {t['dem_raw_rms_error_m']:.4f}), registered "
          f"{reg['dem_rms_error_m']:.4f} ({reg['dem_raw_rms_error_m']:.4f}), prior only "
          f"{pri['dem_rms_error_m']:.4f} ({pri['dem_raw_rms_error_m']:.4f})")
    assert reg["dem_rms_error_m"] <= 1.10 * t["dem_rms_error_m"]
    assert reg["dem_raw_rms_error_m"] <= 1.10 * t["dem_raw_rms_error_m"]
    assert pri["dem_raw_rms_error_m"] >= 2.0 * reg["dem_raw_rms_error_m"]


def test_priors_off_by_2m_and_0p3deg(big_prior_runs, runs):
    b = big_prior_runs
    reg, pri, t = b["registered"], b["prior_only"], runs["truth"]
    print(f"prior error up to {b['max_pos_err']:.2f} m, {b['max_att_err_deg']:.3f} deg; relative ground "
          f"error {reg['pose_error_rel_ground_rms_m']:.4f} m ({reg['pose_error_rel_ground_px_rms']:.3f} px), "
          f"prior only {pri['pose_error_rel_ground_rms_m']:.4f} m; DEM {reg['dem_rms_error_m']:.4f} m "
          f"(raw {reg['dem_raw_rms_error_m']:.4f}), prior only {pri['dem_raw_rms_error_m']:.4f} m")
    assert 1.5 <= b["max_pos_err"] <= 2.1 and 0.2 <= b["max_att_err_deg"] <= 0.32
    assert reg["reg_status_counts"]["converged"] + reg["reg_status_counts"]["degenerate"] >= 0.9 * reg["frames"]
    assert reg["pose_error_rel_ground_px_rms"] < 0.1
    assert reg["pose_error_rel_ground_rms_m"] < 0.05
    assert reg["dem_rms_error_m"] <= 1.10 * t["dem_rms_error_m"]
    assert pri["dem_raw_rms_error_m"] >= 2.0 * reg["dem_raw_rms_error_m"]


def test_large_prior_error_converges_or_is_reported(lunar_default):
    """Every frame after the anchor gets a prior 5 m and 1 degree off: each frame is
    either registered close to the truth (relative to the anchor) or reported
    NOT_CONVERGED and kept out of the map; never silently wrong."""
    sc = lunar_default
    f = InprocFlight()
    f.configure(flight_config(sc))
    rot = geo.quat_from_rotvec(np.radians(1.0) * np.array([0.6, 0.8, 0.0]))
    dirs = sc.pixel_dirs()
    poses = np.zeros((sc.n_frames, 7))
    status = []
    for k in range(sc.n_frames):
        pos, quat = sc.prior_pos[k].copy(), sc.prior_quat[k].copy()
        if k > 0:
            pos = pos + np.array([3.0, -4.0, 0.0])
            quat = geo.quat_mul(rot, quat)
        r = f.push_frame(k + 1, float(sc.t[k]), sc.range[k], tuple(pos) + tuple(quat), sc.flags[k])
        poses[k, :3], poses[k, 3:] = r["t"], r["q"]
        status.append(r["reg_status"])
        if r["reg_status"] == REG_NOT_CONVERGED:
            assert r["px_used"] == 0
            assert np.allclose(r["t"], pos)
    rel = mt.relative_ground_errors(sc, poses, dirs)
    status = np.array(status)
    ok = (status == REG_CONVERGED) | (status == REG_DEGENERATE)
    # converged frames are right (well under the 5 m offset) ...
    assert np.all(rel[ok] < 0.5), rel[ok].max()
    # ... and the others say so
    assert np.all(status[~ok][1:] == REG_NOT_CONVERGED)
