"""The registry of the dissertation's checkable claims and their evaluation.

A :class:`Claim` fixes, before anything is run, *what* is measured and the
*pass rule*: a small boolean expression over the names ``measured``,
``paper`` and ``spread`` (e.g. ``"abs(measured - paper) <= 0.1"``,
``"0.9 <= measured <= 0.99"``, ``"measured"`` for a property that must be
true). Stages measure, call :func:`evaluate`, and write their list of results
with :func:`write_stage` to ``results/claims/<stage>.json``; the report
gathers them all.

Three kinds of claim (DESIGN.md, "Claims"):

- ``"property"`` — must hold exactly on our solutions; status ``holds``/``fails``;
- ``"number"`` — a headline number reproduced on channels of the same
  parameters; status ``reproduced``/``not reproduced``; its ``role`` says whether
  the number ``"calibrates"`` (chose a parameter the text omits) or ``"validates"``
  (was never used to choose anything);
- ``"comparison"`` — "A is better than B" over random draws, decided by a paired,
  seeded bootstrap interval (:mod:`commaware.claims.stats`): ``holds`` / ``fails`` /
  ``inconclusive`` (:func:`evaluate_comparison`).

Two statuses apply to every kind: ``inconclusive`` (also a positive verdict that rests
on solves that did not all succeed: ``n_solved < n_total``) and ``not computed`` (a
registered claim whose inputs are absent, :func:`not_computed`). A claim that is
neither ``holds`` nor ``reproduced`` carries a ``why``: the computed explanation.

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

__all__ = ["Claim", "REGISTRY", "evaluate", "evaluate_comparison", "not_computed", "complete", "write_stage",
           "check_rule", "STATUSES", "PASSING", "ROLES"]

STATUSES = ("reproduced", "not reproduced", "holds", "fails", "inconclusive", "not computed")
#: Statuses that need no ``why``.
PASSING = ("reproduced", "holds")
ROLES = ("calibrates", "validates")
_KINDS = ("property", "number", "comparison")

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
    rule: the pass rule, a boolean expression over ``measured``, ``paper``, ``spread``
        (for a ``"comparison"``: the rule in words; the verdict comes from the interval).
    kind: ``"property"``, ``"number"`` or ``"comparison"``.
    paper: the dissertation's value, when it states one.
    unit: unit of ``measured`` and ``paper``.
    role: number claims only: ``"calibrates"`` or ``"validates"`` (the default).
    direction: comparison claims only: ``">"`` (A − B > 0 is claimed) or ``"<"``.
    """

    id: str
    source: str
    statement: str
    rule: str
    kind: str = "property"
    paper: Any = None
    unit: str = ""
    role: str | None = None
    direction: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"claim {self.id}: kind must be one of {_KINDS}, got {self.kind!r}")
        if self.kind == "number":
            if self.role is None:
                object.__setattr__(self, "role", "validates")
            if self.role not in ROLES:
                raise ValueError(f"claim {self.id}: role must be one of {ROLES}, got {self.role!r}")
        elif self.role is not None:
            raise ValueError(f"claim {self.id}: only number claims carry a role")
        if self.kind == "comparison":
            if self.direction not in (">", "<"):
                raise ValueError(f"claim {self.id}: a comparison needs direction '>' or '<', got {self.direction!r}")
        else:
            if self.direction is not None:
                raise ValueError(f"claim {self.id}: only comparison claims carry a direction")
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


def _claim(claim_id: str) -> Claim:
    try:
        return REGISTRY[claim_id]
    except KeyError:
        raise KeyError(f"claim {claim_id!r} is not in the registry (commaware/claims/ch*.py)") from None


def _result(claim: Claim, status: str, measured: Any, spread: Any, details: Mapping[str, Any] | None,
            n_draws: int | None, why: str | None, n_solved: int | None, n_total: int | None) -> dict[str, Any]:
    if (n_solved is None) != (n_total is None):
        raise ValueError(f"claim {claim.id}: give both n_solved and n_total, or neither")
    if n_total is not None and not 0 <= int(n_solved) <= int(n_total):
        raise ValueError(f"claim {claim.id}: n_solved={n_solved} not in [0, n_total={n_total}]")
    reasons = [why] if why else []
    if n_total is not None and int(n_solved) < int(n_total):
        reasons.append(f"only {int(n_solved)} of {int(n_total)} solves succeeded; the other "
                       f"{int(n_total) - int(n_solved)} are counted, not dropped")
        if status in PASSING:
            status = "inconclusive"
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
        "role": claim.role,
        "status": status,
        "n_draws": n_draws,
        "solves": None if n_total is None else {"solved": int(n_solved), "total": int(n_total)},
        "why": " ".join(reasons) if reasons else None,
        "details": to_jsonable(dict(details or {})),
    }


def evaluate(
    claim_id: str,
    measured: Any,
    spread: Any = None,
    details: Mapping[str, Any] | None = None,
    n_draws: int | None = None,
    *,
    why: str | None = None,
    n_solved: int | None = None,
    n_total: int | None = None,
) -> dict[str, Any]:
    """Apply the registered pass rule of ``claim_id`` to a measurement.

    ``spread`` is whatever describes the variation over channel draws (e.g.
    ``{"q25": .., "q75": ..}`` or a standard deviation); ``n_draws`` the number
    of draws behind ``measured``. A measurement that is ``None`` or NaN fails
    its rule (status ``fails``/``not reproduced``), never passes silently.
    ``n_solved``/``n_total``: the solves behind the measurement; a passing verdict on
    fewer than all of them becomes ``inconclusive``. ``why``: the computed explanation
    shown when the claim does not pass.
    """
    claim = _claim(claim_id)
    if claim.kind == "comparison":
        raise ValueError(f"claim {claim_id} is a comparison: use evaluate_comparison")
    invalid = measured is None or (isinstance(measured, float) and math.isnan(measured))
    ok = False if invalid else check_rule(claim.rule, measured, claim.paper, spread, claim.id)
    if claim.kind == "property":
        status = "holds" if ok else "fails"
    else:
        status = "reproduced" if ok else "not reproduced"
    return _result(claim, status, measured, spread, details, n_draws, why, n_solved, n_total)


def evaluate_comparison(
    claim_id: str,
    a,
    b=None,
    *,
    statistic: str = "median",
    seed: int = 0,
    n_boot: int = 10_000,
    details: Mapping[str, Any] | None = None,
    why: str | None = None,
    n_solved: int | None = None,
    n_total: int | None = None,
) -> dict[str, Any]:
    """Decide a ``"comparison"`` claim by the paired bootstrap rule (:func:`stats.paired_bootstrap`).

    ``a``/``b`` are the two methods' values over the same draws (or ``a`` alone, the paired
    differences). ``measured`` is the statistic of ``a - b``; ``spread`` its 95 % interval.
    Pairs with a non-finite side (a failed solve) are counted: unless ``n_solved``/``n_total``
    are given, they become the solve count, so a verdict never rests silently on a subset.
    """
    from .stats import paired_bootstrap

    claim = _claim(claim_id)
    if claim.kind != "comparison":
        raise ValueError(f"claim {claim_id} is a {claim.kind} claim: use evaluate")
    cmp = paired_bootstrap(a, b, statistic=statistic, seed=seed, n_boot=n_boot)
    status = cmp.verdict(claim.direction)
    if n_total is None and cmp.n_dropped:
        n_solved, n_total = cmp.n, cmp.n + cmp.n_dropped
    reasons = [why] if why else []
    if status == "inconclusive" and cmp.n == 0:
        reasons.insert(0, f"no valid pair: all {cmp.n_dropped} draws lack a finite value on one side "
                          "(a failed or non-optimal solve), so nothing was compared")
    elif status == "inconclusive":
        need = cmp.draws_needed()
        reasons.insert(0, f"the paired 95 % interval [{cmp.ci_low:.4g}, {cmp.ci_high:.4g}] of the {statistic} "
                          f"difference contains 0 at {cmp.n} draws"
                          + (f"; about {need} draws would decide it if the estimate stayed at {cmp.estimate:.4g}"
                             if need else "; the estimate is 0, no number of draws decides it"))
    elif status == "fails" and not reasons:
        reasons.append(f"the paired 95 % interval [{cmp.ci_low:.4g}, {cmp.ci_high:.4g}] lies on the other side of 0")
    return _result(claim, status, cmp.estimate, cmp.as_spread(), details, cmp.n, " ".join(reasons) or None,
                   n_solved, n_total)


def not_computed(claim_id: str, reason: str, details: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A registered claim that could not be computed (e.g. the real datasets are absent), with the reason."""
    if not reason:
        raise ValueError(f"claim {claim_id}: a claim that is not computed needs a reason")
    return _result(_claim(claim_id), "not computed", None, None, details, None, reason, None, None)


def complete(results: Iterable[Mapping[str, Any]], reasons: Mapping[str, str] | None = None,
             prefixes: Iterable[str] | None = None) -> list[dict[str, Any]]:
    """Add every registered claim (of the given id ``prefixes``, e.g. ``["ch3."]``) that no result covers,
    as ``not computed``; ``reasons`` maps an id prefix (or id) to the reason (default: no stage computed it)."""
    results = [dict(r) for r in results]
    seen = {r["id"] for r in results}
    reasons = dict(reasons or {})
    for cid in sorted(REGISTRY):
        if cid in seen or (prefixes is not None and not any(cid.startswith(p) for p in prefixes)):
            continue
        reason = next((reasons[k] for k in sorted(reasons, key=len, reverse=True) if cid.startswith(k)),
                      "no stage of this run computed it (its stage is not in the configuration's 'stages')")
        results.append(not_computed(cid, reason))
    return results


def write_stage(path, results: Iterable[Mapping[str, Any]]) -> None:
    """Write one stage's claim results (a list of :func:`evaluate` dicts), atomically."""
    results = list(results)
    for r in results:
        if r.get("status") not in STATUSES:
            raise ValueError(f"claim {r.get('id')}: status {r.get('status')!r} not one of {STATUSES}")
        if r.get("id") not in REGISTRY:
            raise ValueError(f"claim {r.get('id')!r} is not in the registry (commaware/claims/ch*.py)")
    write_json(path, sorted(results, key=lambda r: r["id"]))
