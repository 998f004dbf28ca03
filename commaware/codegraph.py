"""The import graph of the commaware sources, read with :mod:`ast` (nothing is imported or run).

The workflow's rules take as code input the import closure of the script they run
(:func:`script_closure`): every commaware module the script imports, directly or through other
modules (imports inside functions included), with the ``__init__`` of every package on the way
(Python executes a package's ``__init__`` before any of its submodules), and the data files
(templates, schemas) that sit in a directory of the closure. An edited module then reruns exactly the
steps whose closure holds it.
"""

from __future__ import annotations

import ast
import functools
import os
from pathlib import Path

__all__ = ["module_file", "module_imports", "import_closure", "script_closure", "DATA_SUFFIXES"]

#: Non-Python files a package reads at run time (templates, schemas), part of its code.
DATA_SUFFIXES = (".yaml", ".html", ".css", ".js")
_PKG = "commaware"


def module_file(root: str | os.PathLike, module: str) -> Path | None:
    """The source file of dotted ``module`` under ``root`` (a package: its ``__init__.py``), or None."""
    base = Path(root, *module.split("."))
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


@functools.lru_cache(maxsize=None)
def _parsed_imports(path: str, mtime_ns: int, module: str) -> tuple[str, ...]:
    tree = ast.parse(Path(path).read_text(encoding="utf-8"), filename=path)
    package = module if _is_package(Path(path)) else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            out.append(target)
            out += [f"{target}.{a.name}" for a in node.names if a.name != "*"]
    return tuple(m for m in dict.fromkeys(out) if m == _PKG or m.startswith(_PKG + "."))


def module_imports(root: str | os.PathLike, module: str) -> list[str]:
    """The commaware modules ``module`` names in its imports (anywhere in the file), as dotted names
    that exist under ``root``; ``from a import b`` counts ``a.b`` when that is a module."""
    path = module_file(root, module)
    if path is None:
        return []
    names = _parsed_imports(str(path), path.stat().st_mtime_ns, module)
    return [m for m in names if module_file(root, m) is not None]


def _with_parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


def import_closure(root: str | os.PathLike, modules) -> list[str]:
    """Every module the dotted ``modules`` import, transitively, with their parent packages (sorted).

    Parameters
    ----------
    root : directory that holds the ``commaware`` package.
    modules : iterable of dotted module names (``"commaware.plans.pipeline"``).

    Returns
    -------
    Sorted dotted names of the modules in the closure.
    """
    seen: set[str] = set()
    todo = [p for m in modules for p in _with_parents(m)]
    while todo:
        m = todo.pop()
        if m in seen or module_file(root, m) is None:
            continue
        seen.add(m)
        for dep in module_imports(root, m):
            todo += [p for p in _with_parents(dep) if p not in seen]
    return sorted(seen)


def script_closure(root: str | os.PathLike, script: str | os.PathLike) -> list[str]:
    """The code files a workflow script depends on: the import closure of the commaware modules it
    imports, as paths relative to ``root``, plus the data files (:data:`DATA_SUFFIXES`) in the
    directories of those modules (sorted, unique).

    Parameters
    ----------
    root : the repository root (holds ``commaware/``).
    script : path of the script (absolute, or relative to ``root``).

    Returns
    -------
    Sorted relative paths (``commaware/...``).
    """
    root = Path(root)
    spath = Path(script) if Path(script).is_absolute() else root / script
    tree = ast.parse(spath.read_text(encoding="utf-8"), filename=str(spath))
    direct = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            direct += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            direct += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
    direct = [m for m in direct if (m == _PKG or m.startswith(_PKG + ".")) and module_file(root, m) is not None]
    files = [module_file(root, m) for m in import_closure(root, direct)]
    dirs = sorted({f.parent for f in files})
    data = [p for d in dirs for p in sorted(d.iterdir()) if p.suffix in DATA_SUFFIXES and p.is_file()]
    for d in dirs:  # templates/ and schemas/ subfolders of a package in the closure
        for sub in sorted(q for q in d.iterdir() if q.is_dir() and not (q / "__init__.py").exists()):
            data += [p for p in sorted(sub.rglob("*")) if p.suffix in DATA_SUFFIXES and p.is_file()]
    return sorted({os.path.relpath(p, root) for p in [*files, *data]})
