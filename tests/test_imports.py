"""No module imports a private (underscore) name from a commaware module.

Every ``.py`` file under ``commaware/`` and ``tests/`` (and the workflow
scripts) is parsed with :mod:`ast`; a ``from <commaware module> import _name``
(absolute or relative) or an attribute access ``<alias>._name`` on an imported
commaware module fails the test.  What a sibling or a test needs is public in
its defining module.  A second test checks that the module-level import graph
of the package (imports outside functions) has no cycle.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "commaware"


def _files():
    for top in ("commaware", "tests", "workflow"):
        base = ROOT / top
        if base.is_dir():
            yield from sorted(p for p in base.rglob("*.py")
                              if ".venv" not in p.parts)


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _resolve(path: Path, module: str | None, level: int) -> str | None:
    """Absolute dotted name of an ``ImportFrom`` target, None if unknown."""
    if level == 0:
        return module
    here = _module_name(path).split(".")
    if not _is_package(path):
        here = here[:-1]
    if level - 1 > len(here):
        return None
    base = here[:len(here) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _is_ours(name: str | None) -> bool:
    return name is not None and (name == PACKAGE or name.startswith(PACKAGE + "."))


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _submodule_exists(dotted: str) -> bool:
    rel = Path(*dotted.split("."))
    return (ROOT / rel.with_suffix(".py")).is_file() or (ROOT / rel / "__init__.py").is_file()


def private_uses(path: Path, source: str | None = None) -> list[str]:
    """``file:line: what`` for each private name taken from a commaware module (``source``: the
    text of ``path``, read when None)."""
    tree = ast.parse(path.read_text() if source is None else source, filename=str(path))
    rel = path.relative_to(ROOT)
    found = []
    module_aliases: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if _is_ours(a.name):
                    module_aliases.add(a.asname or a.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(path, node.module, node.level)
            if not _is_ours(target):
                continue
            for a in node.names:
                if _private(a.name) and not _submodule_exists(f"{target}.{a.name}"):
                    found.append(f"{rel}:{node.lineno}: from {target} import {a.name}")
                elif _submodule_exists(f"{target}.{a.name}"):
                    module_aliases.add(a.asname or a.name)
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and _private(node.attr)):
            chain = []
            v = node.value
            while isinstance(v, ast.Attribute):
                chain.append(v.attr)
                v = v.value
            if isinstance(v, ast.Name) and v.id in module_aliases:
                dotted = ".".join([v.id] + chain[::-1])
                found.append(f"{rel}:{node.lineno}: {dotted}.{node.attr}")
    return found


def _snakemake_files():
    rules = ROOT / "workflow"
    return sorted([*rules.rglob("*.smk"), *rules.glob("Snakefile")]) if rules.is_dir() else []


def private_uses_snakemake(path: Path) -> list[str]:
    """The same check on a Snakefile / .smk file: its top-level ``from commaware ... import`` and
    ``import commaware ...`` lines (Snakemake syntax is not Python, these lines are), then
    ``<alias>._name`` for the modules they import."""
    text = path.read_text()
    lines = [ln if re.match(r"(from|import)\s+commaware\b", ln) and "(" not in ln else "" for ln in text.splitlines()]
    rel = path.relative_to(ROOT)
    found = [f"{rel}:{hit.split(':', 1)[1]}" for hit in private_uses(path.with_suffix(".py"), "\n".join(lines))]
    tree = ast.parse("\n".join(lines))
    aliases = set()
    for node in ast.walk(tree):
        for a in getattr(node, "names", ()):
            target = node.module if isinstance(node, ast.ImportFrom) else None
            if isinstance(node, ast.Import) or _submodule_exists(f"{target}.{a.name}"):
                aliases.add(a.asname or a.name.split(".")[0])
    for alias in sorted(aliases):
        for m in re.finditer(rf"(?<![\w.]){re.escape(alias)}((?:\.\w+)*)\.(_\w+)", text):
            if _private(m.group(2)):
                found.append(f"{rel}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)}")
    return found


def test_no_private_names_across_modules():
    bad = [hit for p in _files() for hit in private_uses(p)]
    bad += [hit for p in _snakemake_files() for hit in private_uses_snakemake(p)]
    assert not bad, "private names used across modules:\n" + "\n".join(bad)


@pytest.mark.parametrize("source, hits", [
    ("from commaware.channel.predict import _tri_solve", 1),
    ("from .predict import _tri_solve, tri_solve", 1),
    ("from ..fixed_path.coopt import (\n    FixedPathProblem,\n    _vec,\n)", 1),
    ("from . import predict as _p\n_p._tri_solve(1, 2)", 1),
    ("import commaware.channel.predict as P\nP._exp_cov", 1),
    ("import commaware.channel.predict\ncommaware.channel.predict._lift_points", 1),
    ("from . import kernels as _kernels\n_kernels.link_design", 0),
    ("from __future__ import annotations\nfrom .predict import __all__, tri_solve", 0),
    ("from numpy import _globals\nimport numpy as np\nnp._NoValue", 0),
    ("class A:\n    def f(self):\n        return self._x", 0),
])
def test_the_check_finds_private_names(source, hits):
    probe = ROOT / PACKAGE / "channel" / "probe_module.py"  # never written: the check reads ``source``
    assert len(private_uses(probe, source)) == hits


def _module_level_imports(node):
    """Import statements run when the module is imported (not in functions, not under TYPE_CHECKING)."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
            yield from (n for c in child.orelse for n in _module_level_imports(ast.Module([c], [])))
            continue
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child
        else:
            yield from _module_level_imports(child)


def import_graph() -> dict[str, set[str]]:
    """commaware module -> the commaware modules it imports at module level."""
    graph: dict[str, set[str]] = {}
    for path in sorted((ROOT / PACKAGE).rglob("*.py")):
        name = _module_name(path)
        deps = graph.setdefault(name, set())
        for node in _module_level_imports(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if _is_ours(a.name))
                continue
            target = _resolve(path, node.module, node.level)
            if not _is_ours(target):
                continue
            subs = [f"{target}.{a.name}" for a in node.names if _submodule_exists(f"{target}.{a.name}")]
            deps.update(subs)
            if len(subs) < len(node.names) or node.module:
                deps.add(target)
        deps.discard(name)
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_import_graph_has_no_cycles():
    cycles = import_cycles(import_graph())
    assert not cycles, "module-level import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)

