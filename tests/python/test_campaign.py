"""sil.campaign (deterministic draws, kept runs, resume, summary, Dask) and sil.compare on tiny scenarios."""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sil import campaign  # noqa: E402

TINY = {"cols": 32, "rows": 32, "fov_deg": 2.5, "stride": 60, "max_frames": 4, "grid_rows": 96, "grid_cols": 96,
        "fine_half": 6.0, "coarse_half": 60.0,
        "grid_cell": 0.1}


@pytest.fixture
def tiny(monkeypatch):
    monkeypatch.setitem(campaign.SMALL, "lunar", dict(TINY))


def test_draws_deterministic_and_in_range():
    a = [campaign.draw_params("lunar", 7, i) for i in range(5)]
    b = [campaign.draw_params("lunar", 7, i) for i in range(5)]
    assert a == b
    assert a[0] != campaign.draw_params("lunar", 8, 0)
    assert len({s["scenario_seed"] for s in a}) == 5
    for s in a:
        for k, (lo, hi) in campaign.RANGES["lunar"].items():
            assert lo <= s["opts"][k] <= hi


def test_campaign_keeps_runs_resumes_and_summarises(tiny, tmp_path):
    out = tmp_path / "c"
    s = campaign.run_campaign("lunar", 2, 5, workers=1, out=out, small=True, progress=False, log=lambda m: None)
    assert s["runs_ok"] == 2 and not s["runs_failed"]
    for f in ("summary.md", "summary.json", "summary.png", "runs/000.json", "runs/001.json"):
        assert (out / f).exists(), f
    st = json.loads((out / "summary.json").read_text())["stats"]
    for k in ("hazards_detected_pct", "safe_identified_pct", "false_positive_pct", "false_negative_pct",
              "pose_error_rel_ground_rms_m", "dem_rms_error_m"):
        assert {"mean", "worst", "p5", "p95"} <= set(st[k])
    assert "98.6" in (out / "summary.md").read_text()
    # resume: a kept run is not redone; a missing one is
    t0 = (out / "runs/000.json").stat().st_mtime_ns
    (out / "runs/001.json").unlink()
    msgs = []
    campaign.run_campaign("lunar", 2, 5, workers=1, out=out, small=True, progress=False, log=msgs.append)
    assert (out / "runs/000.json").stat().st_mtime_ns == t0
    assert (out / "runs/001.json").exists()
    assert any("1 of 2 runs already" in m for m in msgs)
    # summary only (an interrupted campaign): nothing is run, the summary says it is partial
    (out / "runs/001.json").unlink()
    s = campaign.run_campaign("lunar", 2, 5, workers=1, out=out, small=True, progress=False, log=lambda m: None,
                              summary_only=True)
    assert not (out / "runs/001.json").exists()
    assert s["partial"] and s["runs_present"] == 1 and s["runs_ok"] == 1
    assert "PARTIAL: 1 of 2 runs present" in (out / "summary.md").read_text()


def test_campaign_bound_per_run(tiny, tmp_path):
    s = campaign.run_campaign("lunar", 1, 5, workers=1, out=tmp_path, small=True, progress=False,
                              log=lambda m: None, bound=True)
    rec = json.loads((tmp_path / "runs/000.json").read_text())
    assert rec["spec"]["bound"] is True and rec["spec"]["opts"] == campaign.draw_params("lunar", 5, 0, True)["opts"]
    assert 0.0 <= rec["bound_safe_identified_pct"] <= 100.0
    assert rec["bound_footprint_m"] > 0 and rec["bound_nominal"]["scored"] > 0
    best = rec["bound_best"]
    assert best is None or best["false_negative_pct"] <= 0.01
    assert s["stats"]["bound_safe_identified_pct"]["n"] == 1
    assert "bound: safe identified" in (tmp_path / "summary.md").read_text()
    # a campaign without --bound does not take this run (its record differs) and shows no bound row
    assert campaign._done(tmp_path, campaign.draw_params("lunar", 5, 0, True)) is None


def test_campaign_on_local_dask_cluster(tiny, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        s = campaign.run_campaign("lunar", 1, 9, out=tmp_path, small=True, scheduler=cl.scheduler_address,
                                  progress=False, log=lambda m: None)
    assert s["runs_ok"] == 1 and s["scheduler"]
    rec = json.loads((tmp_path / "runs/000.json").read_text())
    assert rec["spec"] == campaign.draw_params("lunar", 9, 0, small=True)
    assert 0.0 <= rec["hazards_detected_pct"] <= 100.0


def test_gdal_grid_dem_is_on_the_flight_grid(tmp_path):
    """z = y on a 10 x 10 grid of 1 m cells: row i must hold y = y0 + i + 0.5 (row 0 south).
    gdal_grid writes north-up rasters; sessions 1-2 read them unflipped, mirroring the peer's DEM
    north-south (an RMS of 1.36 m on the default lunar scenario's 2 degree slope)."""
    if not shutil.which("gdal_grid"):
        pytest.skip("gdal_grid not installed (make compare installs gdal-bin)")
    from sil import compare
    from sil.sim.grid import Grid
    g = Grid(100.0, -20.0, 1.0, 10, 10)
    xs, ys = np.meshgrid(g.xc(), g.yc())
    pts = np.c_[xs.ravel(), ys.ravel(), ys.ravel() + 0.01 * xs.ravel()]
    z, _ = compare.gdal_grid_dem(pts, g, "average:radius1=0.4:radius2=0.4:min_points=1:nodata=nan", tmp_path)
    assert np.allclose(z, ys + 0.01 * xs, atol=1e-3)


def test_compare_runs_the_three_comparisons():
    from sil import compare
    from sil.sim import scenario as scn
    sc = scn.generate("lunar", 3, **TINY)
    res = compare.compare(sc, log=lambda m: None)
    g = res["gridding"]["methods"]
    assert g["flight (back-projection + inverse filter)"]["rms_error_m"] < 1.0
    if shutil.which("gdal_grid"):
        assert "gdal_grid average" in g and "gdal_grid invdistnn (power 2)" in g
    assert "flight (hda_push_frame, incl. DEM update)" in res["registration"]["methods"]
    assert res["haa"]["c_safe_where_ref_hazardous"] == 0
    assert res["haa"]["safe_map_agreement_pct"] > 99.0
    text = compare.table(res)
    assert "(a) DEM gridding" in text and "(b) registration" in text and "(c) HAA" in text
