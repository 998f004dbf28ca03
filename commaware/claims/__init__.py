"""The registry of the dissertation's checkable claims and their evaluation.

A :class:`Claim` fixes, before anything is run, *what* is measured and the
*pass rule*: a small boolean expression over the names ``measured``,
``paper`` and ``spread`` (e.g. ``"abs(measured - paper) <= 0.1"``,
``"0.9 <= measured <= 0.99"``, ``"measured"`` for a property that must be
true). Stages measure, call :func:`evaluate`, and write their list of results
with :func:`write_stage` to ``results/claims/<stage>.json``; the report
gathers them all.

Two kinds of claim (DESIGN.md, "Claims"):

- ``"property"`` — must hold exactly on our solutions; status ``holds``/``fails``;
- ``"number"`` — a headline number reproduced on channels of the same
  parameters; status ``reproduced``/``not reproduced``.

Chapter registries live in ``commaware/claims/chN.py`` as a module-level list
``CLAIMS``; :data:`REGISTRY` collects them.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import math
import pkgutil
from typing import Any, Iterable, Mapping

from ..io import to_jsonable, write_json

__all__ = ["Claim", "REGISTRY", "evaluate", "write_stage", "check_rule", "STATUSES"]

STATUSES = ("reproduced", "not reproduced", "holds", "fails")

_ALLOWED_NODES = (
    ast.Expression, ast.BoolOp, ast.BinOp, ast.UnaryOp, ast.Compare, ast.Call, ast.Name,
    ast.Load, ast.Constant, ast.And, ast.Or, ast.Not, ast.Add, ast.Sub, ast.Mult, ast.Div,
    ast.Pow, ast.USub, ast.UAdd, ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq,
    ast.Subscript, ast.Tuple, ast.List,
    ast.IfExp, ast.Mod,
)
_FUNCS = {"abs": abs, "min": min, "max": max, "all": all, "any": any, "len": len, "log10": math.log10}


@dataclasses.dataclass(frozen=True)
class Claim:
    """One checkable statement of the dissertation.

    Attributes
    ----------
    id: stable identifier, ``chN.name``.
    source: section, lemma, theorem, figure or equation of the dissertation.
    statement: what the dissertation says, in one sentence.
    rule: the pass rule, a boolean expression over ``measured``, ``paper``, ``spread``.
    kind: ``"property"`` or ``"number"``.
    paper: the dissertation's value, when it states one.
    unit: unit of ``measured`` and ``paper``.
    """

    id: str
    source: str
    statement: str
    rule: str
    kind: str = "property"
    paper: Any = None
    unit: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("property", "number"):
            raise ValueError(f"claim {self.id}: kind must be 'property' or 'number', got {self.kind!r}")
        _parse_rule(self.rule, self.id)


def _parse_rule(rule: str, claim_id: str) -> ast.Expression:
    try:
        tree = ast.parse(rule, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"claim {claim_id}: pass rule {rule!r} is not an expression: {exc}") from exc
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED_NODES):
            raise ValueError(f"claim {claim_id}: pass rule {rule!r} uses {type(node).__name__}")
        if isinstance(node, ast.Name) and node.id not in ("measured", "paper", "spread", *_FUNCS):
            raise ValueError(f"claim {claim_id}: pass rule {rule!r} names unknown {node.id!r}")
    return tree


def check_rule(rule: str, measured: Any, paper: Any = None, spread: Any = None, claim_id: str = "?") -> bool:
    """Evaluate a pass rule safely (no attribute access, no imports)."""
    tree = _parse_rule(rule, claim_id)
    env = {"measured": measured, "paper": paper, "spread": spread, **_FUNCS}
    return bool(eval(compile(tree, f"<rule {claim_id}>", "eval"), {"__builtins__": {}}, env))  # noqa: S307


def _load_registry() -> dict[str, Claim]:
    registry: dict[str, Claim] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if not info.name.startswith("ch"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        for claim in getattr(module, "CLAIMS", []):
            if claim.id in registry:
                raise ValueError(f"duplicate claim id {claim.id!r} in {module.__name__}")
            registry[claim.id] = claim
    return registry


REGISTRY: Mapping[str, Claim] = _load_registry()


def evaluate(
    claim_id: str,
    measured: Any,
    spread: Any = None,
    details: Mapping[str, Any] | None = None,
    n_draws: int | None = None,
) -> dict[str, Any]:
    """Apply the registered pass rule of ``claim_id`` to a measurement.

    ``spread`` is whatever describes the variation over channel draws (e.g.
    ``{"q25": .., "q75": ..}`` or a standard deviation); ``n_draws`` the number
    of draws behind ``measured``. A measurement that is ``None`` or NaN fails
    its rule (status ``fails``/``not reproduced``), never passes silently.
    """
    try:
        claim = REGISTRY[claim_id]
    except KeyError:
        raise KeyError(f"claim {claim_id!r} is not in the registry (commaware/claims/ch*.py)") from None
    invalid = measured is None or (isinstance(measured, float) and math.isnan(measured))
    ok = False if invalid else check_rule(claim.rule, measured, claim.paper, spread, claim.id)
    if claim.kind == "property":
        status = "holds" if ok else "fails"
    else:
        status = "reproduced" if ok else "not reproduced"
    return {
        "id": claim.id,
        "source": claim.source,
        "statement": claim.statement,
        "paper": to_jsonable(claim.paper),
        "measured": to_jsonable(measured),
        "spread": to_jsonable(spread),
        "unit": claim.unit,
        "rule": claim.rule,
        "kind": claim.kind,
        "status": status,
        "n_draws": n_draws,
        "details": to_jsonable(dict(details or {})),
    }


def write_stage(path, results: Iterable[Mapping[str, Any]]) -> None:
    """Write one stage's claim results (a list of :func:`evaluate` dicts), atomically."""
    results = list(results)
    for r in results:
        if r.get("status") not in STATUSES:
            raise ValueError(f"claim {r.get('id')}: status {r.get('status')!r} not one of {STATUSES}")
    write_json(path, sorted(results, key=lambda r: r["id"]))
