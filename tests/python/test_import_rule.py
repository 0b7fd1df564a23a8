"""The SIL harness's import rule (issue 17, scripts/check_sil_imports.py) as `make check` applies it: the
package as it is passes; a copy with one deliberate violation of each kind fails `make check-sil` (a
target of `make check`) with that violation named."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _make_check_sil(pkg: Path):
    return subprocess.run(["make", "-s", "--no-print-directory", "check-sil", f"SIL_PKG={pkg}"], cwd=ROOT,
                          capture_output=True, text=True)


def test_package_follows_the_rule():
    r = _make_check_sil(ROOT / "sil")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "follow the layer rule" in r.stdout


VIOLATIONS = {
    "sim imports score": ("sim/zz_bad.py", "from ..score import metrics\n",
                          "sil.sim.zz_bad (layer sim) imports sil.score.metrics (layer score)"),
    "score imports flight": ("score/zz_bad.py", "from ..flight.lib import load\n",
                             "sil.score.zz_bad (layer score) imports sil.flight.lib (layer flight)"),
    "flight imports score": ("flight/zz_bad.py", "import sil.score.truth\n",
                             "sil.flight.zz_bad (layer flight) imports sil.score.truth (layer score)"),
    "flight imports a command": ("flight/zz_bad.py", "from .. import run\n",
                                 "sil.flight.zz_bad (layer flight) imports sil.run (layer commands)"),
    "private name": ("zz_bad.py", "from .flight.lib import _check_mirrors\n",
                     "imports the private name _check_mirrors of sil.flight.lib"),
    "private attribute": ("zz_bad.py", "from .flight import lib\nX = lib._LIBS\n",
                          "uses the private name _LIBS of sil.flight.lib"),
    "function-local import": ("zz_bad.py", "def f():\n    from .sim import geometry\n    return geometry\n",
                              "function-local import of sil.sim.geometry"),
}


@pytest.mark.parametrize("kind", sorted(VIOLATIONS))
def test_deliberate_violation_fails_make_check(kind, tmp_path):
    rel, src, want = VIOLATIONS[kind]
    pkg = tmp_path / "sil"
    shutil.copytree(ROOT / "sil", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / rel).write_text(src)
    r = _make_check_sil(pkg)
    assert r.returncode != 0, r.stdout
    assert want in r.stdout, r.stdout
    assert "1 violations" in r.stdout or "2 violations" in r.stdout


def test_optional_heavy_dependency_may_be_local(tmp_path):
    pkg = tmp_path / "sil"
    shutil.copytree(ROOT / "sil", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "zz_ok.py").write_text("def f():\n    import matplotlib\n    return matplotlib\n")
    r = _make_check_sil(pkg)
    assert r.returncode == 0, r.stdout
