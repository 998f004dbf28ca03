"""Public contracts: numpydoc Parameters / Returns / Raises on the public callables.

``COMPLETE`` lists the packages whose whole ``__all__`` is documented: every function has the
three sections (Parameters left out only for a method with no argument but ``self``); every
class has Parameters (or Attributes) and Raises.  ``REQUIRED`` lists the
planners and the channel-map API, which must have them wherever their package stands.
"""

from __future__ import annotations

import importlib
import inspect

import pytest

COMPLETE = [
    "commaware.comm",
    "commaware.motion",
    "commaware.plans",
    "commaware.fixed_path",
    "commaware.site_visit",
    "commaware.channel",
    "commaware.router",
    "commaware.clustering",
]

REQUIRED = [
    "commaware.router:plan_relay",
    "commaware.fixed_path:plan_drive",
    "commaware.site_visit:plan_visit",
    "commaware.clustering:plan_collect",
    "commaware.channel:predict_map",
    "commaware.channel:load_map",
    "commaware.channel:fit_lemma1",
    "commaware.channel:fit_ml",
    "commaware.channel:fit_fast",
    "commaware.channel:read_campaign",
    "commaware.channel:make_grid",
    "commaware.channel:ChannelPredictor.predict",
    "commaware.channel:ChannelPredictor.from_samples",
    "commaware.channel:ChannelMap",
    "commaware.channel:ChannelMap.from_db",
    "commaware.channel:ChannelMap.shifted",
    "commaware.channel:ChannelMap.contains",
    "commaware.channel:ChannelMap.check_inside",
    "commaware.channel:ChannelMap.sample",
    "commaware.channel:ChannelMap.einv_w",
    "commaware.channel:ChannelMap.pathloss_db",
    "commaware.channel:ChannelMap.fit_checks",
    "commaware.channel:ChannelMap.describe",
]


def _sections(obj) -> set[str]:
    doc = inspect.getdoc(obj) or ""
    lines = doc.splitlines()
    return {lines[i].strip() for i in range(len(lines) - 1)
            if lines[i].strip() and set(lines[i + 1].strip()) == {"-"}
            and len(lines[i + 1].strip()) >= len(lines[i].strip())}


def _missing(obj) -> list[str]:
    s = _sections(obj)
    if inspect.isclass(obj):
        need = [] if s & {"Parameters", "Attributes"} else ["Parameters or Attributes"]
        return need + ([] if "Raises" in s else ["Raises"])
    need = ("Parameters", "Returns", "Raises") if _takes_arguments(obj) else ("Returns", "Raises")
    return [k for k in need if k not in s]


def _takes_arguments(func) -> bool:
    """False for a method of no argument but ``self``/``cls`` (numpydoc leaves Parameters out)."""
    try:
        params = list(inspect.signature(func).parameters)
    except (TypeError, ValueError):
        return True
    return bool([p for p in params if p not in ("self", "cls")])


def _resolve(spec: str):
    mod, _, path = spec.partition(":")
    obj = importlib.import_module(mod)
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def _complete_items():
    out = []
    for mod in COMPLETE:
        m = importlib.import_module(mod)
        for name in m.__all__:
            if callable(getattr(m, name)):
                out.append(f"{mod}:{name}")
    return out


@pytest.mark.parametrize("spec", _complete_items())
def test_complete_package_contract(spec):
    assert _missing(_resolve(spec)) == [], f"{spec}: docstring lacks {_missing(_resolve(spec))}"


@pytest.mark.parametrize("spec", REQUIRED)
def test_planner_and_map_contract(spec):
    assert _missing(_resolve(spec)) == [], f"{spec}: docstring lacks {_missing(_resolve(spec))}"


@pytest.mark.parametrize("spec", ["commaware.router:plan_relay", "commaware.fixed_path:plan_drive",
                                  "commaware.site_visit:plan_visit", "commaware.clustering:plan_collect"])
def test_planner_defaults_are_cited(spec):
    """Every defaulted parameter of a planner has its own entry saying its default (or "optional")."""
    obj = _resolve(spec)
    doc = inspect.getdoc(obj)
    params = doc.split("Parameters\n----------", 1)[1].split("Returns\n-------", 1)[0]
    heads = {}
    for line in params.splitlines():
        if line and not line.startswith(" ") and " : " in line:
            names, typ = line.split(" : ", 1)
            for n in names.split(","):
                heads[n.strip()] = typ
    for name, par in inspect.signature(obj).parameters.items():
        if par.default is not inspect.Parameter.empty:
            assert name in heads, f"{spec}: {name!r} has no Parameters entry"
            assert "default" in heads[name] or "optional" in heads[name], \
                f"{spec}: the entry of {name!r} does not state its default"
