"""The fast refined estimator of the channel parameters of (2.1) (:func:`fit_fast`): beta from the
variogram fit (:mod:`.variogram`; when its sill lies beyond the lags it was fitted on, the REML
profile picks between it and a fit on shorter lags), then the spectral / blocked REML for the nugget ratio
rho²/xi² at that beta (:mod:`.spectral_reml`), the drift by GLS; :func:`fit_fast_factor` also
returns Lemma 2's Cholesky factor so that the fit and the predictor share one factorisation.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.linalg import lapack

from .types import ChannelError, ChannelParams, LinkSamples
from .fit_base import (D_MIN_M, ChannelFit, MIN_SAMPLES, check_count, bbox_diameter, exp_corr, pairwise_distances,
                       spatial_setup)
from .spectral_reml import FAST_EIGH_MAX_M, BlockReml, SpectralReml, block_partition
from . import kernels, linalg_kernels
from .variogram import FAST_BETA_GRID, FAST_MAX_BINS, FAST_MIN_BINS, FAST_PAIRS_PER_BIN, FAST_VARIO_WEIGHTS


__all__ = ['FAST_VARIO_MAX_M', 'FAST_BETA_MAX_DIAM', 'FAST_EXACT_MAX_M', 'FAST_MAX_LAG_FRACTION', 'FAST_FULL_MAX_M', 'FAST_LAG_BETAS', 'FAST_TAU_GRID', 'FAST_REML_SUBSAMPLES', 'FAST_SILL_BETAS', 'FAST_SELECT_LAG_FRACTION', 'FAST_SELECT_RATIO', 'FAST_BETA_RULES', 'fit_fast', 'fit_fast_factor', 'fit_fast_core']


#: fit_fast: at most this many samples enter the variogram step (seeded subsample above; m²/2 pairs).
FAST_VARIO_MAX_M = 3000

#: fit_fast: up to this many samples the REML step for tau is exact on all of them; above, a
#: composite REML over spatial blocks of at most this many samples (or one compact subsample).
FAST_EXACT_MAX_M = 128

#: fit_fast: largest variogram lag, as a fraction of the sample diameter.
FAST_MAX_LAG_FRACTION = 0.5

#: fit_fast: when the REML step ran on a subsample, theta_PL and xi² are re-estimated by GLS on all
#: samples (one Cholesky) up to this many samples.
FAST_FULL_MAX_M = 1000

#: fit_fast: second variogram pass over lags up to this many first-pass betas (if shorter).
FAST_LAG_BETAS = 4.0

#: fit_fast: coarse log-tau grid of the REML step over [1e-6, 1e3], refined by bounded Brent.
FAST_TAU_GRID = 8

#: fit_fast: upper bound of the variogram's beta, as a multiple of the sample diameter (the fit_ml bound).
FAST_BETA_MAX_DIAM = 10.0

#: fit_fast(beta_rule="select"): the variogram's beta is checked when FAST_SILL_BETAS x beta (95 %
#: of the exponential sill) exceeds the first pass's largest lag (FAST_MAX_LAG_FRACTION of the diameter) ...
FAST_SILL_BETAS = 3.0

#: ... against a second variogram fit on the lags up to this fraction of the diameter ...
FAST_SELECT_LAG_FRACTION = 1.0 / 3.0

#: ... by the REML profile, when the two betas differ by more than this factor.
FAST_SELECT_RATIO = 1.5

#: fit_fast's rules for beta: "variogram" (the first variogram fit alone, the estimator before the
#: check was added) and "select" (default: the check above).
FAST_BETA_RULES = ("variogram", "select")

#: how fit_fast picks the REML subsample when m > exact_max_m.
FAST_REML_SUBSAMPLES = ("blocks", "compact")


def fit_fast_core(samples, vario_weights="counts", seed=0, vario_max_m=FAST_VARIO_MAX_M, exact_max_m=FAST_EXACT_MAX_M,
                   want_factor=False, reml_subsample="blocks", beta_rule="select"):
    """(ChannelFit, Lemma 2's factor L or None, the design matrix H_Q, L⁻¹ [Y - H_Q theta_PL, H_Q] or None)
    of :func:`fit_fast`: the last one when the full-data GLS already computed it (else None)."""
    if reml_subsample not in FAST_REML_SUBSAMPLES:
        raise ValueError(f"reml_subsample: expected one of {FAST_REML_SUBSAMPLES}, got {reml_subsample!r}")
    if beta_rule not in FAST_BETA_RULES:
        raise ValueError(f"beta_rule: expected one of {FAST_BETA_RULES}, got {beta_rule!r}")
    if vario_weights not in FAST_VARIO_WEIGHTS:
        raise ValueError(f"vario_weights: expected one of {FAST_VARIO_WEIGHTS}, got {vario_weights!r}")
    for nm, v in (("vario_max_m", vario_max_m), ("exact_max_m", exact_max_m)):
        if not (isinstance(v, (int, np.integer)) and v >= MIN_SAMPLES):
            raise ValueError(f"{nm}: must be an integer >= {MIN_SAMPLES}, got {v!r}")
    t0 = time.perf_counter()
    check_count(samples, "the fast fit")
    # ---- 1. H_Q, the diameter and the OLS residuals (Lemma 1's path loss) in one compiled pass: the
    # closed form on the centred regressor (H = [1, x]: the same least-squares fit as lstsq, without its
    # SVD), valid once spatial_setup has refused a constant x
    H, diam, h_lo, h_hi, resid = kernels.fit_setup(samples.q, samples.q_b, samples.y_db, D_MIN_M)
    H, y, name, m, q, diam = spatial_setup(samples, "the fast fit", H, (h_lo, h_hi), diam)
    if not float(resid @ resid) > 0:
        raise ChannelError(f"{name}: the path loss explains the samples exactly (chi² = 0)")
    # ---- 2. variogram beta (seeded subsample of the pairs for large m)
    rng = None  # seeded generator, created on first use (only for subsampling)
    if m > vario_max_m:
        rng = np.random.default_rng(seed)
        vsub = np.sort(rng.permutation(m)[:vario_max_m])
    else:
        vsub = slice(None)
    qv, rv = np.ascontiguousarray(q[vsub]), np.ascontiguousarray(resid[vsub])
    d_pairs, g_pairs = kernels.pair_lags(qv, rv)
    lo_beta, hi_beta = 1e-3 * diam, FAST_BETA_MAX_DIAM * diam
    diam_v = diam if qv.shape[0] == m else bbox_diameter(qv)
    half = FAST_MAX_LAG_FRACTION * diam_v
    # both passes (bins up to half the diameter, fit; bins up to FAST_LAG_BETAS beta, fit) in one compiled call
    beta, v_rho2, v_xi2, v_sse, max_lag, n_pass, lags, gamma, counts = kernels.variogram_passes(
        d_pairs, g_pairs, half, diam_v, math.log(lo_beta), math.log(hi_beta), FAST_LAG_BETAS,
        FAST_PAIRS_PER_BIN, FAST_MIN_BINS, FAST_MAX_BINS, FAST_BETA_GRID, vario_weights == "cressie",
    )
    if n_pass == 0:
        raise ChannelError(f"{name}: fewer than 2 non-empty variogram bins, no spatial correlation to fit")
    beta, v_rho2, v_xi2, v_sse, max_lag, n_pass = float(beta), float(v_rho2), float(v_xi2), float(v_sse), float(max_lag), int(n_pass)
    # ---- 3. REML for tau at that beta: exact up to exact_max_m, block-composite (or compact) above
    def full_corr(b):
        # R_beta on all samples; from the variogram's condensed pair distances when they cover
        # every sample (same distances as cdist, half the exponentials, no second distance pass):
        # then only its upper triangle is filled, which is all that the consumers below read
        # (LAPACK on the Fortran view R.T with lower=1, eigh with UPLO="U", sorted sub-blocks)
        if qv.shape[0] == m:
            return kernels.corr_upper_from_pairs(d_pairs, m, b)
        return exp_corr(pairwise_distances(q), b)

    lb, ub = math.log(1e-6), math.log(1e3)
    compact = None
    if m > exact_max_m and reml_subsample == "compact":  # the exact_max_m samples nearest to a seeded random sample
        if rng is None:
            rng = np.random.default_rng(seed)
        c0 = q[int(rng.integers(m))]
        compact = np.sort(np.argsort(np.sum((q - c0) ** 2, axis=1), kind="stable")[:exact_max_m])
        d_compact = pairwise_distances(q[compact])

    # the spatial blocks of the block-composite REML depend on q only: computed once for every beta tried
    partition = block_partition(q, exact_max_m) if m > exact_max_m and compact is None else None

    def reml_at(b):
        """(REML search result, profile, R or None, REML sample indices) at beta = b."""
        if m <= exact_max_m:
            es, R = np.arange(m), full_corr(b)
            pr = SpectralReml(R, y, H, eig=m <= FAST_EIGH_MAX_M)
        elif compact is None:  # "blocks"
            es, R = np.arange(m), (full_corr(b) if m <= FAST_FULL_MAX_M else None)
            pr = BlockReml(q, y, H, b, exact_max_m, R, partition)
        else:
            es, R = compact, exp_corr(d_compact.copy(), b)
            pr = SpectralReml(R, y[es], H[es], eig=es.size <= FAST_EIGH_MAX_M)
        # the 1-D search over log tau (coarse grid, fine grid, two parabolic steps), compiled
        res = kernels.tau_search(*pr.stacked(), float(pr.m - pr.p), lb, ub, FAST_TAU_GRID)
        return res, pr, R, es

    res, prof, R, esub = reml_at(beta)
    beta_v, n_beta_eval, beta_checked, beta_third = beta, 1, False, math.nan
    if beta_rule == "select" and FAST_SILL_BETAS * beta_v > half and res[6] >= 0:
        # ---- 3b. the variogram's sill lies beyond the lags of its first pass (the exponential model
        # is at 95 % of its sill at 3 beta): its beta is an extrapolation (and no second pass ran:
        # 4 beta > half). A second fit of the same bins, those up to a third of the diameter (the
        # other common rule of thumb, gstools' default); where the two betas differ by more than
        # FAST_SELECT_RATIO, the REML profile of step 3 (the same objective as the tau search, tau
        # profiled) picks between them
        near = lags <= FAST_SELECT_LAG_FRACTION * diam_v
        if int(np.count_nonzero(near)) >= FAST_MIN_BINS:
            beta_third = float(kernels.variogram_fit(lags[near], gamma[near], counts[near], math.log(lo_beta),
                                                     math.log(hi_beta), FAST_BETA_GRID, vario_weights == "cressie")[0])
        if math.isfinite(beta_third) and abs(math.log(beta_third / beta_v)) > math.log(FAST_SELECT_RATIO):
            beta_checked = True
            cand = reml_at(beta_third)
            n_beta_eval += 1
            if cand[0][6] >= 0 and cand[0][1] < res[1]:
                res, prof, R, esub = cand
                beta = beta_third
            # else beta_v stays, with its profile and R (the kernels only read R)
    n_blocks = len(prof.blocks) if isinstance(prof, BlockReml) else 1
    x_t, obj, th0, th1, s2, n_tau_eval, status = res
    if status < 0:
        raise ChannelError(f"{name}: REML profile not finite at any tau (beta = {beta:.4g} m)")
    # how the search ended: "parabolic" (an interior minimum bracketed by finite neighbours and
    # refined), "bound" (the minimum lies at an end of the search interval, the profile decreasing
    # towards it) or "grid" (neither: the search stopped at a fine-grid point it could not refine)
    tau_search = kernels.TAU_SEARCH_STATUS[int(status)]
    theta = (th0, th1)
    n_tau_eval = int(n_tau_eval)
    tau = math.exp(x_t)
    params = ChannelParams(
        alpha_db=float(theta[0]), n_pl=float(theta[1]), xi2_db=float(s2), beta_m=float(beta), rho2_db=float(s2 * tau)
    )
    factor = white = None
    full_gls = m > exact_max_m and m <= FAST_FULL_MAX_M
    if full_gls:
        # tau from the subsample; theta_PL (GLS) and xi² = S / (m - 2) from every sample at
        # (beta, tau): one Cholesky of V = R + tau I, which is also Lemma 2's factor (scaled)
        Rf = R if (R is not None and R.shape[0] == m) else full_corr(beta)
        Rf.flat[:: m + 1] += tau
        # only the upper triangle of the C-ordered Rf is read: the lower one of its Fortran view,
        # factored in place (no copy)
        Lv, info = lapack.dpotrf(Rf.T if Rf.flags.c_contiguous else Rf, lower=1, clean=1, overwrite_a=1)
        if info == 0:
            Zw = linalg_kernels.lower_solve(Lv, np.column_stack([y, H]))  # Lv⁻¹ [y, H] (dpotrf's factor is Fortran-ordered)
            G = Zw.T @ Zw
            # the 2 x 2 GLS normal equations A theta = b in closed form (Cramer; A is PD here)
            a00, a01, a11 = float(G[1, 1]), float(G[1, 2]), float(G[2, 2])
            b0, b1 = float(G[1, 0]), float(G[2, 0])
            det_a = a00 * a11 - a01 * a01
            theta = ((a11 * b0 - a01 * b1) / det_a, (a00 * b1 - a01 * b0) / det_a)
            S = float(G[0, 0]) - b0 * theta[0] - b1 * theta[1] if det_a > 0 else -1.0
            if S > 0:
                s2 = S / (m - H.shape[1])
                params = ChannelParams(
                    alpha_db=float(theta[0]), n_pl=float(theta[1]), xi2_db=float(s2), beta_m=float(beta),
                    rho2_db=float(s2 * tau),
                )
                if want_factor:  # Lemma 2's factor of Phi = s2 V, scaled in place (Lv is not used again)
                    sq = math.sqrt(s2)
                    Lv *= sq
                    factor = Lv
                    # and L⁻¹ [Y - H theta, H] = Lv⁻¹ [Y - H theta, H] / sqrt(s2), from Zw (no second solve)
                    white = Zw * (1.0 / sq)
                    white[:, 0] -= theta[0] * white[:, 1] + theta[1] * white[:, 2]
            else:
                full_gls = False
        else:
            full_gls = False
    elif want_factor and m <= exact_max_m:
        # Phi = xi² (R + tau I) at the estimate, for Lemma 2 (reuses the distance matrix)
        Phi = R
        Phi *= s2
        Phi.flat[:: m + 1] += s2 * tau
        L, info = lapack.dpotrf(Phi.T if Phi.flags.c_contiguous else Phi, lower=1, clean=1, overwrite_a=1)
        factor = L if info == 0 else None
    diag = {
        "n_samples": m,
        "vario_subsample": int(qv.shape[0]),
        "vario_weights": vario_weights,
        "vario_max_lag_m": float(max_lag),
        "vario_passes": n_pass,
        "vario_lags_m": lags.tolist(),
        "vario_gamma_db2": gamma.tolist(),
        "vario_counts": counts.astype(int).tolist(),
        "vario_rho2_db": v_rho2,
        "vario_xi2_db": v_xi2,
        "vario_sse": v_sse,
        "beta_at_bound": bool(beta <= lo_beta * 1.0001 or beta >= hi_beta / 1.0001),
        "beta_variogram_m": float(beta_v),
        "beta_rule": beta_rule,
        "beta_third_m": float(beta_third),
        "beta_checked": bool(beta_checked),
        "n_beta_evaluations": int(n_beta_eval),
        "reml_subsample": int(esub.size),
        "reml_blocks": int(n_blocks),
        "full_data_gls": bool(full_gls),
        "objective": float(obj),
        "tau": tau,
        "tau_at_lower_bound": bool(x_t - lb < 1e-3),
        "tau_at_upper_bound": bool(ub - x_t < 1e-3),
        "n_tau_evaluations": n_tau_eval,
        "spectral": "+".join(
            sorted({"eigh" if pt.e is None else "tridiagonal" for pt in getattr(prof, "parts", [prof])})
        ),
        "tau_search": tau_search,
        "converged": bool(math.isfinite(obj) and tau_search in ("parabolic", "bound")),
        "time_s": time.perf_counter() - t0,
    }
    return ChannelFit(params=params, method="fast", diagnostics=diag), factor, H, white


def fit_fast(
    samples: LinkSamples,
    vario_weights: str = "counts",
    seed: int = 0,
    vario_max_m: int = FAST_VARIO_MAX_M,
    exact_max_m: int = FAST_EXACT_MAX_M,
    reml_subsample: str = "blocks",
    beta_rule: str = "select",
) -> ChannelFit:
    """Fast refined estimator (method "fast"): variogram beta, then exact REML for the nugget ratio.

    Same Gaussian model as :func:`fit_ml`: Y = H theta_PL + omega_SH + omega_MP,
    Cov = xi² R_beta + rho² I, [R_beta]_ij = exp(-||q_i - q_j||/beta).  Two steps:

    1. beta from the empirical (Matheron) semivariogram of the OLS residuals r = Y_H (Lemma 1's
       path loss): gammâ_k = sum (r_i - r_j)² / (2 n_k) over the unordered pairs of lag bin k,
       lag l_k = the bin's mean pair distance (exact pairwise distances in scipy's pdist order,
       binned in one pass: the compiled :func:`kernels.pair_lags` / :func:`kernels.bin_pairs`,
       with :func:`variogram.pair_lags_numpy` / ``bin_pairs_numpy`` as the numpy reference; a seeded subsample of
       ``vario_max_m`` = 3000 samples only for this step when m is larger).  Bins: equal width
       up to FAST_MAX_LAG_FRACTION = 1/2 of the sample diameter (the whole diameter if fewer
       than 2 bins are non-empty), about FAST_PAIRS_PER_BIN = 30 pairs per bin, 3..25 bins.
       The model gamma(l) = rho² + xi² (1 - exp(-l/beta)) is linear in (rho², xi²) for fixed
       beta, so min_beta min_{rho², xi² >= 0} sum_k w_k (gammâ_k - gamma(l_k))² is a closed-form
       2x2 weighted LS per beta (edges of the quadrant handled exactly, ``variogram_wls``),
       (compiled, :func:`kernels.variogram_grid_fit`) over a log grid of FAST_BETA_GRID = 40 betas in [1e-3, 10] x diameter (the
       fit_ml bounds), then a second grid of 40 between the neighbours of the best.  Second
       pass: if FAST_LAG_BETAS (4) x beta is below the first max lag, the bins are redone over
       [0, 4 beta] and beta refitted (the exponential variogram is at 98 % of its sill at
       4 beta; far lags only add noise and make the bins too coarse for a short beta — found on
       the simulated 200 m x 200 m campaigns of tests/test_fit.py, beta = 6 m).  Weights
       (``vario_weights``): "counts" (default, w_k = n_k) or "cressie" (w_k = n_k / gamma(l_k)²,
       Cressie 1985, one reweighting pass); on simulated campaigns of the dissertation's cases
       (m = 7-168) both give the same RMSE and coverage to ~0.01 dB / 0.005, "counts" is cheaper.
       Check of beta (``beta_rule="select"``, the default): when 3 beta (95 % of the
       exponential sill) lies beyond the first pass's largest lag, the fitted sill is an
       extrapolation and beta poorly identified (a field with structure at the scale of the
       campaign: the variogram keeps rising, beta runs to hundreds of metres); the same bins up to
       FAST_SELECT_LAG_FRACTION = 1/3 of the diameter are then fitted again (no pass over the pairs),
       and if the two betas differ by more than FAST_SELECT_RATIO = 1.5 the REML profile of step 2
       (tau profiled) picks the better one — one more step-2 evaluation, only on such folds.  Added after the
       stress set had shown the failure (strong shadowing, blocked CV: beta = 839 m, 39 m and 25 m
       for a true 10 m); ``beta_rule="variogram"`` is the estimator before the check.
    2. At that beta, REML for tau = rho²/xi² with the drift and xi² profiled out, as in
       fit_ml: obj(tau) = (m - 2) log S + log|V| + log|H^T V^-1 H|, V = R_beta + tau I,
       theta = (H^T V^-1 H)^-1 H^T V^-1 Y (GLS), S = e^T V^-1 e, xi² = S / (m - 2),
       rho² = tau xi².  One spectral factorisation of R_beta makes every tau O(m)
       (``SpectralReml``): the eigendecomposition R = U diag(lambda) U^T for m <=
       FAST_EIGH_MAX_M = 32, else the Householder tridiagonalisation R = Q T Q^T (LAPACK dsytrd
       + dormqr; cheaper than eigh above ~30-40 samples) with the tridiagonal LDL^T of T + tau I.
       Search: FAST_TAU_GRID = 8 log-tau values over [1e-6, 1e3], 8 more between the
       neighbours of the best, two parabolic steps — the global optimum of the 1-D profile to
       ~1e-4 in -2 log L.  The whole search is one compiled call
       (:func:`kernels.tau_search`: the dpttrf / dptts2 recurrences per tau, block parts stacked);
       :class:`SpectralReml`'s LAPACK evaluation is its reference.
       * m <= ``exact_max_m`` (128): exact REML on all samples.
       * m > exact_max_m, ``reml_subsample="blocks"`` (default): composite REML over spatial
         blocks of <= exact_max_m samples (recursive median bisection, ``BlockReml``: V
         approximated by its block diagonal, theta and xi² shared) — cost linear in m; then
         theta_PL (GLS) and xi² = S/(m - 2) are recomputed on all samples at (beta, tau) with
         one Cholesky of R + tau I, which is also Lemma 2's factor (:func:`fit_fast_factor`),
         when m <= FAST_FULL_MAX_M = 1000 (above: from the composite REML).  ``"compact"``: REML on the exact_max_m samples
         nearest to a seeded random sample instead (cheaper, noisier: a single small window).
       exact_max_m = 128 and the blocks were chosen on simulated campaigns (dissertation cases,
       m = 84-260): RMSE within 0.02 dB of exact REML on all samples; blocks of 64 lost up to
       0.08 dB, a random subsample of 128 up to 0.03 dB.

    Choices: beta is the parameter the likelihood pins down worst and most expensively (flat
    profile, 10-20 factorisations in fit_ml); the variogram gives it in O(m²) without any
    factorisation.  tau and xi² — which set the Lemma 2 weights and the predicted variance —
    come from the (composite) REML, the drift from GLS.  Cost: O(m²) + one O(m³) spectral step
    on at most 128-sample blocks + (for large m) one Cholesky, shared with Lemma 2.

    Diagnostics: the variogram (lags, gamma, counts, passes, its own rho²/xi²/sse),
    beta_variogram_m (the first fit's beta), beta_third_m (the second fit's, NaN if not run),
    beta_checked (the REML compared the two), n_beta_evaluations, beta_rule, beta_at_bound, tau, tau_at_{lower,upper}_bound, REML objective, reml_blocks,
    reml_subsample, full_data_gls, spectral ("eigh"/"tridiagonal"), time, and the search's real
    outcome: ``tau_search`` ("parabolic": interior minimum bracketed and refined; "bound": minimum at
    an end of the log-tau interval; "grid": stopped at a grid point it could not refine) and
    ``converged`` (finite objective and tau_search "parabolic" or "bound").

    Parameters
    ----------
    samples : LinkSamples
        m >= MIN_SAMPLES (5) measurements of one link (positions m, CNR Y dB), not all at one
        distance from q_b nor at one position.
    vario_weights : {"counts", "cressie"}, default "counts"
        Weights of the variogram fit (step 1; ours).
    seed : int, default 0
        Seed of the subsamples (variogram pairs for m > ``vario_max_m``; ``"compact"`` REML).
    vario_max_m : int, default FAST_VARIO_MAX_M = 3000
        Largest number of samples used by the variogram step (integer >= MIN_SAMPLES; ours).
    exact_max_m : int, default FAST_EXACT_MAX_M = 128
        Largest REML block (integer >= MIN_SAMPLES; chosen on simulated campaigns, above).
    reml_subsample : {"blocks", "compact"}, default "blocks"
        REML for m > exact_max_m: composite over spatial blocks, or one compact window.
    beta_rule : {"select", "variogram"}, default "select"
        "select": the variogram's β checked against a short-lag re-fit and the REML profile (the
        check above, :data:`FAST_SILL_BETAS`); "variogram": the first variogram fit alone.

    Returns
    -------
    ChannelFit
        ``params`` (α_PL,dB dB, n_PL, ξ² dB², β m, ρ² dB²; in the unit of the samples),
        ``method`` "fast" and ``diagnostics`` (above).

    Raises
    ------
    ValueError
        ``reml_subsample``, ``beta_rule`` or ``vario_weights`` unknown; ``vario_max_m`` or
        ``exact_max_m`` not an integer >= MIN_SAMPLES.
    TypeError
        ``samples`` not a LinkSamples.
    ChannelError
        (a ValueError) naming the link: fewer than MIN_SAMPLES samples, all at one distance
        from q_b or one position; χ² = 0; fewer than 2 non-empty variogram bins; the REML
        profile not finite at any τ.
    """
    return fit_fast_core(samples, vario_weights, seed, vario_max_m, exact_max_m, False, reml_subsample, beta_rule)[0]


def fit_fast_factor(
    samples: LinkSamples,
    vario_weights: str = "counts",
    seed: int = 0,
    vario_max_m: int = FAST_VARIO_MAX_M,
    exact_max_m: int = FAST_EXACT_MAX_M,
    reml_subsample: str = "blocks",
    beta_rule: str = "select",
) -> tuple[ChannelFit, np.ndarray | None]:
    """:func:`fit_fast` plus the lower Cholesky factor of Phi = xi² R_beta + rho² I at the estimate.

    The factor (m, m) is what Lemma 2 needs (``ChannelPredictor.from_cholesky``); the fit's
    distance matrix is reused.

    Parameters
    ----------
    samples : LinkSamples
        m >= MIN_SAMPLES (5) measurements of one link (positions m, CNR dB).
    vario_weights, seed, vario_max_m, exact_max_m, reml_subsample, beta_rule
        As for :func:`fit_fast` (same defaults).

    Returns
    -------
    fit : ChannelFit
        As :func:`fit_fast`.
    factor : numpy.ndarray, shape (m, m), or None
        Lower Cholesky factor of Φ (dB²). Computed for m <= exact_max_m and, through the
        full-data GLS, for exact_max_m < m <= FAST_FULL_MAX_M (1000); None above, or when Φ is
        not numerically positive definite (build the predictor with ``from_samples`` then).

    Raises
    ------
    ValueError
        ``reml_subsample``, ``beta_rule`` or ``vario_weights`` unknown; ``vario_max_m`` or
        ``exact_max_m`` not an integer >= MIN_SAMPLES.
    TypeError
        ``samples`` not a LinkSamples.
    ChannelError
        (a ValueError) as :func:`fit_fast`: too few samples, all at one distance or position,
        χ² = 0, fewer than 2 variogram bins, REML profile not finite.
    """
    return fit_fast_core(samples, vario_weights, seed, vario_max_m, exact_max_m, True, reml_subsample, beta_rule)[:2]

