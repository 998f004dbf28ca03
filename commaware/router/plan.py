"""Plan robotic routers on measured maps (ch. 3): where n routers should stand between two nodes.

Chain TX → r_1 → … → r_n → RX (3.10)–(3.11). The first hop is read from the TX's predicted
map (mean Ῡ_dB and variance σ²_dB at the router's cell, Lemma 2), the last from the RX's
map (reciprocity: the map of the RX as a transmitter is the channel from any cell to it);
router-to-router hops have no measurements, so they use the fitted path loss of 2.1 (the
mean of the two links' α_dB and n_PL) with the unconditioned fading variance ξ² + ρ² as
the prediction variance (Prob PL of 3.1). The objective is the fading form (3.37) with the
gamma approximation, SNR = P_C · CNR (CNR in 1/W, P_C in W):

    J(r_1..r_n) = j_first(r_1) + Σ_k h(r_{k+1} − r_k) + j_last(r_n),

each term ln E{1 − 0.2 exp(−cΥ)} of one hop; the router hop h depends only on the
displacement between two cells, so on a regular grid it is one table over the
(2ny − 1) × (2nx − 1) displacements (:class:`_Chain`).

Admissible placements: every router on a cell of ``tx_map`` inside ``rx_map``'s extent, at
least ``min_spacing_m`` from both ends and from every other router, never on the cell of
another router (a zero-length hop is never admissible: the d → 0 limit of Remark 3 counts
it as perfect, which two robots cannot realise).

Searches (``search``):

- ``"global"`` (the default; the planner holds the whole map): one router — the best
  admissible cell of the map, exhaustively (the exhaustive search of (3.37) in 3.5),
  ``status="optimal"``, ``gap = 0``. Several routers — first the chain relaxation below,
  solved exactly by dynamic programming over the chain; when its optimum also keeps the
  routers that are not neighbours in the chain apart, it is admissible and therefore the
  optimum (``status="optimal"``, ``gap = 0``). Otherwise block coordinate ascent: each
  router in turn moves to the best admissible cell of the whole map given the others (the
  exact optimum of its block), rounds until no router moves, from several starts: the
  straight line, the window search's optimum from it (so the global plan is never worse
  than the window search's), the relaxation's optimum repaired from each router that breaks
  the spacing (that router moved first), and ``n_starts − 1`` seeded random admissible
  placements ordered along TX→RX. The best result is polished with pair moves (two
  consecutive routers jointly to their best pair of cells, exact: one step of the dynamic
  programming) alternated with single moves. If its J reaches J* it is proven optimal;
  otherwise ``status="best found, not proven"`` and ``gap`` is measured to the bound.
- ``"window"``: the localized window search of 3.3.3 (the online setting of a robot that
  sees only its neighbourhood), one router at a time from the straight-line placement
  (the routers equally spaced on the TX–RX segment: the optimum of the path-loss-only
  objective (3.14) for equal links, Lemma 5), until no router moves.

The bound: dropping the spacing constraints between routers that are not neighbours in the
chain leaves a chain-structured problem, max over r_1..r_n of the sum above with only
consecutive pairs constrained, which dynamic programming solves exactly:
V_1 = j_first, V_{k+1}(b) = max_a V_k(a) + h(b − a), J* = max_b V_n(b) + j_last(b)
(O((n − 1) N²) for N cells, as (ny, nx, nx) slabs of the displacement table). Every
admissible plan is admissible for the relaxation, so J* ≥ J(plan) and
``ber_bound = 1 − exp(J*)`` is a lower bound on the BER of every admissible plan. It is at
least as tight as relaxing every hop independently (the sum of the per-hop maxima of the
log-success terms), since each term of J* is at most its hop's maximum. ``gap`` is
(BER − ber_bound)/ber_bound: an upper bound on the plan's relative BER excess over the
optimum (exact for one router, where the bound is the optimum).

Cost on a 100 × 100 map (2-core laptop): one router about 10 ms; five routers about 1 s when
the relaxation's optimum is admissible, a few seconds when the multi-start search runs
(``tests/bench_router.py``).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

import numpy as np
import pandas as pd

from ..channel.maps import ChannelMap
from .objectives import c_of_m, log_link_success
from .window import window_cells, window_search

__all__ = ["RelayPlan", "plan_relay", "DEFAULT_M", "DEFAULT_WINDOW_M", "DEFAULT_MAX_ROUNDS", "DEFAULT_SEARCH",
           "SEARCHES", "DEFAULT_MIN_SPACING_M", "DEFAULT_N_STARTS", "DEFAULT_SEED", "RELAY_COLUMNS"]

#: M-QAM constellation size of 3.3.3 (M = 4: c = 1.5/(M − 1) = 0.5 in (3.11)).
DEFAULT_M = 4
#: Window side of the localized search, m (16 m: the "large" window of Figs 3.5–3.6).
DEFAULT_WINDOW_M = 16.0
#: Rounds of the one-router-at-a-time searches (each round moves every router once); ours.
DEFAULT_MAX_ROUNDS = 20
#: The searches: "global" (the whole map, the default) and "window" (3.3.3, the online setting).
SEARCHES = ("global", "window")
DEFAULT_SEARCH = "global"
#: Least distance between two routers, or a router and an end node, m. Ours (the dissertation's routers
#: are points): the centre spacing of two robots of the Pioneer's size (Fig. 3.8, about 0.5 m across)
#: with half a metre of clearance. On a grid coarser than 1 m it only keeps routers on distinct cells.
DEFAULT_MIN_SPACING_M = 1.0
#: Starts of the global block coordinate ascent: the straight line and 9 random placements; ours.
DEFAULT_N_STARTS = 10
#: Seed of the random starts (numpy's default_rng); ours.
DEFAULT_SEED = 0

#: Router placements closer than the spacing by less than this (m) still count as spaced (float round-off).
_SPACING_TOL_M = 1e-9
#: Elements of one (rows, nx, nx) slab of the chain relaxation's dynamic programming step (16 MB of float64).
_SLAB_ELEMENTS = 2**21
_STATUS_OPTIMAL = "optimal"
_STATUS_BEST_FOUND = "best found, not proven"

#: Columns of :meth:`RelayPlan.table` (``plan.csv`` of a relay plan), in order: name -> meaning (unit).
#: One row per router, in chain order from the TX end (the two ends are not robots: see plan.json).
RELAY_COLUMNS = {
    "router": "position in the chain TX -> r_1 -> ... -> r_n -> RX, 1-based",
    "x_m": "x where the router stands, m",
    "y_m": "y where the router stands, m",
    "ber_link_in": "predicted BER of the hop into the router (from TX or the previous router)",
    "ber_link_out": "predicted BER of the hop out of the router (to the next router or RX)",
}


@dataclasses.dataclass(frozen=True)
class RelayPlan:
    """Router positions and the predicted end-to-end BER (1 − E{p_c(RX)}, (3.36)) of a plan.

    Attributes
    ----------
    routers_m: (n, 2) planned router positions, m (r_1 next to the TX).
    straight_m: (n, 2) the straight-line placement (equally spaced on TX–RX, snapped to
        admissible cells), m.
    ber, ber_straight: predicted end-to-end BER of the plan and of the straight line.
    ber_global: one router: BER of the best admissible cell of the map (the optimum of (3.37)
        over the map's cells); None for several routers.
    ber_bound: lower bound on the BER of every admissible plan (the chain relaxation, module
        docstring); the optimum itself for one router.
    link_ber: (n + 1,) predicted BER of each hop of the plan (TX→r_1, …, r_n→RX).
    rounds: rounds of the search that gave the plan (window search; or block coordinate ascent
        from the winning start plus the pair-move rounds); 0 when the plan is the exhaustive or
        relaxation optimum.
    status: "optimal" (proven over the map's cells), "best found, not proven" (global search,
        several routers), "window optimum" (every router stopped at its window's best cell) or
        "not converged" (window search stopped by ``max_rounds`` or a blocked step).
    gap: (ber − ber_bound)/ber_bound, an upper bound on the relative BER excess over the
        optimum; 0 when proven optimal (or when the plan meets the bound), +inf (None in JSON) for
        a bound of exactly 0 that the plan does not meet.
    search: "global" or "window".
    start: the start the plan came from ("best cell", "chain relaxation", "straight line",
        "window optimum", "random k").
    tx_m, rx_m: (2,) end positions, m.
    defaults: the named defaults and settings used.

    Raises
    ------
    None
        No validation (a plain record built by :func:`plan_relay`).
    """

    routers_m: np.ndarray
    straight_m: np.ndarray
    ber: float
    ber_straight: float
    ber_global: float | None
    ber_bound: float
    link_ber: np.ndarray
    rounds: int
    status: str
    gap: float
    search: str
    start: str
    tx_m: np.ndarray
    rx_m: np.ndarray
    defaults: dict

    def as_dict(self) -> dict[str, Any]:
        return {"routers_m": self.routers_m.tolist(), "straight_line_m": self.straight_m.tolist(),
                "ber": self.ber, "ber_straight_line": self.ber_straight, "ber_best_cell": self.ber_global,
                "ber_bound": self.ber_bound, "link_ber": self.link_ber.tolist(), "rounds": self.rounds,
                "status": self.status, "gap": self.gap, "search": self.search, "start": self.start,
                "tx_m": self.tx_m.tolist(), "rx_m": self.rx_m.tolist(), "defaults": self.defaults}

    def table(self) -> pd.DataFrame:
        """Where each router stands (columns :data:`RELAY_COLUMNS`), one row per router."""
        r = np.asarray(self.routers_m, dtype=float).reshape(-1, 2)
        hop = np.asarray(self.link_ber, dtype=float)
        return pd.DataFrame({"router": np.arange(1, r.shape[0] + 1), "x_m": r[:, 0], "y_m": r[:, 1],
                             "ber_link_in": hop[:-1], "ber_link_out": hop[1:]}, columns=list(RELAY_COLUMNS))


def _hop_terms(mean_db, var_db, p_tx_db, c):
    """ln E{1 − 0.2 exp(−cΥ)} (3.37 summand) from CNR mean (dB re 1/W), variance, transmit power (dBW)."""
    snr = 10.0 ** ((np.asarray(mean_db, dtype=float) + p_tx_db) / 10.0)
    return log_link_success(snr, np.sqrt(np.clip(var_db, 0.0, None)), c)


def _relative_gap(ber: float, bound: float) -> float:
    """(ber − bound)/bound, 0 when the plan meets the bound; +inf for a bound of exactly 0."""
    if ber <= bound:
        return 0.0
    return (ber - bound) / bound if bound > 0 else math.inf


class _Chain:
    """(3.37) for ``n`` routers on a regular (ny, nx) grid: the terms, admissibility, the searches.

    j_first, j_last: (ny, nx) log-success of the TX→cell and cell→RX hops; hop: (2ny − 1, 2nx − 1)
    log-success of a router hop by displacement (row i ↔ Δrow = i − (ny − 1), column j ↔
    Δcol = j − (nx − 1)); near: the same table, True where the displacement is shorter than the
    spacing (or zero); ok: (ny, nx) cells admissible for any router (inside both maps, spaced
    from both ends). Cells are flat indices into the (ny, nx) arrays.
    """

    def __init__(self, j_first, j_last, hop, near, ok, n: int):
        self.j_first, self.j_last, self.hop, self.near, self.ok, self.n = j_first, j_last, hop, near, ok, n
        self.ny, self.nx = ok.shape
        self._hop_dp = np.where(near, -np.inf, hop)  # the router hop with the spacing as -inf

    # ------------------------------------------------------------------ terms
    def _slice(self, table, cell):
        """table[displacement from ``cell`` to every cell] as an (ny, nx) view."""
        r, c = divmod(int(cell), self.nx)
        return table[self.ny - 1 - r:2 * self.ny - 1 - r, self.nx - 1 - c:2 * self.nx - 1 - c]

    def hop_between(self, a: int, b: int) -> float:
        (ra, ca), (rb, cb) = divmod(int(a), self.nx), divmod(int(b), self.nx)
        return float(self.hop[rb - ra + self.ny - 1, cb - ca + self.nx - 1])

    def hops(self, cells) -> list[float]:
        """The n + 1 hop terms of a placement."""
        return ([float(self.j_first.flat[cells[0]])] + [self.hop_between(a, b) for a, b in zip(cells[:-1], cells[1:])]
                + [float(self.j_last.flat[cells[-1]])])

    def total(self, cells) -> float:
        """J of (3.37) at a placement (flat cell indices)."""
        return float(sum(self.hops(cells)))

    def admissible(self, k: int, cells) -> np.ndarray:
        """(ny, nx) cells router ``k`` may stand on with the other routers of ``cells`` fixed."""
        ok = self.ok.copy()
        for j, cell in enumerate(cells):
            if j != k:
                ok &= ~self._slice(self.near, cell)
        return ok

    def block(self, k: int, cells) -> tuple[np.ndarray, np.ndarray]:
        """(3.37) as a function of router k's cell, the others fixed, and where it is admissible."""
        obj = (self.j_first if k == 0 else self._slice(self.hop, cells[k - 1])) \
            + (self.j_last if k == self.n - 1 else self._slice(self.hop, cells[k + 1]))
        return obj, self.admissible(k, cells)

    def conflicts(self, cells) -> list[int]:
        """Routers within the spacing of another router (sorted)."""
        out: set[int] = set()
        for j in range(self.n):
            near = self._slice(self.near, cells[j])
            for i in range(j + 1, self.n):
                if near.flat[cells[i]]:
                    out |= {i, j}
        return sorted(out)

    def feasible(self, cells) -> bool:
        """Every router on an admissible cell and no two within the spacing."""
        return all(self.ok.flat[c] for c in cells) and not self.conflicts(cells)

    # ------------------------------------------------------------------ placements
    def snap(self, points_m, pts, what: str) -> list[int]:
        """Admissible cells nearest ``points_m`` (the grid node first, else the nearest admissible cell)."""
        x, y = pts[:self.nx, 0], pts[::self.nx, 1]
        cells: list[int] = []
        for p in points_m:
            ok = self.admissible(len(cells), cells).ravel()
            cell = int(np.argmin(np.abs(y - p[1]))) * self.nx + int(np.argmin(np.abs(x - p[0])))
            if not ok[cell]:
                free = np.flatnonzero(ok)
                if free.size == 0:
                    raise ValueError(f"{what}: no admissible cell for router {len(cells) + 1}: no cell of the map "
                                     f"is min_spacing_m away from both ends and the other routers")
                cell = int(free[np.argmin(np.linalg.norm(pts[free] - p, axis=1))])
            cells.append(cell)
        return cells

    def random_start(self, rng: np.random.Generator, pts, tx, rx, what: str) -> list[int]:
        """n admissible cells drawn uniformly one after the other, ordered along TX→RX."""
        cells: list[int] = []
        for k in range(self.n):
            free = np.flatnonzero(self.admissible(k, cells).ravel())
            if free.size == 0:
                raise ValueError(f"{what}: no admissible cell for router {k + 1} of a random start")
            cells.append(int(free[rng.integers(free.size)]))
        along = (pts[cells] - tx) @ (rx - tx)
        return [cells[i] for i in np.argsort(along, kind="stable")]

    # ------------------------------------------------------------------ searches
    def block_ascent(self, cells, max_rounds: int, first: int = 0) -> tuple[list[int], int, bool]:
        """Each router in turn to the best admissible cell of the whole map (exact per block).

        Rounds visit the routers in the order first, first + 1, …, n − 1, 0, …, first − 1. A router
        whose cell is inadmissible (a start that violates the spacing) always moves; after the first
        round the placement is admissible. Returns (cells, rounds, converged).
        """
        cells = list(cells)
        order = list(range(first, self.n)) + list(range(first))
        rounds, moved = 0, True
        while moved and rounds < max_rounds:
            rounds += 1
            moved = False
            for k in order:
                obj, ok = self.block(k, cells)
                masked = np.where(ok, obj, -np.inf)
                best = int(np.argmax(masked))
                if masked.flat[best] > masked.flat[cells[k]]:
                    cells[k] = best
                    moved = True
        return cells, rounds, not moved

    def window_ascent(self, cells, half_cells: int, max_rounds: int) -> tuple[list[int], int, bool]:
        """The localized window search of 3.3.3, one router at a time; (cells, rounds, converged)."""
        cells = list(cells)
        rounds, moved, converged = 0, True, True
        while moved and rounds < max_rounds:
            rounds += 1
            moved = False
            for k in range(self.n):
                obj, ok = self.block(k, cells)
                path = window_search(obj, divmod(cells[k], self.nx), half_cells, max_steps=self.ny + self.nx, valid=ok)
                converged = converged and path.converged
                r, c = path.final
                if r * self.nx + c != cells[k]:
                    cells[k] = r * self.nx + c
                    moved = True
        return cells, rounds, converged and not moved

    def _dp_step(self, value: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One step of the chain's dynamic programming: max_a value(a) + h(b − a) and its argmax, for every b.

        For each source row a_r, the slab T[Δrow, b_c, a_c] = h[Δrow, b_c − a_c + nx − 1] (a strided
        view of the table, −inf within the spacing) plus value(a_r, ·) is maximised over a_c for every
        target cell at once; rows of −inf are skipped.
        """
        ny, nx = self.ny, self.nx
        # T[i, cb, ca] = hop_dp[i, cb - ca + nx - 1]
        slab = np.lib.stride_tricks.sliding_window_view(self._hop_dp[:, ::-1], nx, axis=1)[:, ::-1, :]
        rows = max(1, min(ny, _SLAB_ELEMENTS // (nx * nx)))
        acc = np.full((ny, nx), -np.inf)
        arg = np.zeros((ny, nx), dtype=np.int64)
        for ra in range(ny):
            src = value[ra]
            if not np.isfinite(src).any():
                continue
            for r0 in range(0, ny, rows):
                r1 = min(ny, r0 + rows)
                g = slab[ny - 1 - ra + r0:ny - 1 - ra + r1] + src  # (rows, nx_b, nx_a)
                am = np.argmax(g, axis=2)
                m = np.take_along_axis(g, am[..., None], axis=2)[..., 0]
                better = m > acc[r0:r1]
                acc[r0:r1][better] = m[better]
                arg[r0:r1][better] = ra * nx + am[better]
        return acc, arg

    def relaxation(self) -> tuple[list[int], float]:
        """Exact optimum of the chain relaxation (module docstring): (cells, J*), by dynamic programming:
        V_1 = j_first, V_{k+1}(b) = max_a V_k(a) + h(b − a), J* = max_b V_n(b) + j_last(b)."""
        value = np.where(self.ok, self.j_first, -np.inf)
        back = []
        for _ in range(self.n - 1):
            acc, arg = self._dp_step(value)
            value = np.where(self.ok, acc, -np.inf)
            back.append(arg)
        final = np.where(self.ok, value + self.j_last, -np.inf)
        end = int(np.argmax(final))
        cells = [end]
        for arg in reversed(back):
            cells.append(int(arg.flat[cells[-1]]))
        return cells[::-1], float(final.flat[end])

    def pair_move(self, k: int, cells) -> bool:
        """Routers k and k + 1 jointly to their best admissible pair of cells, the others fixed (exact:
        one step of the dynamic programming). Moves them and returns True only on a strict improvement."""
        left = self.j_first if k == 0 else self._slice(self.hop, cells[k - 1])
        right = self.j_last if k + 1 == self.n - 1 else self._slice(self.hop, cells[k + 2])
        others = [c for j, c in enumerate(cells) if j not in (k, k + 1)]
        ok = self.admissible(len(others), others)
        acc, arg = self._dp_step(np.where(ok, left, -np.inf))
        final = np.where(ok, acc + right, -np.inf)
        b = int(np.argmax(final))
        a0, b0 = cells[k], cells[k + 1]
        now = left.flat[a0] + self.hop_between(a0, b0) + right.flat[b0] if ok.flat[a0] and ok.flat[b0] else -np.inf
        if not final.flat[b] > now:
            return False
        cells[k], cells[k + 1] = int(arg.flat[b]), b
        return True

    def polish(self, cells, max_rounds: int) -> tuple[list[int], int]:
        """Pair moves of consecutive routers alternated with single-router block ascent until neither
        improves (or ``max_rounds`` rounds); starts from an admissible placement. Returns (cells, rounds)."""
        cells = list(cells)
        rounds = 0
        while rounds < max_rounds:
            rounds += 1
            moved = False
            for k in range(self.n - 1):
                moved = self.pair_move(k, cells) or moved
            if not moved:
                break
            cells, _, _ = self.block_ascent(cells, max_rounds)
        return cells, rounds


def _count(value, name: str, what: str, minimum: int) -> int:
    """An integer >= ``minimum`` (an integral float is accepted, booleans and strings are not)."""
    if (isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real)
            or not float(value).is_integer() or value < minimum):
        raise ValueError(f"{what}: {name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _spacing(value, what: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not (
            math.isfinite(float(value)) and float(value) >= 0):
        raise ValueError(f"{what}: min_spacing_m must be a finite distance >= 0 (m), got {value!r}")
    return float(value)


def _regular_step(axis: np.ndarray, name: str, what: str) -> float:
    step = float(axis[1] - axis[0])
    if not np.allclose(np.diff(axis), step, rtol=1e-6, atol=0.0):
        raise ValueError(f"{what}: the map's {name} axis must be regular (one step), the router-hop table needs it")
    return step


def plan_relay(tx_map: ChannelMap, rx_map: ChannelMap, n_routers: int = 1, *, tx_power_dbm: float | None = None,
               M: int = DEFAULT_M, window_m: float = DEFAULT_WINDOW_M, max_rounds: int = DEFAULT_MAX_ROUNDS,
               search: str = DEFAULT_SEARCH, min_spacing_m: float = DEFAULT_MIN_SPACING_M,
               n_starts: int = DEFAULT_N_STARTS, seed: int = DEFAULT_SEED, what: str = "relay") -> RelayPlan:
    """Plan ``n_routers`` robotic routers between the transmitters of ``tx_map`` and ``rx_map``, maximising (3.37).

    Parameters
    ----------
    tx_map, rx_map : ChannelMap
        Predicted CNR maps (dB re 1/W, Lemma 2) of the two end nodes, in one frame; routers stand
        on the cells of ``tx_map`` (a regular grid) that lie inside ``rx_map``'s extent.
    n_routers : int, default 1
        Number of routers n >= 1.
    tx_power_dbm : float, optional
        Transmit power P_C of every node, dBm (default: the measured transmitter's power in
        ``tx_map``'s metadata, 30 dBm if unknown).
    M : int, default DEFAULT_M = 4
        M-QAM constellation size of 3.3.3; c = 1.5/(M − 1) of (3.11).
    window_m : float, default DEFAULT_WINDOW_M = 16 m
        Side of the square window of the localized search (3.3.3; Figs 3.5–3.6), m. Used by
        ``search="window"`` and, for several routers, by the window-optimum start of the global search.
    max_rounds : int, default DEFAULT_MAX_ROUNDS = 20
        Cap on the rounds of the one-router-at-a-time searches (ours).
    search : {"global", "window"}, default DEFAULT_SEARCH = "global"
        "global": the best plan over the whole map (module docstring: exhaustive for one router,
        the chain relaxation then multi-start block coordinate ascent for several); "window": the
        localized window search of 3.3.3 from the straight line (the online setting).
    min_spacing_m : float, default DEFAULT_MIN_SPACING_M = 1 m
        Least distance between two routers and between a router and an end node, m (>= 0; ours,
        see the constant). Routers never share a cell, whatever its value.
    n_starts : int, default DEFAULT_N_STARTS = 10
        Starts of the global block coordinate ascent: the straight line and ``n_starts − 1`` random
        admissible placements (plus the window optimum and the relaxation's optimum). Only run when
        the relaxation's optimum is not admissible.
    seed : int, default DEFAULT_SEED = 0
        Seed of the random starts (``numpy.random.default_rng``); the plan is deterministic.
    what : str, default "relay"
        Name used in error messages (the workflow passes ``"plan '<name>'"``).

    Returns
    -------
    RelayPlan
        Positions (m), predicted BER of the plan, the straight line and (one router) the best cell,
        the lower bound ``ber_bound``, ``status`` and ``gap`` = (BER − ber_bound)/ber_bound.

    Raises
    ------
    ValueError
        Naming ``what`` and the parameter: n_routers, n_starts or max_rounds not an integer >= 1,
        seed not an integer >= 0, search not "global"/"window", min_spacing_m negative or not
        finite, the two ends at one position, maps that do not overlap, an irregular grid, or no
        admissible cell for a router.
    """
    n = _count(n_routers, "n_routers", what, 1)
    if search not in SEARCHES:
        raise ValueError(f"{what}: search must be one of {', '.join(map(repr, SEARCHES))}, got {search!r}")
    spacing = _spacing(min_spacing_m, what)
    n_starts = _count(n_starts, "n_starts", what, 1)
    seed = _count(seed, "seed", what, 0)
    max_rounds = _count(max_rounds, "max_rounds", what, 1)
    c = c_of_m(M)
    p_dbm = tx_power_dbm if tx_power_dbm is not None else (tx_map.tx_power_dbm if tx_map.tx_power_dbm is not None
                                                           else 30.0)
    p_tx_db = float(p_dbm) - 30.0
    tx, rx = tx_map.tx_m, rx_map.tx_m
    if np.linalg.norm(rx - tx) <= 0:
        raise ValueError(f"{what}: the two ends are at the same position {tx.tolist()}")
    pts = tx_map.points
    valid = rx_map.contains(pts).reshape(tx_map.shape)
    if not valid.any():
        raise ValueError(f"{what}: the maps {tx_map.label} and {rx_map.label} do not overlap (not one frame?)")
    dx, dy = _regular_step(tx_map.x_m, "x", what), _regular_step(tx_map.y_m, "y", what)
    ny, nx = tx_map.shape
    # hop maps on tx_map's grid: TX -> cell and cell -> RX
    mean_rx = np.full(pts.shape[0], -300.0)
    var_rx = np.zeros(pts.shape[0])
    ok = valid.ravel()
    mean_rx[ok], var_rx[ok] = rx_map.sample(pts[ok])
    j_first = _hop_terms(tx_map.mean_db, tx_map.var_db, p_tx_db, c)
    j_last = _hop_terms(mean_rx, var_rx, p_tx_db, c).reshape(ny, nx)
    alpha = 0.5 * (tx_map.params.alpha_db + rx_map.params.alpha_db)
    n_pl = 0.5 * (tx_map.params.n_pl + rx_map.params.n_pl)
    chi2 = 0.5 * (tx_map.params.chi2_db + rx_map.params.chi2_db)
    # router-to-router hop by displacement: fitted path loss, prior variance (Prob PL)
    di = (np.arange(2 * ny - 1) - (ny - 1))[:, None] * dy
    dj = (np.arange(2 * nx - 1) - (nx - 1))[None, :] * dx
    d = np.hypot(di, dj)
    hop = _hop_terms(alpha - 10.0 * n_pl * np.log10(np.maximum(d, 1e-3)), chi2, p_tx_db, c)
    near = (d + _SPACING_TOL_M < spacing) | (d <= _SPACING_TOL_M)
    d_ends = np.minimum(np.linalg.norm(pts - tx, axis=1), np.linalg.norm(pts - rx, axis=1)).reshape(ny, nx)
    admissible = valid & (d_ends + _SPACING_TOL_M >= spacing) & (d_ends > _SPACING_TOL_M)
    if not admissible.any():
        raise ValueError(f"{what}: no cell of the map is min_spacing_m = {spacing:g} m from both ends")
    chain = _Chain(j_first, j_last, hop, near, admissible, n)

    frac = np.arange(1, n + 1) / (n + 1)
    straight = chain.snap(tx[None, :] + frac[:, None] * (rx - tx)[None, :], pts, what)
    half = window_cells(window_m, tx_map.step_m)
    bound_cells, j_bound = chain.relaxation()  # one router: the best admissible cell of the map
    if search == "window":
        cells, rounds, converged = chain.window_ascent(straight, half, max_rounds)
        status, start = ("window optimum" if converged else "not converged"), "straight line"
    elif chain.feasible(bound_cells):  # the relaxation's optimum is admissible: it is the optimum
        cells, rounds, status, start = bound_cells, 0, _STATUS_OPTIMAL, "best cell" if n == 1 else "chain relaxation"
    else:
        cells, rounds, start = _multi_start(chain, straight, bound_cells, half, max_rounds, n_starts, seed,
                                            pts, tx, rx, what)
        # the sums of (3.37) are taken in the dynamic programming's order: J >= J* proves optimality
        status = _STATUS_OPTIMAL if chain.total(cells) >= j_bound else _STATUS_BEST_FOUND
    hops = chain.hops(cells)
    ber, ber_straight = -math.expm1(sum(hops)), -math.expm1(chain.total(straight))
    ber_bound = ber if status == _STATUS_OPTIMAL else -math.expm1(j_bound)
    gap = 0.0 if status == _STATUS_OPTIMAL else _relative_gap(ber, ber_bound)
    defaults = {"M": int(M), "c": c, "tx_power_dbm": float(p_dbm), "search": search, "window_m": float(window_m),
                "max_rounds": max_rounds, "min_spacing_m": spacing, "n_starts": n_starts, "seed": seed,
                "bound": "chain relaxation (spacing of non-consecutive routers dropped), dynamic programming",
                "router_hop_model": {"alpha_db_per_w": alpha, "n_pl": n_pl, "chi2_db": chi2}}
    return RelayPlan(routers_m=pts[cells].copy(), straight_m=pts[straight].copy(), ber=ber, ber_straight=ber_straight,
                     ber_global=ber_bound if n == 1 else None, ber_bound=ber_bound,
                     link_ber=-np.expm1(np.asarray(hops)), rounds=rounds, status=status, gap=gap, search=search,
                     start=start, tx_m=tx.copy(), rx_m=rx.copy(), defaults=defaults)


def _multi_start(chain: _Chain, straight, relaxed, half_cells: int, max_rounds: int, n_starts: int, seed: int,
                 pts, tx, rx, what: str) -> tuple[list[int], int, str]:
    """The global search when the relaxation's optimum breaks the spacing: block coordinate ascent from
    every start, the best result polished with pair moves. Returns (cells, rounds, start label)."""
    window_opt, _, _ = chain.window_ascent(straight, half_cells, max_rounds)
    rng = np.random.default_rng(seed)
    starts = [("straight line", straight, 0), ("window optimum", window_opt, 0)]
    # the relaxation's optimum, repaired from each router that breaks the spacing
    starts += [(f"chain relaxation, router {k + 1} first", relaxed, k) for k in chain.conflicts(relaxed)]
    starts += [(f"random {k}", chain.random_start(rng, pts, tx, rx, what), 0) for k in range(1, n_starts)]
    best_j, cells, rounds, start = -np.inf, list(straight), 0, "straight line"
    for label, cells0, first in starts:
        got, r, _ = chain.block_ascent(cells0, max_rounds, first)
        if not chain.feasible(got):  # a router left without an admissible cell given the others
            continue
        j = chain.total(got)
        if j > best_j:
            best_j, cells, rounds, start = j, got, r, label
    cells, r = chain.polish(cells, max_rounds)
    return cells, rounds + r, start
