"""The ``plans`` config section: which plans run, on which campaigns (checked at DAG-build time)."""

from __future__ import annotations

from typing import Any, Iterable, Mapping

__all__ = ["TASKS", "CHAPTER_OF_TASK", "ONLINE_TASKS", "active_plans", "check_online", "plan_campaigns", "plan_ends"]

#: task -> chapter package whose ``plan`` module solves it.
CHAPTER_OF_TASK = {"relay": "router", "drive": "fixed_path", "visit": "site_visit", "collect": "clustering"}
TASKS = tuple(CHAPTER_OF_TASK)
#: keys a plan of each task must give (collect: ``sensors_m`` or ``layout``).
REQUIRED = {"relay": ("rx",), "drive": ("path_m", "q_bits_per_hz", "t_tot_s"),
            "visit": ("start_m", "q_bits_per_hz", "t_tot_s"), "collect": ()}
#: tasks whose chapter has an online method (``online: true``): drive (4.2, Lemma 18) and visit (5.2.2, (5.29)).
ONLINE_TASKS = ("drive", "visit")


def check_online(name: str, spec: Mapping[str, Any], inputs: Mapping[str, Mapping[str, Any]] | None = None) -> None:
    """Refuse a plan's bad ``online`` keys (ValueError naming the plan and the key).

    Parameters
    ----------
    name : str
        The plan's name (used in messages).
    spec : mapping
        One plan of the config's ``plans`` section (keys ``task``, ``tx`` = {campaign, tx_id},
        ``rx`` for a relay, ...).
    inputs : mapping, optional
        campaign -> its channel-stage inputs; when given, an online plan needs ``inputs[c]['csv']``.

    Returns
    -------
    None

    Raises
    ------
    ValueError
        ``online`` not a boolean; ``online_radius_m`` not a positive finite distance (m);
        ``online: true`` on a task without an online method (relay, collect: only drive (4.2)
        and visit (5.2.2) have one); with ``inputs``, an online plan whose campaign's canonical
        table is missing.
    KeyError
        ``online: true`` on a spec without ``task`` or ``tx.campaign``.
    """
    on = spec.get("online", False)
    if not isinstance(on, bool):
        raise ValueError(f"plan {name!r}: key 'online': must be true or false, got {on!r}")
    if "online_radius_m" in spec:
        r = spec["online_radius_m"]
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not (0 < float(r) < float("inf")):
            raise ValueError(f"plan {name!r}: key 'online_radius_m': must be a positive finite distance (m), got {r!r}")
    if not on:
        return
    if spec["task"] not in ONLINE_TASKS:
        raise ValueError(f"plan {name!r}: key 'online': online re-planning exists for drive (4.2) and visit (5.2.2) "
                         f"plans only, not for a {spec['task']} plan")
    if inputs is not None:
        c = spec["tx"]["campaign"]
        if not (inputs.get(c) or {}).get("csv"):
            raise ValueError(f"plan {name!r}: key 'online': needs the canonical table of campaign {c!r} "
                             f"(inputs[{c!r}]['csv'], results/channel/campaigns/{c}.csv)")


def plan_ends(spec: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """The (key, campaign, tx_id) maps a plan reads: ``tx`` (and ``rx`` for a relay).

    Parameters
    ----------
    spec : mapping
        One plan of the config's ``plans`` section (keys ``task``, ``tx`` = {campaign, tx_id},
        ``rx`` for a relay, ...).

    Returns
    -------
    list of (str, str, str)
        ("tx", campaign, tx_id), then ("rx", campaign, tx_id) for a relay plan.

    Raises
    ------
    KeyError
        ``spec`` without ``task``, ``tx.campaign``/``tx.tx_id`` (or ``rx``'s for a relay).
    """
    ends = [("tx", spec["tx"]["campaign"], spec["tx"]["tx_id"])]
    if spec["task"] == "relay":
        ends.append(("rx", spec["rx"]["campaign"], spec["rx"]["tx_id"]))
    return ends


def plan_campaigns(spec: Mapping[str, Any]) -> list[str]:
    """The campaigns a plan reads (sorted, unique).

    Parameters
    ----------
    spec : mapping
        One plan of the config's ``plans`` section (keys ``task``, ``tx`` = {campaign, tx_id},
        ``rx`` for a relay, ...).

    Returns
    -------
    list of str
        Campaign names of the plan's ends (:func:`plan_ends`), sorted, without repeats.

    Raises
    ------
    KeyError
        ``spec`` without ``task``, ``tx.campaign``/``tx.tx_id`` (or ``rx``'s for a relay).
    """
    return sorted({c for _, c, _ in plan_ends(spec)})


def active_plans(plans: Mapping[str, Mapping[str, Any]], campaigns: Iterable[str],
                 real_present: bool) -> dict[str, dict[str, Any]]:
    """The plans to run: every plan whose campaigns the channel stage knows.

    A plan marked ``real: true`` is skipped when the real datasets are absent; any other plan
    naming an unknown campaign is an error naming the plan and the key.

    Parameters
    ----------
    plans : mapping
        name -> plan spec (the config's ``plans`` section).
    campaigns : iterable of str
        The campaigns the channel stage knows.
    real_present : bool
        Whether the real datasets are present (else ``real: true`` plans are skipped).

    Returns
    -------
    dict
        name -> a copy of its spec, for the plans to run, in name order.

    Raises
    ------
    ValueError
        Naming the plan and the key: an unknown ``task``; a key the task requires missing
        (relay: ``rx``; drive: ``path_m``, ``q_bits_per_hz``, ``t_tot_s``; visit: ``start_m``,
        ``q_bits_per_hz``, ``t_tot_s``; collect: ``sensors_m`` or ``layout``); a bad ``online``
        key (:func:`check_online`); an end on an unknown campaign.
    KeyError
        A spec without ``task`` or ``tx`` (campaign, tx_id).
    """
    known = set(campaigns)
    out = {}
    for name, spec in sorted(plans.items()):
        if spec["task"] not in CHAPTER_OF_TASK:
            raise ValueError(f"plan {name!r}: key 'task': unknown task {spec['task']!r} (known: {', '.join(TASKS)})")
        for key in REQUIRED[spec["task"]]:
            if key not in spec:
                what = "both ends (tx and rx)" if key == "rx" else f"'{key}'"
                raise ValueError(f"plan {name!r}: key '{key}': a {spec['task']} plan needs {what}")
        if spec["task"] == "collect" and not ("sensors_m" in spec or "layout" in spec):
            raise ValueError(f"plan {name!r}: key 'layout': a collect plan needs sensors_m or a layout")
        check_online(name, spec)
        if spec.get("real", False) and not real_present:
            continue
        for key, campaign, _ in plan_ends(spec):
            if campaign not in known:
                raise ValueError(f"plan {name!r}: key '{key}.campaign': unknown campaign {campaign!r} "
                                 f"(known: {', '.join(sorted(known))})")
        out[name] = dict(spec)
    return out
