"""``online: true`` for drive and visit plans: the offline plan executed on a revealed channel, against
the chapter's online method and the plan made knowing that channel in advance (4.2, 5.2.2).

A plan is made offline on the predicted map (Lemma 2 conditioned on the campaign's samples). With
``online: true`` the stage also simulates its execution:

- the channel along the robot's way is *revealed* chunk by chunk (:class:`RevealedChannel`): on a
  simulated campaign, the true field (``results/channel/truth/<c>.npz``: the CNR of the cell a chunk's
  centre falls in, multipath included); on a measured campaign, the link's own reading nearest to the
  chunk's centre when one lies within ``online_radius_m`` (default: one map cell), else the predicted
  mean CNR there (so that the revealed channel is a fixed field on which all three energies are taken);
- the map is conditioned on everything measured so far (:class:`MapConditioner`: Lemma 2, (2.2)-(2.3),
  on the campaign's samples plus the robot's chunks, at the map's fitted parameters, exact or local
  kriging as the channel stage chose by the number of samples), and the rest of the task is re-planned
  by the chapter's online method: :mod:`commaware.fixed_path.replan` ((4.2) re-solved at every
  sub-trajectory, the stop placed by Lemma 18) or :mod:`commaware.site_visit.replan` (the fixed-order LP
  of (5.26) re-solved after every POI, the online LP (5.29) along every sub-route).

plan.json's ``online`` block gives three energies on the revealed channel, with their comm/motion
splits: ``offline_j`` (the plan as written, executed), ``online_j`` (the re-planned execution) and
``hindsight_j`` (the plan made with the whole revealed channel known in advance: a lower bound of
both, the exact optimum of the chapter's problem on the revealed chunks, for a visit on the planned
route), the number of re-plans and their rule, and what was delivered. The online execution sends all
bits within t_tot_s by construction; a shortfall beyond round-off stops the plan with an error naming
it (never a silent drop).
"""

from __future__ import annotations

import dataclasses
import logging
from typing import Any, Mapping, Sequence

import numpy as np

from .. import io
from ..channel.maps import ChannelMap
from ..channel.types import ChannelParams, LinkSamples
from .config import ONLINE_TASKS, check_online

log = logging.getLogger(__name__)

__all__ = ["RevealedChannel", "MapConditioner", "campaign_samples", "simulate_execution", "online_block", "online_cell",
           "ONLINE_TASKS", "check_online"]

#: Measurements closer than this to a sample already conditioned on are not added again (m).
DUPLICATE_M = 1e-6


@dataclasses.dataclass(frozen=True, eq=False)
class RevealedChannel:
    """The CNR a robot measures along its way, dB re 1/W.

    Attributes
    ----------
    prior : ChannelMap
        The predicted map the plan was made on (the fallback of a measured campaign).
    truth : ChannelMap or None
        The true field of a simulated campaign (read at the cell each point falls in).
    readings_m : (n, 2) ndarray or None
        Positions of the link's readings (a measured campaign), m.
    readings_db : (n,) ndarray or None
        Their CNR, dB re 1/W.
    radius_m : float
        A reading counts for a point when it lies within this distance, m.
    """

    prior: ChannelMap
    truth: ChannelMap | None = None
    readings_m: np.ndarray | None = None
    readings_db: np.ndarray | None = None
    radius_m: float = 0.0

    @classmethod
    def from_truth(cls, prior: ChannelMap, truth: ChannelMap) -> "RevealedChannel":
        return cls(prior, truth=truth)

    @classmethod
    def from_readings(cls, prior: ChannelMap, samples: LinkSamples, radius_m: float) -> "RevealedChannel":
        """``samples``: the link's readings in the map's unit (dB re 1/W, :func:`campaign_samples`)."""
        return cls(prior, readings_m=np.asarray(samples.q, dtype=float)[:, :2],
                   readings_db=np.asarray(samples.y_db, dtype=float), radius_m=float(radius_m))

    def at(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(CNR dB re 1/W (n,), whether each value is a measurement (n,) bool) at ``points`` (n, 2), m."""
        p = self.prior.check_inside(points, "online: chunk")
        if self.truth is not None:
            t = self.truth
            ix = np.clip(np.rint((p[:, 0] - t.x_m[0]) / (t.x_m[1] - t.x_m[0])).astype(int), 0, t.x_m.size - 1)
            iy = np.clip(np.rint((p[:, 1] - t.y_m[0]) / (t.y_m[1] - t.y_m[0])).astype(int), 0, t.y_m.size - 1)
            return t.mean_db[iy, ix].copy(), np.ones(p.shape[0], dtype=bool)
        from scipy.spatial import cKDTree

        dist, idx = cKDTree(self.readings_m).query(p, k=1)
        hit = dist <= self.radius_m
        return np.where(hit, self.readings_db[np.minimum(idx, self.readings_db.size - 1)],
                        self.prior.sample(p)[0]), hit

    def describe(self, n_chunks: int, n_measured: int) -> dict[str, Any]:
        """JSON-ready: where the values come from, the radius (m; None for a true field) and how many of the
        ``n_chunks`` chunks were measured (a reading or the true field) and how many predicted."""
        if self.truth is not None:
            src = "the true field (results/channel/truth/): the CNR of the cell each chunk centre falls in"
        else:
            src = (f"the campaign's readings: the link's reading nearest to each chunk centre when within "
                   f"{self.radius_m:g} m, else the predicted mean CNR (Lemma 2) there")
        return {"source": src, "radius_m": None if self.truth is not None else self.radius_m,
                "n_chunks": int(n_chunks), "n_measured": int(n_measured),
                "n_predicted": int(n_chunks - n_measured)}


@dataclasses.dataclass(frozen=True, eq=False)
class MapConditioner:
    """Lemma 2 ((2.2)-(2.3)) conditioned on the campaign's samples plus the robot's measurements.

    Attributes
    ----------
    samples : LinkSamples
        The campaign's samples of the link, CNR in dB re 1/W (the map's unit).
    params : ChannelParams
        The map's fitted parameters (dB re 1/W): the measurements enter with the multipath variance ρ².
    predictor : str
        The map's predictor (e.g. "prob_plsh").

    Calling it, ``(points (n, 2), measured_points (M, 2), measured_db (M,))``, returns the predicted mean
    (dB re 1/W) and variance (dB²) at ``points``. A measurement within :data:`DUPLICATE_M` of a sample (or of
    an earlier measurement) is not added again. A campaign of up to
    :data:`commaware.channel.local_predict.EXACT_MAX_M` samples is conditioned exactly (whatever the number of
    measurements added), a larger one by local kriging (:func:`commaware.channel.local_predict.make_predictor`),
    as the channel stage mapped it.
    """

    samples: LinkSamples
    params: ChannelParams
    predictor: str = "prob_plsh"

    def __call__(self, points, measured_points, measured_db) -> tuple[np.ndarray, np.ndarray]:
        from scipy.spatial import cKDTree

        from ..channel.local_predict import EXACT_MAX_M, make_predictor

        q, y = self.samples.q, self.samples.y_db
        d3 = q.shape[1] == 3
        z = float(np.mean(q[:, 2])) if d3 else None
        mq = np.asarray(measured_points, dtype=float).reshape(-1, 2)
        my = np.asarray(measured_db, dtype=float).reshape(-1)
        if mq.shape[0]:
            _, first = np.unique(np.round(mq / DUPLICATE_M).astype(np.int64), axis=0, return_index=True)
            keep = np.sort(first)
            mq, my = mq[keep], my[keep]
            new = cKDTree(q[:, :2]).query(mq, k=1)[0] > DUPLICATE_M
            mq, my = mq[new], my[new]
            if d3:
                mq = np.column_stack([mq, np.full(mq.shape[0], z)])
            q, y = np.vstack([q, mq]), np.r_[y, my]
        exact = q.shape[0] if self.samples.m <= EXACT_MAX_M else EXACT_MAX_M  # decided on the campaign alone
        pred, _ = make_predictor(LinkSamples(q, y, self.samples.q_b, self.samples.name), self.params, exact)
        out = pred.predict(np.asarray(points, dtype=float).reshape(-1, 2), self.predictor,
                           **({"z_m": z} if d3 else {}))
        return np.asarray(out.mean_db, dtype=float), np.asarray(out.var_db, dtype=float)


def campaign_samples(files: Mapping[str, str], m: ChannelMap) -> LinkSamples:
    """The readings of the map's link from the campaign's canonical table ``files["csv"]`` (with
    ``files["meta"]``), in the map's unit: the table's CNR (dB re 1/mW) plus the offset the map's
    fitted intercept carries over the fit's (``files["fit"]``): 30 dB, plus any ``assume`` shift."""
    from ..channel.table import read_campaign

    links = read_campaign(files["csv"], files["meta"]).links()
    if m.tx_id not in links:
        raise ValueError(f"{m.label}: the campaign's table has no reading of {m.tx_id!r}")
    s = links[m.tx_id]
    fit_alpha = io.read_json(files["fit"])["links"][m.tx_id][m.fit_method]["params"]["alpha_db"]
    return LinkSamples(s.q, s.y_db + (m.params.alpha_db - float(fit_alpha)), s.q_b, s.name)


def _reveal(revealed: RevealedChannel, pts: Sequence[np.ndarray]) -> tuple[list[np.ndarray], dict[str, Any]]:
    vals = [revealed.at(p) for p in pts]
    n = sum(len(v[0]) for v in vals)
    return [v[0] for v in vals], revealed.describe(n, sum(int(v[1].sum()) for v in vals))


def _block(off: dict, on: dict, hind: dict, ex, rule: str, period: str, revealed: dict, **extra) -> dict[str, Any]:
    return {"status": "ok", "offline_rule": "the plan as written in plan.csv (rates and times as planned, each stop "
                                            "at the start of its sub-trajectory or sub-route) on the revealed channel",
            "replan_rule": rule, "replan_period": period, "revealed": revealed,
            "offline_j": off["total_j"], "online_j": on["total_j"], "hindsight_j": hind["total_j"],
            "offline": off, "online": on, "hindsight": hind,
            "online_saving_vs_offline": 1.0 - on["total_j"] / off["total_j"] if off["total_j"] > 0 else 0.0,
            "n_replans": int(ex.n_replans), "n_replans_failed": int(ex.n_replans_failed),
            "replan_statuses": list(ex.replan_statuses),
            "on_failed_replan": "the previous schedule of the rest of the task is kept (it was planned for exactly "
                                "the bits and time left) and the re-plan is counted in n_replans_failed",
            **extra}


def _drive(what: str, plan, m: ChannelMap, revealed: RevealedChannel, cond: MapConditioner) -> dict[str, Any]:
    from ..fixed_path import replan as R
    from ..fixed_path.plan import chunk_points

    pts = chunk_points(plan.starts_m, plan.ends_m, m.step_m)
    db, rev = _reveal(revealed, pts)
    off = R.offline_execution(plan, pts, db)
    on = R.online_execution(plan, pts, db, cond)
    R.check_delivery(on, plan.problem, what)
    hs, gap = R.hindsight_solution(plan, pts, db)
    hind = {"comm_j": float(hs.e_comm_j.sum()), "motion_j": float(hs.e_motion_j.sum()), "total_j": hs.total_energy_j}
    p = plan.problem
    return _block(off.energies(), on.energies(), hind, on, R.REPLAN_RULE,
                  f"every sub-trajectory ({p.n} of at most segment_m; the first one is executed as planned)", rev,
                  hindsight_method="(4.2) on the revealed chunks (each chunk its own sub-trajectory)",
                  hindsight_status=hs.status, hindsight_gap=gap,
                  chunks_per_sub_trajectory=[len(c) for c in pts],
                  stop_chunk_offline=off.stop_chunk.tolist(), stop_chunk_online=on.stop_chunk.tolist(),
                  delivery={"bits_per_hz": on.bits_per_hz, "q_bits_per_hz": p.q_bits_per_hz, "time_s": on.time_s,
                            "t_tot_s": p.t_tot_s})


def _visit(what: str, plan, m: ChannelMap, revealed: RevealedChannel, cond: MapConditioner) -> dict[str, Any]:
    from ..site_visit import replan as R
    from ..site_visit.online import online_chunks

    n, pts = online_chunks(*R.route_geometry(plan), m.step_m)
    db, rev = _reveal(revealed, pts)
    off = R.offline_execution(plan, db)
    on = R.online_execution(plan, pts, db, cond)
    R.check_delivery(on, plan, what)
    printed = R.online_execution(plan, pts, db, cond, guard=False)
    hs = R.hindsight_lp(plan, pts, db)
    hind = {"comm_j": hs.comm_energy_j, "motion_j": float(plan.motion_energy_j),
            "total_j": hs.comm_energy_j + float(plan.motion_energy_j)}
    return _block(off.energies(), on.energies(), hind, on, R.REPLAN_RULE,
                  f"after each POI ({len(plan.order) - 1} POIs; the first leg is executed as planned)", rev,
                  hindsight_method="the fixed-order LP of (5.26) on the revealed chunks of the planned route "
                                   "(order and final point kept)",
                  hindsight_status=hs.status, n_ch=R.DEFAULT_N_CH, n_lp_5_29=on.n_lp, n_lp_5_29_failed=on.n_lp_failed,
                  n_lookahead_kept_even_share=on.n_guarded,
                  online_5_29_as_printed=dict(printed.energies(), note=(
                      "the same re-plans with (5.29) as printed (no lookahead): its allocation for the observed "
                      "level is applied even when it leaves the later chunks a costlier rate")),
                  delivery={"bits_per_hz": on.bits_per_hz, "q_bits_per_hz": plan.problem.q_tot_norm,
                            "time_s": on.time_s, "t_tot_s": plan.problem.t_tot_s})


def simulate_execution(plan, channel_map: ChannelMap, revealed: RevealedChannel, conditioner: MapConditioner,
                       what: str = "plan") -> dict[str, Any]:
    """The ``online`` block of an offline drive or visit ``plan`` made on ``channel_map``: the plan executed on
    the ``revealed`` channel as planned, re-planned with the map conditioned by ``conditioner``, and in
    hindsight (module docstring). ``what`` names the plan in errors."""
    fn = {"DrivePlan": _drive, "VisitPlan": _visit}.get(type(plan).__name__)  # no import of the other chapter
    if fn is None:
        raise TypeError(f"{what}: online execution needs a DrivePlan or a VisitPlan, got {type(plan).__name__}")
    return fn(what, plan, channel_map, revealed, conditioner)


def online_block(name: str, spec: Mapping[str, Any], maps: Mapping[str, ChannelMap],
                 truth: Mapping[str, ChannelMap | None], inputs: Mapping[str, Mapping[str, str]], plan) -> dict | None:
    """plan.json's ``online`` block of plan ``name`` (None when the plan is not ``online``).

    ``maps``/``truth``: the plan's maps and true fields (key "tx"); ``inputs[campaign]``: the channel
    stage's files of the campaign, with ``csv``, its canonical table; ``plan``: the offline
    :class:`~commaware.fixed_path.plan.DrivePlan` or :class:`~commaware.site_visit.plan.VisitPlan`.
    """
    check_online(name, spec, inputs)
    if not spec.get("online", False):
        return None
    if not str(getattr(plan, "status", "")).startswith("optimal"):
        return {"status": f"not run: the offline plan is not optimal (status {plan.status})"}
    m = maps["tx"]
    samples = campaign_samples(inputs[spec["tx"]["campaign"]], m)
    cond = MapConditioner(samples, m.params, m.predictor)
    t = truth.get("tx")
    revealed = (RevealedChannel.from_truth(m, t) if t is not None else
                RevealedChannel.from_readings(m, samples, float(spec.get("online_radius_m", m.step_m))))
    block = simulate_execution(plan, m, revealed, cond, f"plan {name!r}")
    log.info("plan %s online: offline %.6g J, online %.6g J, hindsight %.6g J, %d re-plans", name,
             block["offline_j"], block["online_j"], block["hindsight_j"], block["n_replans"])
    return block


def online_cell(doc: Mapping[str, Any]) -> str:
    """The report's cell of a plan.json: offline / online / hindsight energies, or why there are none."""
    o = doc.get("online")
    if not o:
        return "n/a"
    if o.get("status") != "ok":
        return str(o.get("status"))
    return (f"offline {o['offline_j']:.4g} J, online {o['online_j']:.4g} J, hindsight {o['hindsight_j']:.4g} J "
            f"({o['n_replans']} re-plans{', ' + str(o['n_replans_failed']) + ' failed' if o['n_replans_failed'] else ''})")
