"""Local (neighbourhood) kriging: Lemma 2 (2.2)-(2.3) on the k nearest samples of each tile.

For large campaigns the exact predictor (:class:`commaware.channel.predict.ChannelPredictor`)
costs O(m³) once (the Cholesky factor of Φ) and O(m²) per point for the variance (2.3): at
m = 2,000 and a 100 x 100 grid that is ~4·10¹⁰ flops, at m = 20,000 Φ alone is 3.2 GB.
:class:`LocalPredictor` approximates it by neighbourhood kriging (moving-neighbourhood kriging,
e.g. Chilès & Delfiner 2012, 3.6; Cressie 1993, 3.2):

- the prediction points are grouped into spatial tiles of at most ``tile_points`` points
  (recursive median bisection of the horizontal plane, deterministic);
- each tile is conditioned on the ``k`` samples nearest to its centroid (``scipy.spatial.cKDTree``
  queries, one per round for all tiles), N = that neighbourhood; a tile wider than
  LOCAL_COVER = 1/2 of its neighbourhood's radius is bisected again, so that dense samples get
  small tiles (every point keeps its own nearest samples in N);
- on N, Lemma 2 with the *global* fitted parameters (no local refit):
  mean (2.2) Ῡ_dB(q) = H_q θ_PL + Ψ_N(q)ᵀ Φ_N⁻¹ (Y_N - H_N θ_PL),
  variance (2.3) σ²(q) = ξ² + ρ² - Ψ_N(q)ᵀ Φ_N⁻¹ Ψ_N(q), Φ_N = Ω_N + ρ² I
  (one k x k Cholesky per tile, vectorised over the tile's points).

The approximation sets the weights of the samples outside N to zero.  With the exponential
correlation exp(-d/β) the kriging weights of far samples are screened by the near ones, so the
error is small once N surrounds every point of the tile with samples (the benchmark
:mod:`commaware.channel.large_bench` and ``tests/test_local_predict.py`` measure it against
the exact predictor).  The variance (2.3) conditioned on a subset of the samples is never below
(2.3) conditioned on all of them, so the local σ is conservative; the block-diagonal Gram of
"prob_plsh_uk" (below) can make its drift term slightly smaller than the exact one.  With k >= m every
tile is conditioned on all samples and the predictor *is* Lemma 2 (same numbers to round-off).

Predictors: the four of 3.1 ("det_pl", "prob_pl", "det_plsh", "prob_plsh", same names and
semantics as :meth:`ChannelPredictor.predict`) and the refined "prob_plsh_uk" and
"prob_plsh_ukt":

- "prob_plsh_uk" adds the drift-uncertainty term (h - H_Nᵀ Φ_N⁻¹ Ψ_N)ᵀ A⁻¹ (h - H_Nᵀ Φ_N⁻¹ Ψ_N)
  with the neighbourhood's weights and the *global* Gram A = H_Qᵀ Φ⁻¹ H_Q approximated by its
  block-diagonal version Σ_b H_bᵀ Φ_b⁻¹ H_b over spatial blocks of at most k samples (the
  blocks of the composite REML of ``fit_fast``; exact when m <= k);
- "prob_plsh_ukt" scales that by (t_{0.975, m-2}/z_{0.975})² with the global m.

"prob_plsh_cq" is not provided: its conformal quantile needs the leave-one-out residuals of
all m samples (an O(m³) inverse), which is what this module avoids; asking for it raises
ValueError.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from scipy.spatial import cKDTree

from .fit_base import D_MIN_M, design_matrix, link_distances
from .kernels import link_design
from .predict import (PREDICTORS, Prediction, check_params, exp_covariance, lift_points, phi_cholesky,
                      small_sample_factor_cached, tri_solve)
from .spectral_reml import spatial_block_indices
from .types import ChannelError, ChannelParams, LinkSamples

__all__ = [
    "LOCAL_K",
    "LOCAL_TILE_POINTS",
    "LOCAL_COVER",
    "EXACT_MAX_M",
    "LOCAL_PREDICTORS",
    "LocalPredictor",
    "make_predictor",
]

#: default neighbourhood size (samples each tile is conditioned on).
LOCAL_K = 160
#: default largest number of prediction points per tile (before the coverage split, :meth:`LocalPredictor.tiles`).
LOCAL_TILE_POINTS = 256
#: a tile is split while its radius exceeds this fraction of its neighbourhood's radius.
LOCAL_COVER = 0.5
#: above this many samples a map uses :class:`LocalPredictor` instead of the exact Lemma 2
#: (:func:`make_predictor`, the large-campaign benchmark): the exact variance (2.3) costs m²
#: flops per point, 2.5·10⁹ for a 100 x 100 grid at m = 500 — what the 0.2 s budget of issue 14
#: at m = 500 allows on one core; the local one ~k² (1 + k / (3 x points per tile)) ≈ 4·10⁴ per
#: point whatever m.
EXACT_MAX_M = 500
#: the predictors :meth:`LocalPredictor.predict` provides.
LOCAL_PREDICTORS = PREDICTORS + ("prob_plsh_uk", "prob_plsh_ukt")


def _phi_factor(q: np.ndarray, p: ChannelParams, name: str) -> np.ndarray:
    """Lower Cholesky factor of Φ = ξ² exp(-D/β) + ρ² I on a neighbourhood's positions q (Lemma 2)."""
    return phi_cholesky(q, p, name, what="Φ = Ω + ρ² I of a neighbourhood")


@dataclasses.dataclass(frozen=True, eq=False)
class LocalPredictor:
    """Neighbourhood kriging for one link (module docstring): Lemma 2 (2.2)-(2.3) per tile.

    Build with :meth:`from_samples`.  Fields: sample positions ``q`` (m, d), residuals
    ``resid_db`` = Y - H_Q θ_PL (m,), ``h`` = H_Q (m, 2), ``q_b``, ``params``, ``name``, the
    neighbourhood size ``k``, ``tile_points`` and the ``tree`` (cKDTree of q).  Immutable.
    """

    q: np.ndarray
    resid_db: np.ndarray
    h: np.ndarray
    q_b: np.ndarray
    params: ChannelParams
    k: int
    tile_points: int
    tree: cKDTree
    name: str = ""

    @classmethod
    def from_samples(
        cls, samples: LinkSamples, params: ChannelParams, k: int = LOCAL_K, tile_points: int = LOCAL_TILE_POINTS
    ) -> "LocalPredictor":
        """Residuals of the path loss and the k-d tree of the samples (O(m log m)); no factorisation."""
        if not isinstance(samples, LinkSamples):
            raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
        name = samples.name or "link"
        check_params(params, name)
        for nm, v in (("k", k), ("tile_points", tile_points)):
            if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"{nm}: must be a positive integer, got {v!r}")
        if samples.m < 1:
            raise ChannelError(f"{name}: no samples to condition on")
        if params.xi2_db == 0 and params.rho2_db == 0:
            raise ChannelError(f"{name}: xi2_db = rho2_db = 0, Φ = 0 is singular")
        q = samples.q
        H = design_matrix(link_distances(q, samples.q_b))
        resid = samples.y_db - H @ np.array([params.alpha_db, params.n_pl])
        for arr in (q, H, resid):
            arr.setflags(write=False)
        return cls(q=q, resid_db=resid, h=H, q_b=samples.q_b, params=params, k=int(k),
                   tile_points=int(tile_points), tree=cKDTree(q), name=samples.name)

    @property
    def m(self) -> int:
        return int(self.q.shape[0])

    @functools.cached_property
    def drift_gram(self) -> np.ndarray:
        """Σ_b H_bᵀ Φ_b⁻¹ H_b over spatial blocks of at most k samples: the block-diagonal
        approximation of H_Qᵀ Φ⁻¹ H_Q ("prob_plsh_uk"); exact when m <= k."""
        A = np.zeros((2, 2))
        for idx in spatial_block_indices(self.q, self.k):
            L = _phi_factor(self.q[idx], self.params, self.name or "link")
            Z = tri_solve(L, np.asfortranarray(self.h[idx]))
            A += Z.T @ Z
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        if not det > 1e-12 * A[0, 0] * A[1, 1]:
            raise ChannelError(f"{self.name or 'link'}: H_Q^T Φ^-1 H_Q is singular, no drift-uncertainty term")
        A.setflags(write=False)
        return A

    def tiles(self, pts: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """The tiles of the prediction points and each tile's neighbourhood: (index sets of the
        points, (n_tiles, k) sorted sample indices).

        Start from median-bisection tiles of <= tile_points points; a tile whose radius (largest
        distance of its points to their centroid) exceeds LOCAL_COVER x the radius of its
        neighbourhood (distance from the centroid to its k-th nearest sample) is bisected again,
        until it holds one point: every point of a tile then has its nearest samples within
        (1 - LOCAL_COVER) x that radius in the neighbourhood, whatever the sample density.
        Deterministic.  With k >= m every neighbourhood is all the samples.
        """
        start = spatial_block_indices(pts, self.tile_points)
        if self.k >= self.m:
            return start, np.broadcast_to(np.arange(self.m), (len(start), self.m))
        done_t, done_n = [], []
        todo = start
        while todo:
            centres = np.array([pts[t].mean(axis=0) for t in todo])
            dist, neigh = self.tree.query(centres, k=self.k)
            dist = dist.reshape(len(todo), self.k)
            neigh = neigh.reshape(len(todo), self.k)
            nxt = []
            for t, c, r_k, nb in zip(todo, centres, dist[:, -1], neigh):
                radius = float(np.sqrt(np.max(np.sum((pts[t] - c) ** 2, axis=1))))
                if t.size > 1 and radius > LOCAL_COVER * r_k:
                    xy = pts[t, : min(2, pts.shape[1])]
                    ax = int(np.argmax(np.ptp(xy, axis=0)))
                    order = t[np.argsort(xy[:, ax], kind="stable")]
                    h = t.size // 2
                    nxt.extend([np.sort(order[:h]), np.sort(order[h:])])
                else:
                    done_t.append(t)
                    done_n.append(np.sort(nb))
            todo = nxt
        return done_t, np.array(done_n)

    def predict(self, points, predictor: str = "prob_plsh", z_m: float | None = None) -> Prediction:
        """Predicted mean and variance of the CNR at ``points`` (n, d) by ``predictor``.

        Same names and semantics as :meth:`ChannelPredictor.predict` (module docstring): the
        mean (2.2) and variance (2.3) of Lemma 2 computed on each tile's neighbourhood of k
        samples; "det_pl" / "prob_pl" do not depend on the samples and are exact.  The variance
        is clipped at 0 against round-off before the drift term and the t scaling are added.
        """
        if predictor not in LOCAL_PREDICTORS:
            if predictor == "prob_plsh_cq":
                raise ValueError(
                    "predictor: 'prob_plsh_cq' needs the leave-one-out residuals of all m samples (O(m³)); "
                    f"the local predictor provides {LOCAL_PREDICTORS}"
                )
            raise ValueError(f"predictor: expected one of {LOCAL_PREDICTORS}, got {predictor!r}")
        name = self.name or "link"
        pts = lift_points(points, z_m, self.q.shape[1], name)
        n = pts.shape[0]
        p = self.params
        chi2 = p.xi2_db + p.rho2_db
        # the exact predictor's compiled design (predict.py), so that the path-loss predictors agree to the bit
        hmat = link_design(pts, self.q_b, D_MIN_M)
        mean = hmat @ np.array([p.alpha_db, p.n_pl])
        if predictor == "det_pl":
            return Prediction(mean, np.zeros(n), predictor)
        if predictor == "prob_pl":
            return Prediction(mean, np.full(n, chi2), predictor)
        var = np.zeros(n)
        need_var = predictor != "det_plsh"
        uk = predictor in ("prob_plsh_uk", "prob_plsh_ukt")
        if uk:
            Ainv = np.linalg.inv(self.drift_gram)
            scale = small_sample_factor_cached(self.m) if predictor == "prob_plsh_ukt" else 1.0
        if n == 0:
            return Prediction(mean, var, predictor)
        tiles, neigh = self.tiles(pts)
        for t, nb in zip(tiles, neigh):
            qn = self.q[nb]
            L = _phi_factor(qn, p, name)
            hw = None
            if uk:
                Z = tri_solve(L, np.column_stack([self.resid_db[nb], self.h[nb]]))
                hw = np.ascontiguousarray(Z[:, 1:])
                w = tri_solve(L, Z[:, 0], trans=1)
            else:
                w = tri_solve(L, tri_solve(L, self.resid_db[nb]), trans=1)
            Psi = exp_covariance(pts[t], qn, p)  # (c, k): rows are Ψ_N(q)ᵀ
            mean[t] += Psi @ w
            if need_var:
                V = tri_solve(L, Psi.T)
                vb = np.maximum(chi2 - np.einsum("ij,ij->j", V, V), 0.0)
                if uk:
                    r = hmat[t].T - hw.T @ V  # (2, c)
                    vb += np.einsum("ic,ic->c", r, Ainv @ r)
                    vb *= scale
                var[t] = vb
        return Prediction(mean, var, predictor)


def make_predictor(samples: LinkSamples, params: ChannelParams, exact_max_m: int = EXACT_MAX_M,
                   k: int = LOCAL_K, tile_points: int = LOCAL_TILE_POINTS):
    """The exact :class:`ChannelPredictor` (Lemma 2 on all samples) when m <= ``exact_max_m``,
    else a :class:`LocalPredictor`; returns (predictor, "exact" | "local")."""
    from .predict import ChannelPredictor

    if not (isinstance(exact_max_m, (int, np.integer)) and exact_max_m >= 1):
        raise ValueError(f"exact_max_m: must be a positive integer, got {exact_max_m!r}")
    if samples.m <= exact_max_m:
        return ChannelPredictor.from_samples(samples, params), "exact"
    return LocalPredictor.from_samples(samples, params, k=k, tile_points=tile_points), "local"
