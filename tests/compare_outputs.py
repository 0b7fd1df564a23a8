"""Compare the harness's outputs with the reference outputs recorded before the issue-17 restructure.

    python tests/compare_outputs.py [--only demo-lunar,demo-gantry,campaign] [--work DIR] [--keep]
    make compare-outputs

The references (tests/reference/sil17/) were first written by main's code at 8613952, before the
issue-17 restructure; the restructured harness gave them exactly with that commit's libhda.so and
hda_fsw (HDA_LIB, HDA_FSW pointing at its build: "outputs equal to the reference", demos, campaign and
fault runs). Issue 14's split of a frame over parts (session 6) changes the library's results (the outlier
test reads the map as it stood before the frame; registration's sums are taken in 16 blocks), so they
were written again with --record from that library. The command lines:

    python -m sil demo --kind lunar  --link serial --out DIR/demo-lunar     (make demo)
    python -m sil demo --kind gantry --link serial --out DIR/demo-gantry    (make demo-gantry)
    python -m sil campaign --kind lunar --runs 3 --seed 7 --small --workers 1 --quiet --out DIR/campaign

and, for the fault-injecting adapter, six fault runs (faults/specs.txt: link, spec) on a small scenario:

    python -m sil scenario --kind lunar --seed 3 --stride 50 --cols 48 --rows 48 --fov 3.0
                           --set grid_rows=192 --set grid_cols=192 --set grid_cell=0.1 --out DIR/small.npz
    python -m sil run --scenario DIR/small.npz --link LINK --faults SPEC --no-figures --out DIR/faults-N

Optional (--only pil, about 4 min; needs qemu-system-aarch64 and make pil): the default lunar scenario
through the bare-metal image, its metrics and AArch64 instruction counts:

    python -m sil run --scenario DIR/demo-lunar/lunar-seed1.npz --link pil --no-figures --out DIR/pil

This script runs the same command lines with the code of this tree and compares every figure of
metrics.json, of each campaign run's runs/NNN.json and of the campaign's summary.json with the
reference, exactly (the runs are deterministic: the same inputs give bit-identical outputs). What is
not a figure of the run is left out: wall-clock times and rates (time_*, frames_per_s,
wall_time_*, mean_time_per_run_s, uptime_ms), the paths of the files and whether the resolution bound came
from its cache (cache_hit). The top-level keys added by issue 15 item 5 (ADDED_KEYS: resolution_bound,
class_detection, operating_curve, operating_curve_error, figures; session 7: site_clearance_m, top_site_clearance_m)
are not differences when a reference
predates them; everything else, in them too once recorded, is compared. The maps of the two demos (maps.npz: dem,
dem_raw, confidence, class, safe and the poses) are compared by their SHA-256.

Exit status 0 when everything is equal; otherwise every difference is printed.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
REF = REPO / "tests" / "reference" / "sil17"
CAMPAIGN_ARGS = ["--kind", "lunar", "--runs", "3", "--seed", "7", "--small", "--workers", "1", "--quiet"]
CAMPAIGN_REF = REF / "campaign-lunar-small-s7"

# keys that are not figures of the run: times, rates, file paths, whether the resolution bound came from
# its cache (the same figures either way: tests/python/test_run_report.py)
IGNORED_KEYS = {"frames_per_s", "uptime_ms", "path", "mean_time_per_run_s", "cache_hit"}
IGNORED_PREFIXES = ("time_", "wall_time_")
# top-level keys of metrics.json added after the references were recorded (issue 15 item 5: the resolution
# bound, the per-class detection, the operating curve, the list of figures): a reference without them is
# not a difference; when a reference has them they are compared like every other key. Nothing else is
# tolerated, so no existing figure can change unseen.
ADDED_KEYS = {"resolution_bound", "class_detection", "operating_curve", "operating_curve_error", "figures",
              "site_clearance_m", "top_site_clearance_m"}


def ignored(key: str) -> bool:
    return key in IGNORED_KEYS or key.startswith(IGNORED_PREFIXES)


def diff(ref, new, where="") -> list:
    """Every difference between two JSON values (ignored keys left out), as 'where: ref != new' lines."""
    out = []
    if isinstance(ref, dict) and isinstance(new, dict):
        for k in sorted(set(ref) | set(new)):
            if ignored(k):
                continue
            w = f"{where}.{k}" if where else k
            if k not in new:
                out.append(f"{w}: missing in the new output")
            elif k not in ref:
                if not (where == "" and k in ADDED_KEYS):
                    out.append(f"{w}: not in the reference")
            else:
                out += diff(ref[k], new[k], w)
        return out
    if isinstance(ref, list) and isinstance(new, list):
        if len(ref) != len(new):
            return [f"{where}: {len(ref)} items != {len(new)}"]
        for i, (a, b) in enumerate(zip(ref, new)):
            out += diff(a, b, f"{where}[{i}]")
        return out
    same = ref == new or (isinstance(ref, float) and isinstance(new, float) and math.isnan(ref) and math.isnan(new))
    if not same or type(ref) is not type(new):
        out.append(f"{where}: {ref!r} != {new!r}")
    return out


RECORD = False  # --record: write the new outputs as the references instead of comparing


def against(ref_path: Path, new, label: str) -> list:
    """The differences of new against the JSON reference at ref_path; with --record, new is written there."""
    if RECORD:
        ref_path.parent.mkdir(parents=True, exist_ok=True)
        ref_path.write_text(json.dumps(new, indent=2, sort_keys=True) + "\n")
        return []
    return [f"{label} {e}" for e in diff(json.loads(ref_path.read_text()), new)]


def maps_sha256(path: Path) -> dict:
    z = np.load(path)
    return {k: hashlib.sha256(np.ascontiguousarray(z[k]).tobytes()).hexdigest() for k in sorted(z.files)}


def run(cmd: list, env: dict) -> None:
    print("+ python -m sil " + " ".join(cmd), flush=True)
    p = subprocess.run([sys.executable, "-m", "sil", *cmd], cwd=REPO, env=env, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise SystemExit(f"python -m sil {cmd[0]} failed (exit {p.returncode})")


def check_demo(kind: str, work: Path, env: dict) -> list:
    out = work / f"demo-{kind}"
    run(["demo", "--kind", kind, "--link", "serial", "--out", str(out)], env)
    errs = against(REF / f"demo-{kind}-metrics.json", json.loads((out / "metrics.json").read_text()),
                   f"demo-{kind} metrics.json")
    maps_path = REF / "maps-sha256.json"
    all_maps = json.loads(maps_path.read_text()) if maps_path.exists() else {}
    if RECORD:
        all_maps[f"demo-{kind}"] = maps_sha256(out / "maps.npz")
        maps_path.write_text(json.dumps(all_maps, indent=2, sort_keys=True) + "\n")
        return []
    errs += [f"demo-{kind} maps.npz {e}" for e in diff(all_maps[f"demo-{kind}"], maps_sha256(out / "maps.npz"))]
    return errs


def check_campaign(work: Path, env: dict) -> list:
    out = work / "campaign"
    run(["campaign", *CAMPAIGN_ARGS, "--out", str(out)], env)
    errs = []
    names = ([p.name for p in sorted((out / "runs").glob("*.json"))] + ["summary.json"] if RECORD else
             [p.name for p in sorted(CAMPAIGN_REF.glob("*.json"))])
    for name in names:
        new_path = out / ("summary.json" if name == "summary.json" else f"runs/{name}")
        if not new_path.exists():
            errs.append(f"campaign {new_path.name}: not written")
            continue
        errs += against(CAMPAIGN_REF / name, json.loads(new_path.read_text()), f"campaign {name}")
    return errs


SMALL_SCENARIO = ["scenario", "--kind", "lunar", "--seed", "3", "--stride", "50", "--cols", "48", "--rows", "48",
                  "--fov", "3.0", "--set", "grid_rows=192", "--set", "grid_cols=192", "--set", "grid_cell=0.1",
                  "--quiet"]


def check_faults(work: Path, env: dict) -> list:
    scen = work / "small.npz"
    run([*SMALL_SCENARIO, "--out", str(scen)], env)
    errs = []
    specs = (REF / "faults" / "specs.txt").read_text().splitlines()
    for i, line in enumerate(specs, 1):
        link, spec = line.split(None, 1)
        out = work / f"faults-{i}"
        run(["run", "--scenario", str(scen), "--link", link, "--faults", spec, "--no-figures", "--out", str(out)], env)
        errs += against(REF / "faults" / f"run-{i}-metrics.json", json.loads((out / "metrics.json").read_text()),
                        f"faults run {i} ({link} {spec})")
    return errs


def check_pil(work: Path, env: dict) -> list:
    scen = work / "demo-lunar" / "lunar-seed1.npz"
    if not scen.exists():
        scen.parent.mkdir(parents=True, exist_ok=True)
        run(["scenario", "--kind", "lunar", "--seed", "1", "--quiet", "--out", str(scen)], env)
    out = work / "pil"
    run(["run", "--scenario", str(scen), "--link", "pil", "--no-figures", "--out", str(out)], env)
    return against(REF / "pil-lunar-metrics.json", json.loads((out / "metrics.json").read_text()), "pil metrics.json")


CHECKS = {"demo-lunar": lambda w, e: check_demo("lunar", w, e),
          "demo-gantry": lambda w, e: check_demo("gantry", w, e),
          "campaign": check_campaign,
          "faults": check_faults,
          "pil": check_pil}
DEFAULT = ("demo-lunar", "demo-gantry", "campaign", "faults")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(DEFAULT),
                    help="comma-separated subset of " + ", ".join(CHECKS) + " (default: all but pil)")
    ap.add_argument("--work", default=None, help="output directory (default: a temporary one)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary outputs")
    ap.add_argument("--record", action="store_true",
                    help="write the outputs as the new references (after an intended change of the flight "
                         "software's results; say so in the commit)")
    args = ap.parse_args(argv)
    global RECORD
    RECORD = args.record
    names = [s for s in args.only.split(",") if s]
    bad = [s for s in names if s not in CHECKS]
    if bad:
        ap.error(f"unknown check {bad}")
    env = dict(os.environ)
    env.setdefault("HDA_LIB", str(REPO / "build" / "host" / "libhda.so"))
    env.setdefault("HDA_FSW", str(REPO / "build" / "host" / "hda_fsw"))
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="sil-compare-"))
    work.mkdir(parents=True, exist_ok=True)
    errs = []
    try:
        for name in names:
            e = CHECKS[name](work, env)
            print(f"{name}: {'equal to the reference' if not e else f'{len(e)} differences'}", flush=True)
            errs += e
    finally:
        if not args.work and not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    for e in errs:
        print("DIFF " + e)
    print("outputs equal to the reference" if not errs else f"{len(errs)} differences")
    return 0 if not errs else 1


if __name__ == "__main__":
    sys.exit(main())
