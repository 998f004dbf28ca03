"""Localized window search of 3.3.3, the jitter strategy and localization errors (3.5.1).

One router between a fixed TX and RX on a grid (the cells of a simulated or measured map).
From the channel predictions of 3.1 (mean and variance of the CNR in dB from TX and from
RX at every cell; the RX link by reciprocity), :func:`objective_map` gives the value of
(3.14) (deterministic predictors, variance 0) or (3.37) (probabilistic predictors) at every
cell. :func:`window_search` then moves the router, one grid step at a time, towards the
best cell of the square window centred on it, until the best cell of the window is its own.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .objectives import lognormal_link_success, log_link_success

__all__ = [
    "objective_map",
    "true_ber_map",
    "window_search",
    "WindowPath",
    "jitter_select",
    "jitter_reading_db",
    "rician_db_draw",
    "localization_perturb",
    "window_cells",
]


def _check_maps(*maps):
    shape = np.shape(maps[0])
    if len(shape) != 2:
        raise ValueError(f"maps must be 2-D (ny, nx), got shape {shape}")
    for k, m in enumerate(maps):
        if np.shape(m) != shape:
            raise ValueError(f"map {k} has shape {np.shape(m)}, expected {shape}")
    return shape


def objective_map(mean_tx_db, var_tx_db, mean_rx_db, var_rx_db, c, p_tx_db=0.0, law: str = "gamma") -> np.ndarray:
    """ln E{p_c(RX)} for one router at every cell: TX→cell and cell→RX links, (3.14)/(3.37).

    Parameters
    ----------
    mean_tx_db, var_tx_db, mean_rx_db, var_rx_db : array_like, shape (ny, nx)
        Predicted CNR mean (dB re 1/W) and variance (dB², >= 0; 0 for the deterministic
        predictors) maps of the two links.
    c : float
        c = 1.5/(M − 1) (finite, > 0).
    p_tx_db : float, default 0
        Transmit power, dB re 1 W (SNR = P_C · CNR, both links).
    law : {"gamma", "lognormal"}, default "gamma"
        (3.37) with the gamma approximation, or the exact log-normal average of (3.31)
        (Gauss–Hermite).

    Returns
    -------
    numpy.ndarray, shape (ny, nx)
        The objective (<= 0).

    Raises
    ------
    ValueError
        ``law`` unknown; maps not 2-D or of different shapes; a variance below -1e-9 dB²;
        ``c`` not finite and > 0.
    """
    if law not in ("gamma", "lognormal"):
        raise ValueError(f"law must be 'gamma' or 'lognormal', got {law!r}")
    _check_maps(mean_tx_db, var_tx_db, mean_rx_db, var_rx_db)
    out = np.zeros(np.shape(mean_tx_db))
    for mean, var in ((mean_tx_db, var_tx_db), (mean_rx_db, var_rx_db)):
        v = np.asarray(var, dtype=float)
        if np.any(v < -1e-9):
            raise ValueError("prediction variances must be >= 0")
        snr = 10.0 ** ((np.asarray(mean, dtype=float) + p_tx_db) / 10.0)
        sig = np.sqrt(np.clip(v, 0.0, None))
        if law == "lognormal":
            out += np.log(lognormal_link_success(snr, sig, c))
        else:
            out += log_link_success(snr, sig, c)
    return out


def true_ber_map(total_tx_db, total_rx_db, c, p_tx_db=0.0) -> np.ndarray:
    """End-to-end BER (3.10)–(3.11) at every cell from the true CNR maps of both links.

    Parameters
    ----------
    total_tx_db, total_rx_db : array_like, shape (ny, nx)
        True CNR of TX→cell and cell→RX, dB re 1/W.
    c : float
        c = 1.5/(M − 1).
    p_tx_db : float, default 0
        Transmit power, dB re 1 W.

    Returns
    -------
    numpy.ndarray, shape (ny, nx)
        BER.

    Raises
    ------
    ValueError
        Maps not 2-D or of different shapes.
    """
    _check_maps(total_tx_db, total_rx_db)
    s1 = 10.0 ** ((np.asarray(total_tx_db, dtype=float) + p_tx_db) / 10.0)
    s2 = 10.0 ** ((np.asarray(total_rx_db, dtype=float) + p_tx_db) / 10.0)
    return -np.expm1(np.log1p(-0.2 * np.exp(-c * s1)) + np.log1p(-0.2 * np.exp(-c * s2)))


def window_cells(window_m: float, step_m: float) -> int:
    """Half-width (in cells) of a square window of side ``window_m`` on a grid of ``step_m``.

    Parameters
    ----------
    window_m : float
        Window side, m (> 0).
    step_m : float
        Grid step, m (> 0).

    Returns
    -------
    int
        max(1, round(window_m / (2 step_m))).

    Raises
    ------
    ValueError
        ``window_m`` or ``step_m`` not > 0.
    """
    if not window_m > 0 or not step_m > 0:
        raise ValueError(f"window_m and step_m must be > 0, got {window_m}, {step_m}")
    return max(1, int(round(0.5 * window_m / step_m)))


@dataclasses.dataclass(frozen=True)
class WindowPath:
    """The cells visited by :func:`window_search`.

    Parameters
    ----------
    cells : numpy.ndarray of int, shape (n, 2)
        (row, col) of each visited cell, in order.
    converged : bool
        Whether the search stopped at a window optimum.

    Attributes
    ----------
    final : tuple of int
        The last cell.

    Raises
    ------
    None
        No validation (a plain record).
    """

    cells: np.ndarray
    converged: bool

    @property
    def final(self) -> tuple[int, int]:
        return int(self.cells[-1, 0]), int(self.cells[-1, 1])


def window_search(obj, start, half_cells: int, max_steps: int, valid=None) -> WindowPath:
    """Localized window search (3.3.3) on an objective map ``obj`` (ny, nx).

    Each step moves one cell (8-neighbourhood) in the direction of the best admissible cell of
    the window; ties break towards the first cell in row-major order (deterministic).

    Parameters
    ----------
    obj : array_like, shape (ny, nx)
        Objective map (e.g. :func:`objective_map`).
    start : (int, int)
        Start cell (row, col).
    half_cells : int
        Window half-width in cells (>= 1; window side 2h+1 cells).
    max_steps : int
        Step limit (>= 0).
    valid : array_like of bool, shape (ny, nx), optional
        Admissible cells (e.g. outside obstacles).

    Returns
    -------
    WindowPath
        The cells visited and whether it converged.

    Raises
    ------
    ValueError
        ``obj`` not 2-D; ``start`` outside the map or not admissible; ``half_cells`` < 1;
        ``max_steps`` < 0.
    """
    o = np.asarray(obj, dtype=float)
    if o.ndim != 2:
        raise ValueError(f"obj must be 2-D, got shape {o.shape}")
    ny, nx = o.shape
    r, cidx = int(start[0]), int(start[1])
    if not (0 <= r < ny and 0 <= cidx < nx):
        raise ValueError(f"start {start} outside the map of shape {o.shape}")
    if half_cells < 1:
        raise ValueError(f"half_cells must be >= 1, got {half_cells}")
    if max_steps < 0:
        raise ValueError(f"max_steps must be >= 0, got {max_steps}")
    ok = np.ones_like(o, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    if not ok[r, cidx]:
        raise ValueError(f"start {start} is not an admissible cell")
    masked = np.where(ok & np.isfinite(o), o, -np.inf)
    cells = [(r, cidx)]
    converged = False
    for _ in range(max_steps):
        r0, r1 = max(0, r - half_cells), min(ny, r + half_cells + 1)
        c0, c1 = max(0, cidx - half_cells), min(nx, cidx + half_cells + 1)
        win = masked[r0:r1, c0:c1]
        k = int(np.argmax(win))
        br, bc = r0 + k // win.shape[1], c0 + k % win.shape[1]
        if win.flat[k] <= masked[r, cidx]:
            converged = True
            break
        nr, nc = r + int(np.sign(br - r)), cidx + int(np.sign(bc - cidx))
        if not ok[nr, nc]:  # blocked diagonal/straight step: try the axis moves
            for cand in ((r + int(np.sign(br - r)), cidx), (r, cidx + int(np.sign(bc - cidx)))):
                if cand != (r, cidx) and ok[cand]:
                    nr, nc = cand
                    break
            else:
                converged = True
                break
        r, cidx = nr, nc
        cells.append((r, cidx))
    return WindowPath(np.asarray(cells, dtype=int), converged)


def jitter_select(measured_obj, cell, half_cells: int, valid=None) -> tuple[int, int]:
    """Jitter strategy (3.1): move to the cell of best *measured* objective around ``cell``.

    Parameters
    ----------
    measured_obj : array_like, shape (ny, nx)
        The objective computed from the measured CNRs, multipath included.
    cell : (int, int)
        Current cell (row, col).
    half_cells : int
        Half-width of the jitter square (>= 0).
    valid : array_like of bool, optional
        Admissible cells.

    Returns
    -------
    (int, int)
        The chosen cell.

    Raises
    ------
    ValueError
        ``half_cells`` < 0; ``measured_obj`` not 2-D (unpacking).
    """
    o = np.asarray(measured_obj, dtype=float)
    ny, nx = o.shape
    r, c = int(cell[0]), int(cell[1])
    if half_cells < 0:
        raise ValueError(f"half_cells must be >= 0, got {half_cells}")
    ok = np.ones_like(o, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    r0, r1 = max(0, r - half_cells), min(ny, r + half_cells + 1)
    c0, c1 = max(0, c - half_cells), min(nx, c + half_cells + 1)
    win = np.where(ok[r0:r1, c0:c1], o[r0:r1, c0:c1], -np.inf)
    k = int(np.argmax(win))
    return r0 + k // win.shape[1], c0 + k % win.shape[1]


def rician_db_draw(k_ric: float, size, rng: np.random.Generator) -> np.ndarray:
    """Independent Rician multipath readings 10 log10 |h|², E|h|² = 1, the model of (2.1) of Figs 3.5–3.7.

    h = sqrt(K/(K+1)) + sqrt(1/(K+1)) CN(0, 1) (K = inf: 0 dB).

    Parameters
    ----------
    k_ric : float
        Rician factor K (>= 0).
    size : int or tuple of int
        Output shape.
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    numpy.ndarray
        Readings, dB.

    Raises
    ------
    ValueError
        ``k_ric`` negative or NaN.
    """
    k = float(k_ric)
    if not k >= 0:
        raise ValueError(f"k_ric must be >= 0, got {k_ric}")
    if np.isinf(k):
        return np.zeros(size)
    sc = np.sqrt(1.0 / (2.0 * (k + 1.0)))
    re = np.sqrt(k / (k + 1.0)) + sc * rng.standard_normal(size)
    im = sc * rng.standard_normal(size)
    return 10.0 * np.log10(np.maximum(re * re + im * im, 1e-300))


def jitter_reading_db(predictable_db, cell, half_cells: int, k_ric: float, rng: np.random.Generator):
    """What a robot measures when it jitters (3.1) around ``cell``.

    At every cell of the square of half-width ``half_cells`` one CNR reading = the persistent
    part (path loss + shadowing, ``predictable_db``) plus a *fresh* multipath draw, independent
    of the multipath of the map the final position is scored on.

    Parameters
    ----------
    predictable_db : array_like, shape (ny, nx)
        Path loss + shadowing, dB re 1/W.
    cell : (int, int)
        Centre cell.
    half_cells : int
        Half-width (>= 0).
    k_ric : float
        Rician factor (>= 0).
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    corner : (int, int)
        (row0, col0) of the square.
    readings : numpy.ndarray
        The readings of the square, dB.

    Raises
    ------
    ValueError
        ``half_cells`` < 0; ``k_ric`` negative.
    """
    if half_cells < 0:
        raise ValueError(f"half_cells must be >= 0, got {half_cells}")
    p = np.asarray(predictable_db, dtype=float)
    ny, nx = p.shape
    r, c = int(cell[0]), int(cell[1])
    r0, r1 = max(0, r - half_cells), min(ny, r + half_cells + 1)
    c0, c1 = max(0, c - half_cells), min(nx, c + half_cells + 1)
    block = p[r0:r1, c0:c1]
    return (r0, c0), block + rician_db_draw(k_ric, block.shape, rng)


def localization_perturb(cell, sigma_m: float, step_m: float, shape, rng: np.random.Generator) -> tuple[int, int]:
    """True cell reached when the router aims at ``cell`` with a Gaussian localization error (3.5.1).

    Zero-mean, standard deviation ``sigma_m`` per axis, snapped to the grid and clipped to it.

    Parameters
    ----------
    cell : (int, int)
        Aimed cell.
    sigma_m : float
        Error standard deviation, m (>= 0).
    step_m : float
        Grid step, m.
    shape : (int, int)
        (ny, nx).
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    (int, int)
        The cell reached.

    Raises
    ------
    ValueError
        ``sigma_m`` < 0.
    """
    if sigma_m < 0:
        raise ValueError(f"sigma_m must be >= 0, got {sigma_m}")
    err = rng.normal(0.0, sigma_m, size=2) / step_m if sigma_m > 0 else np.zeros(2)
    r = int(np.clip(np.rint(cell[0] + err[0]), 0, shape[0] - 1))
    c = int(np.clip(np.rint(cell[1] + err[1]), 0, shape[1] - 1))
    return r, c
