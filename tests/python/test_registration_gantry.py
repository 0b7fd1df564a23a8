"""Registration and the whole chain on the default gantry scenario (issue 5: "gantry scenario
with lateral swing: registered poses within the same 0.1 pixel"; issue 9: gantry classification).
Truth: the simulator's poses and truth maps."""
from __future__ import annotations

import pytest

from sil import run as R


@pytest.fixture(scope="module")
def gantry_runs(gantry_default):
    sc = gantry_default
    return {label: R.run_scenario(sc, link="inproc", poses="prior", config_overrides=ov, progress=False,
                                  figures=False)
            for label, ov in (("registered", {}), ("prior_only", {"reg": {"enable": 0}}))}


def test_gantry_registered_poses_within_a_tenth_of_a_pixel(gantry_runs):
    reg, pri = gantry_runs["registered"], gantry_runs["prior_only"]
    print(f"gantry relative ground error: registered {reg['pose_error_rel_ground_rms_m']:.4f} m "
          f"({reg['pose_error_rel_ground_px_rms']:.3f} px), prior only {pri['pose_error_rel_ground_rms_m']:.4f} m "
          f"({pri['pose_error_rel_ground_px_rms']:.3f} px); statuses {reg['reg_status_counts']}")
    assert reg["reg_status_counts"]["converged"] + reg["reg_status_counts"]["degenerate"] >= 0.95 * reg["frames"]
    assert reg["pose_error_rel_ground_px_rms"] < 0.1
    assert pri["pose_error_rel_ground_px_rms"] > 1.0  # the prior alone is pixels off: the test can fail


def test_gantry_classification(gantry_runs):
    reg = gantry_runs["registered"]
    print(f"gantry: detected {reg['hazards_detected_pct']:.3f} %, safe identified {reg['safe_identified_pct']:.2f} %, "
          f"FP {reg['false_positive_pct']:.3f} %, FN {reg['false_negative_pct']:.4f} %")
    assert reg["hazards_detected_pct"] >= 99.9
    assert reg["false_negative_pct"] <= 0.01
    assert reg["safe_identified_pct"] >= 90.0
    assert reg["top_site_truly_safe"] and all(reg["sites_truly_safe"])
