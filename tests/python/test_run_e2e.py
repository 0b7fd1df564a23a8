"""End to end: a small lunar scenario streamed through the flight software over
the serial link (COBS), the CAN link (SLCAN + ISO-TP) and in-process (ctypes)
gives the same DEM, confidence, classification map, safe-centre map, poses and
landing sites bit for bit, also with hda_fsw splitting each frame and the DEM finish over 3 threads
(--parts 3), and the run is scored against truth."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest

from sil import run as R

MAPS = ("dem", "dem_raw", "confidence", "class", "safe")


@pytest.fixture(scope="module")
def runs(lunar_small, tmp_path_factory):
    out = {}
    for name in ("inproc", "serial", "can", "serial-parts3"):
        link = name.split("-")[0]
        d = tmp_path_factory.mktemp(name)
        if name.endswith("parts3"):
            os.environ["HDA_FSW_PARTS"] = "3"
        try:
            # 11 frames of 1 m pixels make a rough map: a lenient elevation tolerance leaves
            # landing sites to compare across the links
            m = R.run_scenario(lunar_small, link=link, out_dir=d, progress=False, figures=(name == "serial"),
                               haa_extra={"h_tol_m": 0.6, "slope_tol_rad": 0.35})
        finally:
            os.environ.pop("HDA_FSW_PARTS", None)
        out[name] = (m, np.load(d / "maps.npz"), d)
    return out


@pytest.mark.parametrize("link", ["serial", "can", "serial-parts3"])
def test_links_bit_identical_to_inproc(runs, link):
    _, ref, _ = runs["inproc"]
    _, got, _ = runs[link]
    for name in MAPS + ("poses",):
        assert np.array_equal(ref[name], got[name], equal_nan=True), f"{name} differs over {link}"
    s_ref = runs["inproc"][0]["sites"]
    s_got = runs[link][0]["sites"]
    assert len(s_ref) == len(s_got) > 0
    for a, b in zip(s_ref, s_got):
        for k in ("x", "y", "z", "row", "col", "score", "slope_rad", "roughness_m", "margin"):
            assert a[k] == b[k], (link, k)


def test_run_outputs_and_scores(runs, lunar_small):
    m, maps, d = runs["serial"]
    on_disk = json.loads((d / "metrics.json").read_text())
    for key in ("hazards_detected_pct", "safe_identified_pct", "false_positive_pct", "false_negative_pct",
                "top_site_truly_safe", "sites_truly_safe", "pose_error_ground_rms_m", "dem_rms_error_m",
                "frames", "frames_per_s", "link"):
        assert key in on_disk
    assert on_disk["link"] == "serial" and on_disk["frames"] == lunar_small.n_frames
    assert (d / "report.md").exists()
    assert (d / "classification_sites.png").stat().st_size > 10000
    # the scores are the truth module's metrics on the downlinked safe-centre map, in the map frame the flight
    # reported (ANCHOR: where the finished map holds frame 0)
    from sil.flight.binding import REANCHOR_DONE, reanchor_pose
    from sil.score import metrics as mt
    from sil.score.truth import truth_in_map_frame
    assert on_disk["reanchor"]["status"] == REANCHOR_DONE and on_disk["reanchor"]["number"] == 1
    _, _, t_safe = truth_in_map_frame(lunar_small, maps["poses"], anchor=reanchor_pose(on_disk["reanchor"]))
    ref = mt.metrics(maps["safe"], t_safe)
    assert m["false_negative"] == ref["false_negative"] and m["false_positive"] == ref["false_positive"]
    # rates are consistent with the counts
    assert m["false_negative_pct"] == pytest.approx(100.0 * m["false_negative"] / m["scored"])
    # every frame got pose telemetry and the map has data where the frames looked
    assert m["frame_errors"] == 0
    assert m["dem_coverage_pct"] > 50.0
