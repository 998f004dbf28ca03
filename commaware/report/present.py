"""How numbers, rules, intervals, tables and verdict summaries read on the report's pages.

Pure functions of the artifacts' values: rounding to meaningful digits, units moved from column
names into headers (``fit_s`` -> ``fit (s)``), a pass rule in words, a claim's interval, and the
one-sentence verdict of a chapter built from its claims.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable, Mapping, Sequence

__all__ = ["fmt", "number", "header", "rule_in_words", "interval", "chapter_summary", "STATUS_ORDER",
           "is_timing_column", "draws_text"]

#: Statuses in the order a reader wants them: what went wrong first.
STATUS_ORDER = ("not reproduced", "fails", "inconclusive", "not computed", "reproduced", "holds")
PASSING = ("reproduced", "holds")

_UNITS = [("_per_s", "1/s"), ("_dbm", "dBm"), ("_db", "dB"), ("_ms", "ms"), ("_km", "km"), ("_mb", "MB"),
          ("_m", "m"), ("_s", "s"), ("_j", "J"), ("_w", "W"), ("_hz", "Hz"), ("_pct", "%")]
_TIMING = re.compile(r"^((time|fit|predict|solve|solve_time|wall|elapsed|runtime|total)(_first)?_s"
                     r"|(median|mean|min|max|q05|q95)_(time|total)(_\w+)?_s"
                     r"|(median_|mean_|min_|q05_)?speed(up|_ratio)(_\w+)?"
                     r"|timing_runs)$")  # timing_runs: how many runs the minimum time took (depends on the times)


def is_timing_column(name: Any) -> bool:
    """A column that carries a measured wall time (``fit_s``, ``time_s``, ...): not byte-reproducible."""
    return isinstance(name, str) and bool(_TIMING.match(name))


def number(x: float) -> str:
    """A float rounded to 4 significant digits, scientific only when very large or very small."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0:
        return "0"
    if abs(x) >= 1e6 or abs(x) < 1e-3:
        return f"{x:.3e}"
    digits = max(0, 3 - int(math.floor(math.log10(abs(x)))))
    text = f"{round(x, digits):.{digits}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return text


def fmt(value: Any) -> str:
    """Any artifact value as short text (lists beyond 8 items are elided with their count)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return number(value)
    if isinstance(value, (list, tuple)):
        if len(value) > 8:
            return "[" + ", ".join(fmt(v) for v in value[:8]) + f", … ({len(value)} values)]"
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    if isinstance(value, dict):
        return ", ".join(f"{k}: {fmt(v)}" for k, v in value.items())
    return str(value)


def header(name: Any) -> str:
    """A column name with its unit suffix as a unit in parentheses (``fit_s`` -> ``fit (s)``)."""
    text = str(name)
    if " " in text or "(" in text:
        return text
    for suffix, unit in _UNITS:
        if text.endswith(suffix) and len(text) > len(suffix):
            return f"{text[: -len(suffix)].replace('_', ' ')} ({unit})"
    return text.replace("_", " ")


def draws_text(n: Any) -> str:
    """How many random draws stand behind a number or a figure (0: deterministic)."""
    if n is None:
        return "draws not stated"
    if int(n) == 0:
        return "deterministic, no random draw"
    return f"{int(n)} draw{'s' if int(n) != 1 else ''}"


_RULE_WORDS = [(r"\bmeasured\b", "ours"), (r"\bpaper\b", "dissertation"), (r"<=", "≤"), (r">=", "≥"),
               (r"!=", "≠"), (r"==", "="), (r"\band\b", "and"), (r"\bor\b", "or")]


def rule_in_words(rule: str, kind: str | None = None) -> str:
    """The pass rule as a reader reads it: ``abs(measured - paper) <= 0.1`` -> ``|ours − dissertation| ≤ 0.1``."""
    if kind == "comparison":
        return rule
    text = str(rule)
    text = re.sub(r"\babs\(([^()]*)\)", r"|\1|", text)
    for pat, rep in _RULE_WORDS:
        text = re.sub(pat, rep, text)
    text = re.sub(r"(?<=\s)-(?=\s)", "−", text)
    if text.strip() == "ours":
        return "the property holds on our solutions (ours is true)"
    return text


def interval(spread: Any) -> str | None:
    """A claim's interval in one short phrase, when its ``spread`` carries one (else None)."""
    if not isinstance(spread, Mapping):
        return None
    for key in spread:
        if isinstance(key, str) and re.fullmatch(r"ci\d+", key):
            lo_hi = spread[key]
            if isinstance(lo_hi, (list, tuple)) and len(lo_hi) == 2:
                return f"{key[2:]} % CI [{fmt(lo_hi[0])}, {fmt(lo_hi[1])}]"
    for lo, hi, label in (("q05", "q95", "5–95 %"), ("q25", "q75", "25–75 %"), ("q10", "q90", "10–90 %"),
                          ("lo", "hi", "range"), ("min", "max", "range")):
        a, b = spread.get(lo), spread.get(hi)
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
            return f"{label} [{fmt(a)}, {fmt(b)}]"
    return None


def _first_sentence(text: str, limit: int = 160) -> str:
    first = re.split(r"(?<=[.;])\s", text.strip(), maxsplit=1)[0].rstrip(".;")
    return first if len(first) <= limit else first[: limit - 1].rstrip() + "…"


def chapter_summary(claims: Sequence[Mapping[str, Any]]) -> str:
    """One sentence built from a chapter's claims: how many pass, and the first reasons why not.

    E.g. ``"11 of 13 pass (9 hold, 2 reproduced); Remark 6 (ch3.x) fails: the threshold ..."``.
    """
    if not claims:
        return "No claims registered for this part."
    n = len(claims)
    counts = {s: sum(c["status"] == s for c in claims) for s in STATUS_ORDER}
    n_pass = counts["holds"] + counts["reproduced"]
    parts = [f"{counts[s]} {'hold' if s == 'holds' and counts[s] != 1 else s}"
             for s in ("holds", "reproduced") if counts[s]]
    text = f"{n_pass} of {n} pass" + (f" ({', '.join(parts)})" if parts else "")
    bad = [c for s in STATUS_ORDER[:4] for c in claims if c["status"] == s]
    computed_bad = [c for c in bad if c["status"] != "not computed"]
    for c in computed_bad[:2]:
        reason = _first_sentence(str(c.get("why") or "the stage recorded no reason"))
        text += f"; {c.get('source') or c['id']} ({c['id']}) {c['status']}: {reason}"
    if len(computed_bad) > 2:
        text += f"; and {len(computed_bad) - 2} more not passing"
    if counts["not computed"]:
        text += f"; {counts['not computed']} not computed"
        if not computed_bad:
            reason = re.sub(r"^not computed:\s*", "", str(bad[0].get("why") or ""))
            text += f" ({_first_sentence(reason, 120)})"
    return text + "."


def counts_by_status(claims: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    """Claims per status, in :data:`STATUS_ORDER`."""
    claims = list(claims)
    return {s: sum(c["status"] == s for c in claims) for s in STATUS_ORDER}
