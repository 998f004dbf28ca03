"""Plain data types shared by the channel framework (ch. 2.1).

All positions are in metres, all channel quantities in dB (CNR, variances in dB²).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["ChannelParams", "LinkSamples", "ChannelError"]


class ChannelError(ValueError):
    """Bad channel input (data, metadata or parameters), with a message naming its origin.

    A ValueError, so ``except ValueError`` catches it.

    Parameters
    ----------
    message : str
        What is wrong, naming the link, campaign, file or parameter.

    Raises
    ------
    None
        It is the exception raised by the channel package.
    """


@dataclasses.dataclass(frozen=True)
class ChannelParams:
    """Parameters of the multi-scale channel model (2.1).

    gamma_dB(q) = alpha_db - 10 n_pl log10(||q - q_b||) + gamma_SH(q) + gamma_MP(q),
    with Cov(gamma_SH(q_i), gamma_SH(q_j)) = xi2_db * exp(-||q_i - q_j|| / beta_m)
    and gamma_MP uncorrelated with variance rho2_db.

    Attributes
    ----------
    alpha_db: path-loss intercept alpha_PL,dB (CNR at 1 m), dB.
    n_pl: path-loss exponent n_PL.
    xi2_db: shadowing variance xi²_dB, dB².
    beta_m: shadowing decorrelation distance beta, m.
    rho2_db: multipath variance rho²_dB, dB².

    Raises
    ------
    None
        No validation here; consumers check (e.g. :meth:`ChannelPredictor.from_samples`
        raises ChannelError for non-finite values, negative variances or beta_m <= 0).
    """

    alpha_db: float
    n_pl: float
    xi2_db: float
    beta_m: float
    rho2_db: float

    @property
    def chi2_db(self) -> float:
        """Total fading variance chi²_dB = xi²_dB + rho²_dB (Lemma 1)."""
        return self.xi2_db + self.rho2_db

    def as_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}


@dataclasses.dataclass(frozen=True)
class LinkSamples:
    """A priori CNR samples of one transmitter/receiver link (the set Q of 2.1).

    Attributes
    ----------
    q: (m, d) sample positions, m (d = 2 or 3).
    y_db: (m,) measured CNR at those positions, dB (Y_Q).
    q_b: (d,) position of the other end of the link (remote station / transmitter), m.
    name: campaign/link identifier, used in messages.

    Raises
    ------
    ChannelError
        (a ValueError) at construction, naming the link: numbers of positions and CNR values
        differ; q_b's dimension differs from the positions'; a non-finite position or CNR.
    ValueError
        An input not convertible to floats.
    """

    q: np.ndarray
    y_db: np.ndarray
    q_b: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        q = np.atleast_2d(np.asarray(self.q, dtype=float))
        y = np.asarray(self.y_db, dtype=float).reshape(-1)
        qb = np.asarray(self.q_b, dtype=float).reshape(-1)
        if q.shape[0] != y.shape[0]:
            raise ChannelError(f"{self.name or 'link'}: {q.shape[0]} positions but {y.shape[0]} CNR values")
        if qb.shape[0] != q.shape[1]:
            raise ChannelError(
                f"{self.name or 'link'}: positions are {q.shape[1]}-D but q_b is {qb.shape[0]}-D"
            )
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(y)) and np.all(np.isfinite(qb))):
            raise ChannelError(f"{self.name or 'link'}: non-finite position or CNR value")
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "y_db", y)
        object.__setattr__(self, "q_b", qb)

    @property
    def m(self) -> int:
        """Number of samples m_Q."""
        return int(self.y_db.shape[0])

    @property
    def distances_m(self) -> np.ndarray:
        """||q_i - q_b|| for every sample, m."""
        return np.linalg.norm(self.q - self.q_b, axis=1)

    def subset(self, index) -> "LinkSamples":
        """The samples selected by a boolean mask or an index array."""
        return LinkSamples(self.q[index], self.y_db[index], self.q_b, self.name)
