"""Provenance of every figure, table and claim of the report: computed, never typed.

Three sources, combined per artifact (a figure PNG, a table's CSV, a section or claims JSON):

1. **Snakemake's own job metadata** (``.snakemake/metadata/<urlsafe-b64 of the path>``, written by
   Snakemake for every output of a finished job): the rule that made the artifact, its script
   (the rule's recorded ``code``), and its input files.
2. **The workflow's rules** (:func:`describe_rules`, evaluated when the workflow is parsed and passed
   to the report job as a parameter): for each rule, its script and its ``params`` by name. The
   project's rule is that every config value a script reads comes through ``params:``, so these are
   the config values the artifact used; :func:`config_paths` names the config key each one came
   from (the unique key of the configuration holding that exact value). The library functions are
   read from the script itself (its ``from commaware... import ...`` lines, :func:`script_functions`).
3. **What the section declares** (optional ``rule``, ``functions``, ``config_keys`` of
   :func:`commaware.report.figure` / :func:`commaware.report.table`): a declared value wins; declared
   config keys are resolved against the configuration (a key that does not exist is an error).

Whatever is absent degrades gracefully: without job metadata (e.g. the builder called outside
Snakemake) the panel still shows the artifact's own content hash, its stage and the stage's config
section. Input artifacts are listed with a short sha256 (12 hex digits) of their content, the git
commit is the run's.
"""

from __future__ import annotations

import ast
import base64
import hashlib
import json
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

__all__ = ["describe_rules", "job_metadata", "short_hash", "script_functions", "config_paths",
           "resolve_config_keys", "artifact_provenance"]

#: Input files listed per artifact before the rest is summarised as a count.
MAX_INPUTS = 30


def describe_rules(rules: Iterable[Any]) -> dict[str, dict[str, Any]]:
    """Rule name -> ``{"script": path or None, "params": {name: value}}`` of Snakemake rule objects.

    Called in ``workflow/rules/report.smk`` with ``workflow.rules``. A parameter computed per job
    (a function of the wildcards) is recorded as the text ``"<computed per job>"``; values are made
    JSON-safe (tuples become lists, other objects their ``repr``).
    """
    out: dict[str, dict[str, Any]] = {}
    for rule in rules:
        params: dict[str, Any] = {}
        items = list(rule.params.items()) if hasattr(rule.params, "items") else []
        for name, value in items:
            if name is None or str(name).startswith("_"):
                continue
            params[str(name)] = "<computed per job>" if callable(value) else _jsonable(value)
        script = getattr(rule, "script", None)
        out[str(rule.name)] = {"script": None if script is None else str(script), "params": params}
    return dict(sorted(out.items()))


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (set, frozenset)):  # sorted: a set's order changes with the hash seed
        return sorted((_jsonable(v) for v in value), key=repr)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return repr(value)


def job_metadata(root: str | os.PathLike, path: str) -> dict[str, Any] | None:
    """Snakemake's metadata record of the output ``path`` (relative to ``root``), or None."""
    b64 = base64.urlsafe_b64encode(path.encode()).decode()
    meta_dir = Path(root) / ".snakemake" / "metadata"
    if not meta_dir.is_dir():
        return None
    try:
        max_len = os.pathconf(meta_dir, "PC_NAME_MAX") or 255
    except (OSError, ValueError):
        max_len = 255
    parts = [b64[i: i + max_len - 1] for i in range(0, len(b64), max_len - 1)]
    record = meta_dir.joinpath(*(["@" + s for s in parts[:-1]] + [parts[-1]]))
    if not record.is_file():
        return None
    try:
        return json.loads(record.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


_HASHES: dict[tuple[str, int, int], str] = {}


def short_hash(path: str | os.PathLike) -> str | None:
    """First 12 hex digits of the file's sha256 (None when the file is absent)."""
    p = Path(path)
    try:
        st = p.stat()
    except OSError:
        return None
    if not p.is_file():
        return None
    key = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    if key not in _HASHES:
        h = hashlib.sha256()
        with p.open("rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
        _HASHES[key] = h.hexdigest()[:12]
    return _HASHES[key]


def script_functions(script: str | os.PathLike) -> list[str]:
    """The ``commaware`` functions a workflow script imports (``module.function``), in order."""
    try:
        tree = ast.parse(Path(script).read_text(encoding="utf-8"))
    except (OSError, SyntaxError):
        return []
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("commaware"):
            if node.module == "commaware.runlog":
                continue
            out += [f"{node.module}.{a.name}" for a in node.names]
    return out


def _walk(config: Any, prefix: str = ""):
    if isinstance(config, Mapping):
        for k, v in config.items():
            key = f"{prefix}.{k}" if prefix else str(k)
            yield key, v
            yield from _walk(v, key)


def config_paths(config: Mapping[str, Any], value: Any, under: str | None = None) -> list[str]:
    """Dotted config keys whose value equals ``value`` (searched under the key ``under`` first).

    Used to name the config key a rule parameter came from; a parameter whose value occurs at
    several keys returns all of them (the caller shows none then: ambiguous), a trivially small
    value (bool, None, empty) matches nothing.
    """
    if value is None or isinstance(value, bool) or value in ("", [], {}):
        return []
    norm = _jsonable(value)
    scope = config.get(under) if under and isinstance(config.get(under), Mapping) else None
    for cfg, pre in ((scope, under), (config, "")):
        if cfg is None:
            continue
        hits = [k for k, v in _walk(cfg, pre) if type(_jsonable(v)) is type(norm) and _jsonable(v) == norm]
        if hits:
            return hits
    return []


def resolve_config_keys(config: Mapping[str, Any], keys: Iterable[str], where: str) -> dict[str, Any]:
    """Dotted keys -> their values in ``config``; a key that is not there raises ValueError."""
    out = {}
    for key in keys:
        node: Any = config
        for part in str(key).split("."):
            if not isinstance(node, Mapping) or part not in node:
                raise ValueError(f"{where}: config key {key!r} does not exist in the run's configuration")
            node = node[part]
        out[str(key)] = _jsonable(node)
    return out


def _seed(params: Mapping[str, Any], config_values: Mapping[str, Any], stage_cfg: Any) -> tuple[Any, str] | None:
    for name, v in list(params.items()) + list(config_values.items()):
        if name.split(".")[-1] == "seed" and isinstance(v, int):
            return v, name
        if isinstance(v, Mapping) and isinstance(v.get("seed"), int):
            return v["seed"], f"{name}.seed"
    if isinstance(stage_cfg, Mapping) and isinstance(stage_cfg.get("seed"), int):
        return stage_cfg["seed"], "the stage's seed"
    return None


def artifact_provenance(
    path: str,
    stage: str,
    *,
    root: str | os.PathLike,
    config: Mapping[str, Any],
    rules: Mapping[str, Mapping[str, Any]],
    commit: str,
    declared: Mapping[str, Any] | None = None,
    n_draws: Any = None,
) -> dict[str, Any]:
    """The provenance record of one artifact (see the module docstring for the sources)."""
    declared = dict(declared or {})
    root = Path(root)
    meta = job_metadata(root, path) or {}
    rule = declared.get("rule") or meta.get("rule")
    rinfo = rules.get(rule, {}) if rule else {}
    script = rinfo.get("script")
    if not script and isinstance(meta.get("code"), str):
        script = meta["code"].strip().strip('"').strip("'") or None
    script_rel = None
    if script:
        script_rel = os.path.normpath(os.path.join("workflow", "rules", script)) if script.startswith("..") else script
    functions = list(declared.get("functions") or [])
    if not functions and script_rel:
        functions = script_functions(root / script_rel)
    params = dict(rinfo.get("params", {}))
    param_keys = {}
    for name, value in params.items():
        hits = config_paths(config, value, stage)
        if len(hits) == 1:
            param_keys[name] = hits[0]
    config_values: dict[str, Any] = {}
    if declared.get("config_keys"):
        config_values = resolve_config_keys(config, declared["config_keys"], f"{stage}: {path}")
    inputs = [i for i in meta.get("input", []) if isinstance(i, str)]
    # data artifacts first, then the library code the rule declares (lib(...))
    inputs = sorted(inputs, key=lambda i: (i.startswith("commaware/"), inputs.index(i)))
    listed = [{"path": i, "sha256": short_hash(i if os.path.isabs(i) else root / i)} for i in inputs[:MAX_INPUTS]]
    seed = _seed(params, config_values, config.get(stage))
    source = ("declared by the section" if declared.get("rule") else
              "Snakemake job metadata" if meta else "not recorded (no Snakemake job metadata for this file)")
    return {
        "artifact": path,
        "sha256": short_hash(root / path),
        "stage": stage,
        "rule": rule,
        "rule_source": source,
        "script": script_rel,
        "functions": functions,
        "params": params,
        "param_config_keys": param_keys,
        "config_keys": config_values,
        "stage_config": None if (params or config_values) else config.get(stage),
        "inputs": listed,
        "n_inputs": len(inputs),
        "n_draws": n_draws,
        "seed": None if seed is None else {"value": seed[0], "from": seed[1]},
        "commit": commit,
    }
