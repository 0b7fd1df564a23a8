#!/usr/bin/env python3
"""make check: the import rule of the SIL harness (issue 17, docs/architecture.md section 1).

    scripts/check_sil_imports.py [PACKAGE_DIR]      (default: sil)

Layers, each importing only the layers below it:

    commands    sil/*.py (run, campaign, compare, demo, record, plots, runplots, report, __main__)
    sil.score   imports sil.sim          sil.flight   imports sil.sim     (neither imports the other)
    sil.sim     imports no other layer

and, in every module of the package:
  - no import of another module's private name (`from m import _x`, or `m._x` on an imported module);
  - no import inside a function or class, except of an optional heavy dependency (OPTIONAL: plotting,
    the CAN stack, Dask, the comparison peers), which a run that does not use it must not need.

Parses the sources (ast); imports nothing. Prints each violation as FILE:LINE: message and exits 1 if
there is any."""
from __future__ import annotations

import ast
import sys
from pathlib import Path

LAYERS = {"sim": 0, "score": 1, "flight": 1, "commands": 2}
# which layers each layer may import (its own included)
ALLOWED = {"sim": {"sim"}, "score": {"sim", "score"}, "flight": {"sim", "flight"},
           "commands": {"sim", "score", "flight", "commands"}}
# optional heavy dependencies: the only imports allowed inside functions (first component of the module)
OPTIONAL = {"matplotlib", "dask", "small_gicp", "kiss_icp", "can", "isotp", "serial"}
# harness modules that need an optional dependency themselves (python-can)
OPTIONAL_LOCAL = {"sil.flight.link.slcan_fast"}


def layer_of(module: str) -> str | None:
    """Layer of a module of the package (None: not the package's)."""
    parts = module.split(".")
    if parts[0] != "sil":
        return None
    if len(parts) > 1 and parts[1] in ("sim", "score", "flight"):
        return parts[1]
    return "commands"


def module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def resolve(node: ast.ImportFrom, module: str, is_pkg: bool) -> str:
    """Absolute module of a from-import in module."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


class Checker(ast.NodeVisitor):
    def __init__(self, path: Path, module: str, is_pkg: bool, modules: set):
        self.path, self.module, self.is_pkg, self.modules = path, module, is_pkg, modules
        self.layer = layer_of(module)
        self.depth = 0          # function / class nesting
        self.aliases = {}       # local name -> harness module it is bound to
        self.errors = []

    def err(self, node, msg):
        self.errors.append(f"{self.path}:{node.lineno}: {msg}")

    def _target(self, mod: str, node):
        lay = layer_of(mod)
        if lay is not None and lay not in ALLOWED[self.layer]:
            self.err(node, f"{self.module} (layer {self.layer}) imports {mod} (layer {lay}): "
                           f"{self.layer} may import only {', '.join(sorted(ALLOWED[self.layer]))}")

    def _local(self, mods, node):
        if self.depth == 0:
            return
        for mod in mods:
            if mod.split(".")[0] in OPTIONAL or mod in OPTIONAL_LOCAL:
                continue
            self.err(node, f"function-local import of {mod} (only optional heavy dependencies: "
                           f"{', '.join(sorted(OPTIONAL))})")

    def visit_Import(self, node):
        for a in node.names:
            self._target(a.name, node)
            if a.asname and layer_of(a.name):
                self.aliases[a.asname] = a.name
        self._local([a.name for a in node.names], node)

    def visit_ImportFrom(self, node):
        base = resolve(node, self.module, self.is_pkg)
        targets = []
        for a in node.names:
            sub = f"{base}.{a.name}"
            if sub in self.modules:          # from package import module
                targets.append(sub)
                self.aliases[a.asname or a.name] = sub
            else:
                targets.append(base)
                if is_private(a.name) and layer_of(base) is not None and base != self.module:
                    self.err(node, f"imports the private name {a.name} of {base}")
        for t in dict.fromkeys(targets):
            self._target(t, node)
        self._local(list(dict.fromkeys(targets)), node)

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id in self.aliases and is_private(node.attr):
            self.err(node, f"uses the private name {node.attr} of {self.aliases[node.value.id]}")
        self.generic_visit(node)

    def _nested(self, node):
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = visit_Lambda = _nested


def check(root: Path) -> list:
    root = root.resolve()
    files = sorted(root.rglob("*.py"))
    modules = {module_name(f, root) for f in files}
    errors = []
    for f in files:
        mod = module_name(f, root)
        c = Checker(f.relative_to(root.parent), mod, f.name == "__init__.py", modules)
        c.visit(ast.parse(f.read_text(), filename=str(f)))
        errors += c.errors
    return errors


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(argv[0] if argv else "sil")
    if root.name != "sil" or not (root / "__init__.py").exists():
        print(f"check: {root} is not the sil package")
        return 2
    errors = check(root)
    for e in errors:
        print(f"check: {e}")
    n = len(list(root.rglob("*.py")))
    print(f"check: sil imports: {n} modules, {len(errors)} violations of the layer rule" if errors else
          f"check: sil imports: {n} modules follow the layer rule (sim < score, flight < commands), no private "
          "or function-local imports")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
