"""Standard errors, intervals and the bootstrap of a windowed fit.

With the Jacobian [G | L_1 ... L_W] at the optimum (G: the p global columns, L_w the four nuisance
columns of window w, non-zero on its rows only), the nuisance parameters are eliminated window by
window (a Schur complement)::

    G~_w = (I - L_w L_w^+) G_w,     A_w = G~_w^T G~_w,     g_w = G~_w^T r_w,     A = sum_w A_w

* Jacobian (Gauss-Newton) covariance: C = s^2 A^-1, s^2 = |r|^2 / (n - p - 4 W): right for white
  residuals;
* bootstrap over windows: resample blocks of consecutive windows (about 1 s of log each) with
  replacement (counts c_b) and take one Gauss-Newton step from the estimate,
  g* = g^ - (sum c_b A_b)^-1 (sum c_b g_b), A_b, g_b the sums over the block's windows. Its spread is
  the cluster-robust ("sandwich") covariance A^-1 (sum g_b g_b^T) A^-1: it holds for residuals
  correlated within a block (quantisation, a friction law that is not the model's), which the
  Jacobian's does not.

95 % intervals: Jacobian g^ +/- 1.96 se; bootstrap the 2.5 / 97.5 % percentiles of g*. Neither sees a
bias that every window shares -- a friction law or a mesh that is not exactly the model's. Both are
therefore widened about the estimate by the lack-of-fit factor (the "scale factor" of the Particle Data
Group's averages) S = max(1, rms(r / sigma_0)), sigma_0 the readings' own resolution (quantisation
q / sqrt(12) and noise): a model that fits to the resolution keeps its statistical intervals, one whose
residuals are S times larger has them S times wider. The reported interval is the union of the two
(the wider on each side).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Uncertainty", "window_blocks", "uncertainty"]

Z95 = 1.959963984540054


@dataclass(frozen=True)
class Uncertainty:
    """Per global parameter (arrays in key order): standard errors, intervals; the correlation matrix."""

    se_jac: np.ndarray
    se_boot: np.ndarray
    ci_jac: np.ndarray  # (p, 2)
    ci_boot: np.ndarray  # (p, 2)
    ci: np.ndarray  # (p, 2): the union
    correlation: np.ndarray  # (p, p), from the bootstrap covariance (Jacobian's where it is singular)
    s2: float
    draws: int
    scale: float = 1.0


def window_blocks(Gt: np.ndarray, r: np.ndarray, W: int) -> tuple:
    """(A_w (W, p, p), g_w (W, p)) of the module docstring from the projected Jacobian G~ and the residuals."""
    n, p = Gt.shape
    per_w = n // W
    Gw = Gt.reshape(W, per_w, p)
    A = np.einsum("wip,wiq->wpq", Gw, Gw)
    g = np.einsum("wip,wi->wp", Gw, r.reshape(W, per_w))
    return A, g


def _inv(M: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.inv(M)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(M)


def uncertainty(Gt, r: np.ndarray, x_global: np.ndarray, W: int, draws: int = 1000, seed: int = 0,
                scale: float = 1.0, block: int = 1) -> Uncertainty:
    """Jacobian and window-bootstrap uncertainty of the global parameters (module docstring).

    Parameters
    ----------
    Gt : ndarray (n, p)
        The projected Jacobian G~ at the optimum (:func:`gearplay.identify.problem.project`).
    r : ndarray
        The (weighted) residuals at the optimum.
    x_global : ndarray
        The estimates of the p global parameters.
    W : int
        The number of windows.
    draws : int
        Bootstrap replicates.
    seed : int
        Of the resampling (deterministic).
    scale : float
        The lack-of-fit factor S >= 1 that widens both intervals about the estimate (module docstring).
    block : int
        Windows per bootstrap block: consecutive windows are resampled together.
    """
    p = x_global.shape[0]
    n = r.shape[0]
    Aw, gw = window_blocks(Gt, r, W)
    A = Aw.sum(axis=0)
    dof = max(1, n - p - 4 * W)
    s2 = float(r @ r) / dof
    # scale to unit diagonal for a well-conditioned inverse
    d = np.sqrt(np.maximum(np.diag(A), 1e-300))
    Ainv = _inv(A / np.outer(d, d)) / np.outer(d, d)
    cov_j = s2 * Ainv
    se_j = np.sqrt(np.maximum(np.diag(cov_j), 0.0))
    # blocks of consecutive windows (a gap crossing, a stretch of rattle spans several windows)
    nb = max(1, int(np.ceil(W / max(1, int(block)))))
    ids = np.minimum(np.arange(W) // max(1, int(block)), nb - 1)
    Ab_all = np.zeros((nb, p, p))
    gb_all = np.zeros((nb, p))
    np.add.at(Ab_all, ids, Aw)
    np.add.at(gb_all, ids, gw)
    rng = np.random.default_rng(seed)
    counts = rng.multinomial(nb, np.full(nb, 1.0 / nb), size=draws)
    est = np.empty((draws, p))
    for b in range(draws):
        Ab = np.tensordot(counts[b], Ab_all, axes=1)
        gb = counts[b] @ gb_all
        step = np.linalg.lstsq(Ab / np.outer(d, d), gb / d, rcond=1e-12)[0] / d
        est[b] = x_global - step
    S = max(1.0, float(scale))
    se_j, se_b = S * se_j, S * est.std(axis=0, ddof=1)
    ci_j = np.column_stack([x_global - Z95 * se_j, x_global + Z95 * se_j])
    ci_b = x_global[:, None] + S * (np.percentile(est, [2.5, 97.5], axis=0).T - x_global[:, None])
    ci = np.column_stack([np.minimum(ci_j[:, 0], ci_b[:, 0]), np.maximum(ci_j[:, 1], ci_b[:, 1])])
    cov_b = np.cov(est, rowvar=False).reshape(p, p)
    sd = np.sqrt(np.maximum(np.diag(cov_b), 1e-300))
    corr = cov_b / np.outer(sd, sd)
    return Uncertainty(se_jac=se_j, se_boot=se_b, ci_jac=ci_j, ci_boot=ci_b, ci=ci, correlation=np.clip(corr, -1, 1),
                       s2=s2, draws=draws, scale=S)
