"""Processor-in-the-loop (issue 18): the bare-metal image (fsw/src/port/baremetal, make pil) under
qemu-system-aarch64 -M virt -cpu cortex-a53 -icount shift=0, over the serial link.

- the link scene through the image gives the host application's maps, poses and sites bit for bit, and
  one instruction count per library call, identical from one run to the next (instruction-counted time);
- a small lunar scenario through `run_scenario(link="pil")` equals the in-process run bit for bit and
  writes the per-frame counts with mean / p99 / max and the finish and HAA counts into metrics.json.

Skipped, with the reason, where qemu-system-aarch64 is missing or the image cannot be built (no
aarch64-linux-gnu-gcc or picolibc): scripts/setup.sh installs them when it can."""
from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import link_scene
from sil.flight import pil
from sil import run as R
from sil.flight.link.client import FswClient

ROOT = pil.REPO


PICOLIBC_SPECS = Path("/usr/lib/picolibc/aarch64-linux-gnu/picolibc.specs")


def _build_image():
    if shutil.which(pil.QEMU) is None:
        pytest.skip(f"{pil.QEMU} not installed (Debian qemu-system-arm; scripts/setup.sh installs it)")
    if shutil.which("aarch64-linux-gnu-gcc") is None or not PICOLIBC_SPECS.exists():
        if not pil.IMAGE.exists():
            pytest.skip("cannot build the PIL image: gcc-aarch64-linux-gnu or picolibc-aarch64-linux-gnu missing")
        return
    r = subprocess.run(["make", "--no-print-directory", "-s", str(pil.IMAGE.relative_to(ROOT))], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.fixture(scope="module")
def image():
    _build_image()
    assert pil.unavailable_reason() is None
    return pil.IMAGE


def _jsonable(x):
    return json.dumps(x, sort_keys=True, default=lambda o: np.asarray(o).tolist())


def test_link_scene_bit_identical_to_host_with_counts(image):
    runs = []
    for _ in range(2):
        with pil.PilClient(timeout=60.0) as fsw:
            out = link_scene.run(fsw)
            runs.append((out, fsw.pil_metrics()["pil"], list(fsw.calls)))
    with FswClient(link="serial") as fsw:
        host = link_scene.run(fsw)
    (poses, sites, maps), met, calls = runs[0]
    h_poses, h_sites, h_maps = host
    for name, a in maps.items():
        assert a.dtype == h_maps[name].dtype and np.array_equal(a.view(np.uint8), h_maps[name].view(np.uint8)), name
    assert _jsonable(poses) == _jsonable(h_poses)
    assert _jsonable(sites) == _jsonable(h_sites) and sites["n_sites"] > 0
    # one count per call, in order, each call's own status
    assert [c["call"] for c in calls] == ["push_frame"] * 6 + ["finish_dem", "run_haa"]
    assert met["push_frame_numbers"] == [1, 2, 3, 4, 5, 6] and met["push_frame_status"] == [0] * 6
    assert met["ticks_equal_inst_retired"]
    # a 32 x 32 frame splatted onto a 128 x 128 map: well under a million instructions, far over a thousand
    assert all(1e4 < n < 1e7 for n in met["push_frame_instr"])
    assert met["finish_dem_instr"] > 0 and met["run_haa_instr"] > 0
    assert met["push_frame_instr_max"] == max(met["push_frame_instr"])
    # instruction-counted time: the second run counts exactly the same
    assert runs[1][1]["push_frame_instr"] == met["push_frame_instr"]
    assert runs[1][1]["finish_dem_instr"] == met["finish_dem_instr"]
    assert runs[1][1]["run_haa_instr"] == met["run_haa_instr"]


def test_run_scenario_pil_equals_inproc(image, lunar_small, tmp_path):
    opts = dict(progress=False, figures=False, haa_extra={"h_tol_m": 0.6, "slope_tol_rad": 0.35})
    m_pil = R.run_scenario(lunar_small, link="pil", out_dir=tmp_path / "pil", **opts)
    m_ref = R.run_scenario(lunar_small, link="inproc", out_dir=tmp_path / "inproc", **opts)
    cmp = pil.compare_maps(tmp_path / "pil" / "maps.npz", tmp_path / "inproc" / "maps.npz")
    # the maps bit for bit; the poses within a few ulp: picolibc's sin / cos / atan2 differ from glibc's in
    # the last place on a few per cent of arguments (make pil-libm, docs/performance.md)
    assert cmp and all(d["differ"] == 0 for k, d in cmp.items() if k != "poses"), cmp
    assert cmp["poses"]["differ"] == 0 or cmp["poses"]["max_abs_diff"] < 1e-9, cmp["poses"]
    # the same sites; divert distance and score follow the vehicle's pose, so within the poses' ulps
    assert [(a["row"], a["col"]) for a in m_pil["sites"]] == [(b["row"], b["col"]) for b in m_ref["sites"]]
    for a, b in zip(m_pil["sites"], m_ref["sites"]):
        assert all(abs(a[k] - b[k]) < 1e-9 for k in a), (a, b)
    on_disk = json.loads((tmp_path / "pil" / "metrics.json").read_text())
    p = on_disk["pil"]
    n = lunar_small.n_frames
    assert on_disk["link"] == "pil" and len(p["push_frame_instr"]) == n
    assert p["push_frame_numbers"] == list(range(1, n + 1))
    a = np.asarray(p["push_frame_instr"], dtype=float)
    assert p["push_frame_instr_mean"] == pytest.approx(a.mean())
    assert p["push_frame_instr_p99"] == np.sort(a)[int(np.ceil(0.99 * n)) - 1]  # nearest rank, as bench/cg_calls.py
    assert p["push_frame_instr_max"] == a.max()
    assert p["finish_dem_instr"] > 0 and p["run_haa_instr"] > 0 and p["ticks_equal_inst_retired"]
    assert on_disk["hazards_detected_pct"] == m_ref["hazards_detected_pct"]
