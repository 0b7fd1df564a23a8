"""The benchmark recording (sil/record.py, bench/bench_replay.c) is the real workload: replaying it
through the library gives the in-process run's poses, DEM and sites bit for bit; bad files are
refused by both readers."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sil.flight import lib as fswlib
from sil.flight.quantise import wire_ranges
from sil import record as rec_mod
from sil import run as R

ROOT = Path(__file__).resolve().parents[2]
HAA_EXTRA = {"h_tol_m": 0.6, "slope_tol_rad": 0.35}  # as test_run_e2e: sites to compare on a rough map


@pytest.fixture(scope="module")
def recorded(lunar_small, tmp_path_factory):
    d = tmp_path_factory.mktemp("record")
    path = d / "small.hdarec"
    n = rec_mod.write(path, lunar_small, haa_extra=HAA_EXTRA)
    run_dir = d / "run"
    m = R.run_scenario(lunar_small, link="inproc", out_dir=run_dir, progress=False, figures=False,
                       haa_extra=HAA_EXTRA)
    return path, n, m, np.load(run_dir / "maps.npz")


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_header_and_frames(recorded, lunar_small):
    path, n, _, _ = recorded
    lib = fswlib.load()
    r = rec_mod.read(path, lib)
    assert n == r.n_frames == lunar_small.n_frames
    assert (r.cols, r.rows, r.kind, r.seed) == (48, 48, "lunar", 3)
    assert len(r.config) == lib.hda_config_size()
    assert list(r.number) == list(range(1, n + 1))
    assert _same(r.time_s, lunar_small.t.astype(np.float64))
    assert _same(r.prior[:, :3], lunar_small.prior_pos) and _same(r.prior[:, 3:], lunar_small.prior_quat)
    for k in range(n):  # the floats the link decodes, not the simulator's
        assert _same(r.range[k], wire_ranges(lunar_small.range[k])[2].astype(np.float32))
        assert _same(r.flags[k], lunar_small.flags[k].astype(np.uint8))
    assert Path(path).stat().st_size == 48 + len(r.config) + len(r.haa_params) + n * (68 + 5 * 48 * 48) + 8


def test_python_replay_equals_inproc_run(recorded):
    path, _, m, maps = recorded
    out = rec_mod.replay(rec_mod.read(path, fswlib.load()))
    assert _same(out["poses"], maps["poses"])
    assert _same(out["dem"], maps["dem"]) and _same(out["dem_raw"], maps["dem_raw"])
    assert _same(out["confidence"], maps["confidence"])
    assert len(m["sites"]) > 0
    assert [(s["row"], s["col"], s["score"]) for s in out["haa"]["sites"]] == \
        [(s["row"], s["col"], s["score"]) for s in m["sites"]]


def _bench_replay() -> Path:
    lib = fswlib.lib_path().resolve()
    exe = lib.parent / "bench" / "bench_replay"
    try:
        rel = exe.relative_to(ROOT)
    except ValueError:
        rel = None
    if rel is not None:  # up to date with the library (a build directory make knows; else skipped below)
        subprocess.run(["make", "-s", str(rel)], cwd=ROOT, capture_output=True)
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    return exe


def test_c_replay_equals_inproc_run(recorded, tmp_path):
    path, n, m, maps = recorded
    csv = tmp_path / "frames.csv"
    p = subprocess.run([str(_bench_replay()), "--csv", str(csv), str(path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    lines = dict(ln.split(" ", 2)[1:] for ln in p.stdout.splitlines() if ln.startswith("bench "))
    assert set(lines) == {"push_frame_ms_mean", "push_frame_ms_p99", "push_frame_ms_max", "finish_dem_ms",
                          "run_haa_ms", "ctx_bytes"}
    assert lines["ctx_bytes"] == f"{fswlib.load().hda_ctx_size()} B"
    rows = np.genfromtxt(csv, delimiter=",", names=True)
    assert rows.size == n
    poses = np.stack([rows[c] for c in ("tx", "ty", "tz", "qw", "qx", "qy", "qz")], axis=1)
    assert _same(poses, maps["poses"])  # %.17g round-trips a double exactly
    best = m["sites"][0]
    assert f"best ({best['x']:.3f}, {best['y']:.3f})" in p.stderr


def _bad_files(path: Path, d: Path):
    b = path.read_bytes()
    cases = {"magic": b"XXXXXXXX" + b[8:], "truncated": b[:-100], "header": b[:20],
             "version": b[:8] + (7).to_bytes(4, "little") + b[12:], "end": b[:-8] + b"HDAEND\x00\x02"}
    out = {}
    for name, data in cases.items():
        p = d / f"bad-{name}.hdarec"
        p.write_bytes(data)
        out[name] = p
    return out


def test_python_reader_rejects_bad_files(recorded, tmp_path):
    for name, p in _bad_files(recorded[0], tmp_path).items():
        with pytest.raises(rec_mod.RecordError):
            rec_mod.read(p)


def test_c_reader_rejects_bad_files(recorded, tmp_path):
    exe = _bench_replay()
    want = {"magic": "bad magic", "truncated": "truncated", "header": "truncated", "version": "version",
            "end": "bad end"}
    for name, p in _bad_files(recorded[0], tmp_path).items():
        r = subprocess.run([str(exe), str(p)], capture_output=True, text=True)
        assert r.returncode == 2, (name, r.stdout, r.stderr)
        assert want[name] in r.stderr, (name, r.stderr)
        assert "bench push_frame" not in r.stdout
