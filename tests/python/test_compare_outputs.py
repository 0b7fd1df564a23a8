"""tests/compare_outputs.py (issue 17): the harness's outputs against the references recorded on main
before the restructure. The 3-run small campaign runs here (seconds); the two demos run in
`make compare-outputs` (about a minute)."""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

import compare_outputs as co  # noqa: E402


def test_diff_ignores_times_and_paths_only():
    ref = {"a": 1.5, "time_haa_s": 2.0, "frames_per_s": 9.0, "scenario": {"path": "/x", "seed": 1},
           "link_status": {"uptime_ms": 5, "counters": {"rx_bytes": 10}}, "sites": [{"x": 1.0}]}
    new = {"a": 1.5, "time_haa_s": 3.0, "frames_per_s": 8.0, "scenario": {"path": "/y", "seed": 1},
           "link_status": {"uptime_ms": 7, "counters": {"rx_bytes": 10}}, "sites": [{"x": 1.0}]}
    assert co.diff(ref, new) == []
    new["sites"][0]["x"] = 1.0000000000000002      # one ulp is a difference
    new["link_status"]["counters"]["rx_bytes"] = 11
    new["b"] = 0
    d = co.diff(ref, new)
    assert len(d) == 3 and any(s.startswith("sites[0].x:") for s in d) and any("rx_bytes" in s for s in d)
    assert co.diff({"n": 1}, {"n": 1.0}) != []     # an int that became a float is a difference
    assert co.diff({"v": float("nan")}, {"v": float("nan")}) == []


def test_campaign_equals_reference(tmp_path):
    assert co.main(["--only", "campaign", "--work", str(tmp_path)]) == 0


def test_added_keys_only_at_the_top_and_only_when_the_reference_lacks_them():
    ref = {"a": 1.5, "class_detection": {"rock": {"truth_cells": 3}}}
    new = {"a": 1.5, "resolution_bound": {"available": False}, "operating_curve": {"points": []},
           "figures": ["x.png"], "class_detection": {"rock": {"truth_cells": 3}}}
    assert co.diff({"a": 1.5}, new) == []                    # issue 15 item 5's keys, absent from old references
    new["class_detection"]["rock"]["truth_cells"] = 4        # present in the reference: compared
    assert len(co.diff(ref, new)) == 1
    assert co.diff({"s": {}}, {"s": {"figures": 1}}) != []   # only top-level keys are tolerated
    assert co.diff({"a": 1.5}, {"a": 1.5, "other": 0}) != []
    rb = {"resolution_bound": {"best": {"h_tol_m": 0.19}, "cache_hit": True}}
    assert co.diff(rb, {"resolution_bound": {"best": {"h_tol_m": 0.19}, "cache_hit": False}}) == []
    assert co.diff(rb, {"resolution_bound": {"best": {"h_tol_m": 0.2}, "cache_hit": True}}) != []
