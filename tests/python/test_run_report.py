"""Issue 15 item 5, the honest comparison in every run report: the per-class pixel-by-pixel detection
(sil/score/metrics.py class_detection) on hand-built class maps of known counts; the resolution bound's
cache (sil/score/bound.py cached_bound) against a fresh computation, and its invalidation when the scenario
or the cache entry changes; the flight's operating curve (sil/opcurve.py), whose point at the flight's
tolerance is the run's own headline figures, over the in-process and the serial link; the report and the
printed table carrying all of it."""
from __future__ import annotations

import dataclasses
import io
import json

import numpy as np
import pytest

from sil import opcurve
from sil import run as R
from sil.report import print_table, report_md
from sil.score import bound as B
from sil.score.metrics import class_detection, site_clearance
from sil.sim.grid import Grid
from sil.sim.hazards import CLASS_HOLE, CLASS_OUTSIDE, CLASS_ROCK, CLASS_SLOPE, SAFE_NO, SAFE_UNSCORED, SAFE_YES

# 11 frames of 1 m pixels make a rough map: the lenient criteria of test_run_e2e leave sites to rank
HAA_EXTRA = {"h_tol_m": 0.6, "slope_tol_rad": 0.35}


def test_site_clearance_to_truth_unsafe_centres():
    """Issue 15's clearance of a chosen site: the distance to the nearest truth-unsafe node centre, by hand."""
    g = Grid(10.0, -5.0, 0.5, 8, 12)
    t = np.full((8, 12), SAFE_YES, np.uint8)
    t[0, :] = SAFE_UNSCORED                  # footprints that do not fit: not hazards to keep clear of
    t[3, 4] = SAFE_NO                        # centre (10 + 4.5 * 0.5, -5 + 3.5 * 0.5) = (12.25, -3.25)
    t[6, 10] = SAFE_NO                       # centre (15.25, -1.75)
    sites = [(12.25 + 0.3, -3.25 + 0.4), (15.25, -1.75), (10.1, -4.9)]
    got = site_clearance(sites, t, g)
    assert got[0] == pytest.approx(0.5, abs=1e-12)
    assert got[1] == pytest.approx(0.0, abs=1e-12)
    assert got[2] == pytest.approx(np.hypot(12.25 - 10.1, -3.25 + 4.9), abs=1e-12)  # not the unscored row
    assert np.all(np.isinf(site_clearance(sites, np.full((8, 12), SAFE_YES, np.uint8), g)))


def test_class_detection_known_counts():
    t = np.zeros((10, 10), np.uint8)
    e = np.zeros((10, 10), np.uint8)
    t[0, :] = CLASS_OUTSIDE           # 10 cells not scored, whatever the flight says there
    e[0, :] = CLASS_ROCK | CLASS_HOLE | CLASS_SLOPE
    t[1, 0:8] = CLASS_ROCK            # 8 truth rock cells, 6 of them labelled rock
    e[1, 0:6] = CLASS_ROCK
    e[2, 0:3] = CLASS_ROCK            # 3 rock false alarms
    t[3, 0:4] = CLASS_HOLE            # 4 truth hole cells, none labelled hole (2 labelled rock)
    e[3, 0:2] = CLASS_ROCK            # 2 more rock false alarms
    t[4:6, :] = CLASS_SLOPE           # 20 truth slope cells, 15 labelled
    e[4, :] = CLASS_SLOPE
    e[5, 0:5] = CLASS_SLOPE
    t[6, 0] = CLASS_SLOPE | CLASS_ROCK  # a rock on a slope: one more rock and one more slope cell, both found
    e[6, 0] = CLASS_SLOPE | CLASS_ROCK
    e[7, 0:7] = CLASS_SLOPE           # 7 slope false alarms
    d = class_detection(e, t)
    assert d["scored_cells"] == 90
    assert d["rock"] == {"truth_cells": 9, "detected_cells": 7, "detected_pct": pytest.approx(700 / 9),
                         "false_alarm_cells": 5, "false_alarm_pct": pytest.approx(500 / 81)}
    assert d["hole"]["truth_cells"] == 4 and d["hole"]["detected_cells"] == 0 and d["hole"]["detected_pct"] == 0.0
    assert d["hole"]["false_alarm_cells"] == 0
    assert d["slope"]["truth_cells"] == 21 and d["slope"]["detected_cells"] == 16
    assert d["slope"]["false_alarm_cells"] == 7 and d["slope"]["false_alarm_pct"] == pytest.approx(700 / 69)
    # no truth cell of a class: detected is undefined, not 0 or 100
    assert np.isnan(class_detection(e, np.zeros_like(t))["hole"]["detected_pct"])
    with pytest.raises(ValueError):
        class_detection(e, t[:5])


def test_bisect_finds_the_count():
    steps = np.array([0.1, 0.25, 0.4, 0.7])  # count(v) = thresholds above v: non-increasing

    def count(v):
        return int(np.sum(steps > v))
    for target in range(5):
        v = opcurve._bisect(count, target, 0.0, 1.0)
        assert v is not None and count(v) == target
    assert opcurve._bisect(count, 7, 0.0, 1.0) is None


@pytest.fixture(scope="module")
def small_bound(lunar_small, tmp_path_factory):
    d = tmp_path_factory.mktemp("bound-cache")
    return d, B.cached_bound(lunar_small, cache_dir=d)


def test_bound_cache_equals_fresh(lunar_small, small_bound):
    d, first = small_bound
    assert first["cache_hit"] is False
    fresh = json.loads(json.dumps(B.run_bound(lunar_small), default=float))
    strip = {k: v for k, v in first.items() if k not in ("cache_hit", "path")}
    assert strip == fresh
    again = B.cached_bound(lunar_small, cache_dir=d, compute=False)
    assert again["cache_hit"] is True and again["path"] == first["path"]
    assert {k: v for k, v in again.items() if k != "cache_hit"} == {k: v for k, v in first.items() if k != "cache_hit"}
    # the bound's curve passes through its best point
    b = first["best"]
    on = [p for p in first["curve"] if p["h_tol_m"] == b["h_tol_m"]]
    assert on and on[0]["safe_identified_pct"] == b["safe_identified_pct"]
    assert on[0]["false_negative_pct"] == b["false_negative_pct"] <= first["fn_max_pct"]
    assert first["pixel_m"] == pytest.approx(B.closest_footprint_m(lunar_small))


def test_bound_cache_invalidated(lunar_small, small_bound, tmp_path):
    d, first = small_bound
    # another scenario content: another key, never the cached entry
    changed = dataclasses.replace(lunar_small, truth_dem=lunar_small.truth_dem + np.float32(0.05))
    assert B.scenario_digest(changed) != B.scenario_digest(lunar_small)
    assert B.cache_key(changed)["key"] != B.cache_key(lunar_small)["key"]
    assert B.cached_bound(changed, cache_dir=d, compute=False) is None
    safe2 = lunar_small.truth_safe.copy()
    safe2[safe2 == 1] = 0
    assert B.cached_bound(dataclasses.replace(lunar_small, truth_safe=safe2), cache_dir=d, compute=False) is None
    # other parameters: another key
    assert B.cache_key(lunar_small, fn_max=0.02)["key"] != B.cache_key(lunar_small)["key"]
    # an entry whose recorded components differ from the expected ones is not used, even at the right path
    path = tmp_path / "entry.json"
    entry = json.loads(open(first["path"]).read())
    comp = B.cache_key(lunar_small)
    path.write_text(json.dumps(entry))
    assert B.read_cached(path, comp) == entry["bound"]
    stale = dict(entry, components=dict(entry["components"], code="0" * 16))
    path.write_text(json.dumps(stale))
    assert B.read_cached(path, comp) is None
    path.write_text("{not json")
    assert B.read_cached(path, comp) is None
    # the code digest follows the sources
    assert len(B.code_digest()) == 16 and B.code_digest() == B.code_digest()


@pytest.fixture(scope="module")
def report_runs(lunar_small, small_bound, tmp_path_factory):
    d, _ = small_bound
    out = {}
    for link in ("inproc", "serial"):
        o = tmp_path_factory.mktemp(f"report-{link}")
        m = R.run_scenario(lunar_small, link=link, out_dir=o, progress=False, figures=True, bound_cache=d,
                           haa_extra=HAA_EXTRA)
        out[link] = (m, o)
    return out


@pytest.mark.parametrize("link", ["inproc", "serial"])
def test_operating_curve_through_the_flight_point(report_runs, link):
    m, o = report_runs[link]
    c = m["operating_curve"]
    # the replay at the flight's tolerance gives the downlinked safe map, so its point is the run's headline
    assert c["replay_exact"] is True
    f = c["flight"]
    assert f["h_tol_m"] == m["h_tol_used_m"]
    assert f["safe_identified_pct"] == m["safe_identified_pct"]
    assert f["false_negative_pct"] == m["false_negative_pct"]
    assert f["hazards_detected_pct"] == m["hazards_detected_pct"]
    hs = [p["h_tol_m"] for p in c["points"]]
    assert hs == sorted(hs) and m["h_tol_used_m"] in hs and len(hs) >= len(opcurve.SWEEP_H)
    # a larger elevation tolerance never flags more: safe identified and FN do not fall along the sweep
    sid = [p["safe_identified_pct"] for p in c["points"]]
    fn = [p["false_negative_pct"] for p in c["points"]]
    assert all(b >= a for a, b in zip(sid, sid[1:])) and all(b >= a for a, b in zip(fn, fn[1:]))
    op = m["operating_point"]
    # in process and over the link (the SITES header carries the whole operating point): reported
    assert c["applied"]["source"] == "reported"
    assert c["applied"]["slope_tol_rad"] == op["slope_tol_used_rad"]
    assert c["applied"]["margin_m"] == op["margin_used_m"]
    assert all(op[k] is not None for k in R.OP_FIELDS)
    on_disk = json.loads((o / "metrics.json").read_text())
    assert on_disk["operating_curve"]["flight"] == f
    assert any(p.endswith("operating_curve.png") for p in on_disk["figures"])
    assert (o / "operating_curve.png").stat().st_size > 10000


def test_serial_reports_what_inproc_reports(report_runs, lunar_small):
    a_m, b_m = report_runs["inproc"][0], report_runs["serial"][0]
    assert a_m["operating_point"] == b_m["operating_point"]      # metrics.json's operating_point, every field
    a, b = a_m["operating_curve"], b_m["operating_curve"]
    assert a["points"] == b["points"] and a["applied"] == b["applied"]
    # without the reported slope tolerance and margin they are recovered from the downlinked maps, and
    # give the same maps at every tolerance as the reported ones
    maps = dict(np.load(report_runs["serial"][1] / "maps.npz"))
    op = dict(b_m["operating_point"], slope_tol_used_rad=None, margin_used_m=None)
    rec = opcurve.recover_point(maps, lunar_small.grid, b_m["haa"], op)
    assert rec["source"].startswith("recovered")
    assert rec["margin_m"] == pytest.approx(a["applied"]["margin_m"], abs=0.07)


def test_report_and_table_carry_the_comparison(report_runs, small_bound):
    m, o = report_runs["inproc"]
    _, first = small_bound
    rb = m["resolution_bound"]
    assert rb["available"] is True and rb["cache_hit"] is True and rb["best"] == first["best"]
    assert m["class_detection"]["rock"]["truth_cells"] == m["class_agreement"]["rock"]["truth_n"]
    buf = io.StringIO()
    print_table(m, file=buf)
    txt = buf.getvalue()
    bb = rb["best"]
    assert f"{bb['safe_identified_pct']:.3f}" in txt and "bound" in txt
    assert "FN rocks 0.30-0.35 m / larger" in txt and "FN slopes <= 0.5 deg over / steeper" in txt
    assert "pose error, registration" in txt and "dominated by the anchor's prior error" in txt
    for name in ("rock", "hole", "slope"):
        assert f"  {name}" in txt
    md = (o / "report.md").read_text()
    assert md == report_md(m)
    assert "Resolution bound" in md and "Pixel-by-pixel hazard classification" in md and "operating_curve" in md


def test_no_figures_run_uses_only_the_cache(lunar_small, small_bound, tmp_path):
    d, first = small_bound
    m = R.run_scenario(lunar_small, link="inproc", progress=False, figures=False, bound_cache=d, haa_extra=HAA_EXTRA)
    assert m["resolution_bound"]["cache_hit"] is True and "operating_curve" not in m
    m = R.run_scenario(lunar_small, link="inproc", progress=False, figures=False, bound_cache=tmp_path / "empty",
                       haa_extra=HAA_EXTRA)
    assert m["resolution_bound"]["available"] is False and not (tmp_path / "empty").exists()
    buf = io.StringIO()
    print_table(m, file=buf)
    assert "bound: not cached" in buf.getvalue()


def test_curve_refused_by_the_haa_leaves_the_report(lunar_small, small_bound, tmp_path, monkeypatch):
    d, _ = small_bound

    def refuse(*a, **k):
        raise R.HdaError("hda_haa_run", -60, "HDA_ERR_HAA_RADIUS")
    monkeypatch.setattr(R, "flight_curve", refuse)
    m = R.run_scenario(lunar_small, link="inproc", out_dir=tmp_path, progress=False, figures=True, bound_cache=d,
                       haa_extra=HAA_EXTRA)
    assert "operating_curve" not in m and "HDA_ERR_HAA_RADIUS" in m["operating_curve_error"]
    assert not (tmp_path / "operating_curve.png").exists() and (tmp_path / "report.md").exists()
    assert json.loads((tmp_path / "metrics.json").read_text())["operating_curve_error"] == m["operating_curve_error"]
