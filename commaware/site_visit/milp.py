"""The plain site-visiting MILP (5.26), constraints 1-21, in Pyomo, solved by HiGHS.

This is the formulation as printed (MTZ sub-tour elimination, big-M values T_tot and
Q_tot, free motion times tau_mo >= x l / v_max). It is the reference the exact fast path
(:func:`commaware.site_visit.fast.solve_site_visit`) is checked against. Three details
the printed model leaves implicit are made explicit (each is implied by the text):

- ``V_1 = Q_1``: the robot leaves p_1 with the Q_1 bits it already has on board;
- constraint 4 is imposed per final route (i, j): the bits sent along L_{i,j} cover V_i
  when that route is taken (the printed sum over i, j is read per (i, j));
- there is no route into p_1 (x_{i,1} = 0 is implied by constraints 14-17 and dropped).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .fast import SiteVisitSolution
from .go_or_not import solve_pyomo
from .order_lp import solve_order_lp
from .problem import SiteVisitProblem, trajectory

__all__ = ["build_milp", "solve_site_visit_milp"]


def build_milp(p: SiteVisitProblem):
    """Build the Pyomo model of (5.26) (plain form).

    Parameters
    ----------
    p : SiteVisitProblem
        The (5.26) data (:func:`build_problem`).

    Returns
    -------
    pyomo.environ.ConcreteModel
        The MILP (variables x, y, z, u, t_tr, t_st, t_mo, ...; objective ``obj``, J).

    Raises
    ------
    ImportError
        Pyomo not installed.
    """
    import pyomo.environ as pe

    mdl = pe.ConcreteModel(name="site_visit_5_26")
    m = p.m
    T, v = p.t_tot_s, p.motion.v_max
    r = p.comm.r
    c = p.comm.c
    Lr = list(range(1, r.size))
    K = p.comm.k
    qtot = p.q_tot_norm
    km, k2, k4 = p.motion.kappa_m, p.motion.kappa2, p.motion.kappa4
    arcs = sorted(p.edges)
    sub = [(i, j, k) for (i, j) in arcs for k in range(p.edges[(i, j)].n)]
    fin = [(i, j) for i in range(m) for j in range(len(p.finals[i]))]
    acc = [(i, j, k) for (i, j) in fin for k in range(p.finals[i][j].n_acpt.size)]
    fsub = [(i, j, h) for (i, j) in fin for h in range(int(p.finals[i][j].n_acpt[-1]) + 1)]

    mdl.x = pe.Var(arcs, within=pe.Binary)
    mdl.y = pe.Var(acc, within=pe.Binary)
    mdl.z = pe.Var(range(m), within=pe.Binary)
    mdl.u = pe.Var(range(1, m), within=pe.Integers, bounds=(1, m - 1))  # (5.26) 20, 0-based
    mdl.V = pe.Var(range(m), within=pe.NonNegativeReals)
    mdl.tmo = pe.Var(sub, within=pe.NonNegativeReals)
    mdl.tst = pe.Var(sub, within=pe.NonNegativeReals)
    mdl.ttr = pe.Var(sub, Lr, within=pe.NonNegativeReals)
    mdl.ftr = pe.Var(fsub, Lr, within=pe.NonNegativeReals)
    mdl.fst = pe.Var(acc, within=pe.NonNegativeReals)

    def seg(i, j, k):  # length between N_{k-1} and N_k on L_{i,j}
        fr = p.finals[i][j]
        return float(fr.d_m[int(fr.n_acpt[k - 1]):int(fr.n_acpt[k])].sum())

    mdl.obj = pe.Objective(expr=(
        sum(k2 * p.edges[a].length_m * mdl.x[a] for a in arcs)
        + sum(k4 * mdl.tmo[s] for s in sub)
        + sum(km * seg(i, j, k) * mdl.y[i, j, k] for (i, j, k) in acc if k > 0)
        + sum(c[l] / K * p.edges[(i, j)].einv[k] * mdl.ttr[i, j, k, l] for (i, j, k) in sub for l in Lr)
        + sum(c[l] / K * p.finals[i][j].einv[h] * mdl.ftr[i, j, h, l] for (i, j, h) in fsub for l in Lr)))
    # 1) time budget
    mdl.c1 = pe.Constraint(expr=sum(mdl.tmo[s] + mdl.tst[s] for s in sub)
                           + sum(seg(i, j, k) / v * mdl.y[i, j, k] for (i, j, k) in acc if k > 0)
                           + sum(mdl.fst[a] for a in acc) <= T)

    def sent(i, j):
        return sum(r[l] * mdl.ttr[i, j, k, l] for k in range(p.edges[(i, j)].n) for l in Lr)

    mdl.c2 = pe.Constraint(arcs, rule=lambda M, i, j: sent(i, j) <= M.V[i])
    mdl.c3 = pe.Constraint(arcs, rule=lambda M, i, j: M.V[j] >= M.V[i] - sent(i, j) + p.q_norm[j]
                           + qtot * (M.x[i, j] - 1))
    mdl.c4 = pe.Constraint(fin, rule=lambda M, i, j: sum(
        r[l] * M.ftr[i, j, h, l] for h in range(int(p.finals[i][j].n_acpt[-1]) + 1) for l in Lr)
        >= M.V[i] + qtot * (M.y[i, j, 0] - 1))
    mdl.c5 = pe.Constraint(sub, rule=lambda M, i, j, k: M.tmo[i, j, k] >= p.edges[(i, j)].d_m[k] / v * M.x[i, j])
    mdl.c6 = pe.Constraint(sub, rule=lambda M, i, j, k: sum(M.ttr[i, j, k, l] for l in Lr)
                           <= M.tmo[i, j, k] + M.tst[i, j, k])
    mdl.c7 = pe.Constraint(sub, rule=lambda M, i, j, k: M.tst[i, j, k] <= T * M.x[i, j])
    c8 = [(i, j, k, h) for (i, j, k) in acc if k > 0
          for h in range(int(p.finals[i][j].n_acpt[k - 1]) + 1, int(p.finals[i][j].n_acpt[k]))]
    mdl.c8 = pe.Constraint(c8, rule=lambda M, i, j, k, h: sum(M.ftr[i, j, h, l] for l in Lr)
                           <= p.finals[i][j].d_m[h] / v * M.y[i, j, k])
    c9 = [(i, j, k) for (i, j, k) in acc if k < p.finals[i][j].n_acpt.size - 1]
    mdl.c9 = pe.Constraint(c9, rule=lambda M, i, j, k: sum(M.ftr[i, j, int(p.finals[i][j].n_acpt[k]), l] for l in Lr)
                           <= p.finals[i][j].d_m[int(p.finals[i][j].n_acpt[k])] / v * M.y[i, j, k + 1]
                           + M.fst[i, j, k])
    mdl.c10 = pe.Constraint(fin, rule=lambda M, i, j: sum(
        M.ftr[i, j, int(p.finals[i][j].n_acpt[-1]), l] for l in Lr) <= M.fst[i, j, p.finals[i][j].n_acpt.size - 1])
    mdl.c11 = pe.Constraint(c9, rule=lambda M, i, j, k: M.y[i, j, k] >= M.y[i, j, k + 1])
    mdl.c12 = pe.Constraint(acc, rule=lambda M, i, j, k: M.fst[i, j, k] <= T * M.y[i, j, k])
    mdl.c14 = pe.Constraint(range(1, m), rule=lambda M, j: sum(M.x[i, j] for i in range(m) if i != j) == 1)
    mdl.c15 = pe.Constraint(expr=sum(mdl.x[0, j] for j in range(1, m)) == 1)
    mdl.c16 = pe.Constraint(range(1, m), rule=lambda M, i: M.z[i] + sum(M.x[i, j] for j in range(1, m) if j != i) == 1)
    mdl.c17 = pe.Constraint(expr=sum(mdl.z[i] for i in range(m)) == 1)
    mdl.c18 = pe.Constraint(range(m), rule=lambda M, i: sum(M.y[i, j, 0] for j in range(len(p.finals[i]))) == M.z[i])
    mdl.c19 = pe.Constraint([(i, j) for (i, j) in arcs if i != 0],
                            rule=lambda M, i, j: M.u[i] - M.u[j] + (m - 1) * M.x[i, j] <= m - 2)
    mdl.v1 = pe.Constraint(expr=mdl.V[0] == p.q_norm[0])
    if m >= 2:
        mdl.z[0].fix(0)
    return mdl


def solve_site_visit_milp(p: SiteVisitProblem, solver: str = "appsi_highs", mip_rel_gap: float = 1e-6,
                          time_limit_s: float = 600.0, verbose: bool = False) -> SiteVisitSolution:
    """Solve the plain (5.26) with HiGHS.

    The trajectory and the per-sub-route values are read back from the MILP solution
    (energy = MILP objective).

    Parameters
    ----------
    p : SiteVisitProblem
        The (5.26) data (:func:`build_problem`).
    solver : {"appsi_highs", "highs"}, default "appsi_highs"
        Pyomo interface to HiGHS.
    mip_rel_gap : float, default 1e-6
        Relative MIP gap at which HiGHS stops.
    time_limit_s : float, default 600
        HiGHS time limit, s.
    verbose : bool, default False
        HiGHS' log on the console.

    Returns
    -------
    SiteVisitSolution
        Method "milp_5.26_plain", energies in J, ``gap`` and ``lower_bound`` from HiGHS.

    Raises
    ------
    ValueError
        ``solver`` not "appsi_highs"/"highs".
    RuntimeError
        ("appsi_highs") HiGHS found no feasible solution.
    """
    import pyomo.environ as pe

    t0 = time.perf_counter()
    mdl = build_milp(p)
    status, gap = solve_pyomo(mdl, solver, mip_rel_gap, time_limit_s, verbose)
    elapsed = time.perf_counter() - t0
    m = p.m
    succ = {i: j for (i, j) in mdl.x if pe.value(mdl.x[i, j]) > 0.5}
    order = [0]
    while order[-1] in succ and len(order) < m:
        order.append(succ[order[-1]])
    last = order[-1]
    j_route, k_pos = 0, 0
    for (i, j, k) in mdl.y:
        if i == last and pe.value(mdl.y[i, j, k]) > 0.5 and k >= k_pos:
            j_route, k_pos = j, k
    tr = trajectory(p, order, j_route, k_pos)
    nr = p.comm.r.size - 1
    H = tr.d_m.size
    t_tr = np.zeros((H, nr + 1))
    t_st = np.zeros(H)
    t_mo = np.zeros(H)
    h = 0
    for a in range(len(order) - 1):
        e = p.edges[(order[a], order[a + 1])]
        for k in range(e.n):
            t_tr[h, 1:] = [pe.value(mdl.ttr[order[a], order[a + 1], k, l]) for l in range(1, nr + 1)]
            t_st[h] = pe.value(mdl.tst[order[a], order[a + 1], k])
            t_mo[h] = pe.value(mdl.tmo[order[a], order[a + 1], k])
            h += 1
    fr = p.finals[last][j_route]
    acc_pos = {int(x): q for q, x in enumerate(fr.n_acpt)}
    t_mo[h:] = tr.tau_mo_s[h:]  # final route: (5.26) fixes the motion time at d/v_max
    for hh in range(int(fr.n_acpt[k_pos]) + 1):
        t_tr[h + hh, 1:] = [pe.value(mdl.ftr[last, j_route, hh, l]) for l in range(1, nr + 1)]
        if hh in acc_pos:
            t_st[h + hh] = pe.value(mdl.fst[last, j_route, acc_pos[hh]])
    obj = float(pe.value(mdl.obj))
    comm = float(np.sum(t_tr @ p.comm.c * tr.einv) / p.comm.k)
    bound = obj * (1 - gap) if math.isfinite(gap) else -math.inf
    return SiteVisitSolution(tuple(order), j_route, k_pos, tr, np.clip(t_tr, 0, None), np.clip(t_st, 0, None),
                             obj, comm, obj - comm, status, gap, bound, elapsed, "milp_5.26_plain",
                             t_mo=t_mo)
