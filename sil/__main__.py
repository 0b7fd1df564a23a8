"""Command line: python -m sil SUBCOMMAND ...

Subcommands are modules registered in SUBCOMMANDS (name -> module path).
Each module provides add_arguments(parser) and main(args) -> int. To add
one, write the module and add a line here; a missing module is skipped
(so the registry can list commands still being written).
"""
from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMANDS = {
    "scenario": "sil.sim.scenario",
    "plot": "sil.plots",
    "run": "sil.run",
    "demo": "sil.demo",
    "campaign": "sil.campaign",
    "compare": "sil.compare",
    "bound": "sil.score.bound",
    "record": "sil.record",
}


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m sil", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    for name, modname in SUBCOMMANDS.items():
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as e:
            if e.name == modname:
                continue
            raise
        if not (hasattr(mod, "add_arguments") and hasattr(mod, "main")):
            continue
        doc = (mod.__doc__ or name).strip().splitlines()[0]
        p = sub.add_parser(name, help=doc, description=doc)
        mod.add_arguments(p)
        p.set_defaults(_main=mod.main)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return int(args._main(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
