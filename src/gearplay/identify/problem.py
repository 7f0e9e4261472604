"""The least-squares problem of an identification: global parameters with the windows' initial
states eliminated (variable projection).

The parameters are g (:func:`gearplay.identify.params.fitted_keys`, physical units) and the four
nuisance parameters z_w of every window (:mod:`gearplay.identify.predict`). ``least_squares`` sees g
only (Golub & Pereyra's variable projection, with Kaufman's Jacobian):

* ``fun(g)``: from the initial states of the last accepted point, ``inner`` Gauss-Newton steps on each
  window's z_w (a 4-unknown damped least squares per window, s_0 kept in [-1, 1], a window's step
  kept only if it lowers that window's cost), then the residuals r(g, z(g));
* ``jac(g)``: the forward differences G = dr/dg (one run of every window per column,
  h_j = 1e-3 max(|g_j|, scale_j)) and L_w = dr_w/dz_w (four runs: component c of every z_w moved at
  once, the windows do not share them), and the projected Jacobian
  G~_w = (I - L_w L_w^+) G_w: the sensitivity of the residuals with z re-optimised.

Bounds of g: beta, inertias, stiffness, gear ratio > 0 (at least 1e-3 of the start), dampings and
friction >= 0, the encoder offset free.
"""

from __future__ import annotations

import numpy as np

from gearplay.identify.params import PARAMS, plant_from
from gearplay.identify.predict import Predictor

__all__ = ["Problem"]

_NUIS_STEP = (1e-6, 1e-4, 1e-3, 1e-4)  # theta_m0 [rad], omega_m0 [rad/s], s0 [-], v0 [rad/s]
_LM = 1e-6  # least relative damping of the windows' Gauss-Newton steps
_NUIS_TYPICAL = (1e-5, 1e-3, 1e-3, 1e-3)  # the damping's units: theta_m0 [rad], omega_m0 [rad/s], s0 [-], v0 [rad/s]


class Problem:
    """Residuals and Jacobian of one fit (module docstring).

    Parameters
    ----------
    predictor : Predictor
    keys : tuple
        The global parameters estimated.
    fixed : dict
        Every other value the plant needs (pinned or held).
    model : ``"rigid"`` | ``"elastic"``
    scale : dict
        A typical magnitude of each key (difference steps of keys whose value may be 0).
    Z : ndarray (W, 4)
        The windows' starting initial states.
    inner : int
        Gauss-Newton steps on the initial states per evaluation.
    """

    def __init__(self, predictor: Predictor, keys, fixed: dict, model: str, scale: dict, Z, inner: int = 1):
        self.pred = predictor
        self.keys = tuple(keys)
        self.fixed = dict(fixed)
        self.model = model
        self.scale = dict(scale)
        self.W = predictor.windows.count
        self.p = len(self.keys)
        self.Z = np.array(Z, dtype=float)  # the initial states of the last accepted point
        self.inner = int(inner)
        self.lam = np.full(self.W, 1e-3)  # the windows' Levenberg-Marquardt damping
        self._cache = {}
        self.G = None
        self.L = None
        self.n_eval = 0

    # -- vector <-> values -------------------------------------------------------------------
    def pack(self, values: dict) -> np.ndarray:
        return np.array([values[k] for k in self.keys], dtype=float)

    def values_of(self, g) -> dict:
        return {k: float(g[i]) for i, k in enumerate(self.keys)}

    def plant(self, values: dict):
        return plant_from(values, self.model, self.fixed)

    def offset(self, values: dict) -> float:
        return float(values.get("load_offset", self.fixed.get("load_offset", 0.0)))

    def bounds(self, g0) -> tuple:
        lo = np.full(len(g0), -np.inf)
        hi = np.full(len(g0), np.inf)
        for i, k in enumerate(self.keys):
            info = PARAMS[k]
            if info.positive:
                lo[i] = 1e-3 * abs(g0[i])
            elif not info.free_sign:
                lo[i] = 0.0
        return lo, hi

    # -- evaluations ----------------------------------------------------------------------------
    def residuals(self, g, Z) -> np.ndarray:
        values = self.values_of(g)
        self.n_eval += 1
        return self.pred.residuals(self.plant(values), Z, self.offset(values))

    def nuisance_jacobian(self, g, Z, r0) -> np.ndarray:
        """L (W, rows per window, 4): dr_w / dz_w by four grouped forward differences."""
        per_w = r0.shape[0] // self.W
        L = np.empty((self.W, per_w, 4))
        for c in range(4):
            h = np.full(self.W, _NUIS_STEP[c])
            if c == 2:
                h = np.where(Z[:, 2] + h > 1.0, -h, h)
            Zp = Z.copy()
            Zp[:, c] += h
            L[:, :, c] = (self.residuals(g, Zp) - r0).reshape(self.W, per_w) / h[:, None]
        return L

    def nuisance_step(self, g, Z, r0):
        """One damped Gauss-Newton step on every window's z_w (kept where it lowers the window's cost)."""
        per_w = r0.shape[0] // self.W
        L = self.nuisance_jacobian(g, Z, r0)
        R0 = r0.reshape(self.W, per_w)
        Zn = Z + lm_steps(L, R0, self.lam)
        Zn[:, 2] = np.clip(Zn[:, 2], -1.0, 1.0)
        r1 = self.residuals(g, Zn)
        R1 = r1.reshape(self.W, per_w)
        worse = ~(np.sum(R1 ** 2, axis=1) <= np.sum(R0 ** 2, axis=1))
        # Levenberg-Marquardt per window: a failed step raises its damping, a good one lowers it
        self.lam = np.where(worse, np.minimum(self.lam * 10.0, 1e6), np.maximum(self.lam / 3.0, _LM))
        if worse.any():
            Zn[worse] = Z[worse]
            R1[worse] = R0[worse]
        return Zn, R1.ravel(), L

    def settle(self, g, steps: int):
        """``steps`` Gauss-Newton steps on the initial states at g from :attr:`Z` (which they replace)."""
        r = self.residuals(g, self.Z)
        for _ in range(steps):
            self.Z, r, self.L = self.nuisance_step(g, self.Z, r)
        self._cache = {np.asarray(g, dtype=float).tobytes(): (r, self.Z.copy(), self.L)}
        return r

    # -- what least_squares calls -----------------------------------------------------------------
    def fun(self, g) -> np.ndarray:
        key = np.asarray(g, dtype=float).tobytes()
        if key in self._cache:
            return self._cache[key][0]
        Z = self.Z
        r = self.residuals(g, Z)
        L = None
        for _ in range(self.inner):
            Z, r, L = self.nuisance_step(g, Z, r)
        if len(self._cache) > 8:
            self._cache.clear()
        self._cache[key] = (r, Z, L)
        return r

    def jac(self, g) -> np.ndarray:
        """Kaufman's projected Jacobian at g (module docstring); also keeps G and L for the uncertainty."""
        g = np.asarray(g, dtype=float)
        r0 = self.fun(g)
        _, Z, L = self._cache[g.tobytes()]
        self.Z = Z.copy()  # least_squares asks for the Jacobian at accepted points only
        if L is None:
            L = self.nuisance_jacobian(g, Z, r0)
        lo, hi = self.bounds(g)
        cols = []
        for i, k in enumerate(self.keys):
            h = 1e-3 * max(abs(g[i]), self.scale.get(k, 0.0), 1e-12)
            if g[i] + h > hi[i]:
                h = -h
            gp = g.copy()
            gp[i] += h
            cols.append((self.residuals(gp, Z) - r0) / h)
        G = np.column_stack(cols)
        self.G, self.L = G, L
        return project(G, L)


def lm_steps(L: np.ndarray, R: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Levenberg-Marquardt steps of every window: argmin |L_w d + r_w|^2 + lam_w s_w^2 |d / T|^2, T the typical
    sizes :data:`_NUIS_TYPICAL` of the four initial-state components, s_w the largest singular value of L_w T
    (so the damping is in physical units: a component the residuals hardly see does not take a huge step),
    by the SVD of L_w T (singular values below 1e-10 of the largest dropped)."""
    T = np.asarray(_NUIS_TYPICAL)
    U, S, Vt = np.linalg.svd(L * T, full_matrices=False)
    smax = np.maximum(S[:, :1], 1e-300)
    keep = S > 1e-10 * smax
    f = np.where(keep, S / (S ** 2 + lam[:, None] * smax ** 2), 0.0)
    ur = np.einsum("wic,wi->wc", U, R)
    return -np.einsum("wcd,wc->wd", Vt, f * ur) * T


def project(G: np.ndarray, L: np.ndarray) -> np.ndarray:
    """G~_w = (I - L_w L_w^+) G_w for every window (rows of window w are the w-th block of G)."""
    W, per_w, _ = L.shape
    Gw = G.reshape(W, per_w, -1)
    # L_w^+ G_w by the SVD of each L_w (rank-revealing: a window that cannot see a component drops it)
    U, S, _ = np.linalg.svd(L, full_matrices=False)
    keep = S > 1e-10 * np.maximum(S[:, :1], 1e-300)
    U = U * keep[:, None, :]
    UtG = np.matmul(U.transpose(0, 2, 1), Gw)
    return (Gw - np.matmul(U, UtG)).reshape(G.shape)
