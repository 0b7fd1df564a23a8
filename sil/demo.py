"""The main job: generate the default scenario, run it over a link, print the metrics table.

python -m sil demo [--kind lunar|gantry] [--seed N] [--link serial|can|inproc|pil] [--out DIR]

The scenario is cached in DIR (regenerated when missing); the run writes
DIR/metrics.json, DIR/report.md and the figures, and prints the table of
the run beside the paper's figures.
"""
from __future__ import annotations

import time
from pathlib import Path

from . import run as runmod
from .report import print_table
from .sim import scenario as scn


def add_arguments(p):
    p.add_argument("--kind", choices=["lunar", "gantry"], default="lunar")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--link", choices=["serial", "can", "inproc", "pil"], default="serial")
    p.add_argument("--out", default=None, help="output directory (default out/demo-KIND)")
    p.add_argument("--realtime", action="store_true", help="pace the frames at the scenario frame rate")


def main(args) -> int:
    out = Path(args.out or f"out/demo-{args.kind}")
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{args.kind}-seed{args.seed}.npz"
    t0 = time.perf_counter()
    sc = scn.load(path) if path.exists() else None
    if sc is not None and sc.meta.get("generator_digest") == scn.generator_digest():
        print(f"scenario: {path} (cached)")
    else:
        print(f"scenario: generating {args.kind} seed {args.seed} -> {path}")
        sc = scn.generate(args.kind, args.seed, progress=True)
        scn.save(sc, path)
        sc = scn.load(path)
    t1 = time.perf_counter()
    m = runmod.run_scenario(sc, link=args.link, out_dir=out, realtime=args.realtime)
    t2 = time.perf_counter()
    print()
    print(f"{args.kind} scenario, seed {args.seed}, {m['frames']} frames over the {args.link} link "
          f"(scenario {t1 - t0:.0f} s, run {t2 - t1:.0f} s)")
    print_table(m)
    print(f"\nmetrics: {out / 'metrics.json'}\nreport:  {out / 'report.md'}")
    for f in m.get("figures", []):
        print(f"figure:  {f}")
    return 0
