"""The grey-box predictor: gearplay's compiled engine replaying the logged torque in short windows.

The log is cut into W contiguous windows of L samples. Window w starts at sample k_w from its own
initial state, four nuisance parameters z_w = (theta_m0, omega_m0, s_0, v_0)::

    theta_l0 = (theta_m0 - beta s_0) / N,     omega_l0 = (omega_m0 - v_0) / N,     s_0 in [-1, 1]

(s_0: where in the play the window starts, -1 / +1 on a flank; v_0 = omega_m0 - N omega_l0 the
relative speed), and ``gearplay.simulate`` runs the plant with ``controller.kind = "none"`` and
``torque_input`` = the logged torque of the window (a zero-order hold per sample), output at every
sample. So the prediction never runs open loop for longer than one window: a closed-loop log's drift
(a free mass under a torque replay integrates any model error twice) does not build up.

Residuals, sample i of window w, every ``stride``-th sample (after ``burn`` samples), signal s::

    r_m = (theta_m(i) - y_m(k_w + i)) / sigma_m,     r_l = (theta_l(i) + o_l - y_l(k_w + i)) / sigma_l

with y the *centred* readings (reading + q / 2: the floor of a counter reads q / 2 low on average) and
o_l the load encoder's zero. The Jacobian is a forward difference: one run of all windows per global
parameter, and four for the nuisance parameters (component c of every window at once: the windows
do not share them), assembled as a sparse matrix.

Windows run on a thread pool (the compiled loop releases the GIL).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

__all__ = ["Windows", "make_windows", "Predictor", "NUISANCE"]

NUISANCE = ("theta_m0", "omega_m0", "s0", "v0")


@dataclass(frozen=True)
class Windows:
    """Window starts (sample indices), length L [samples], residual stride and burn-in [samples]."""

    starts: np.ndarray
    length: int
    stride: int
    burn: int = 0

    @property
    def count(self) -> int:
        return int(self.starts.shape[0])

    def rows(self) -> np.ndarray:
        """The sample offsets i within a window that carry residuals."""
        return np.arange(self.burn, self.length, self.stride)


def make_windows(n: int, rate: float, window_s: float, score=None, max_rate: float = 2500.0) -> Windows:
    """Windows of ``window_s`` seconds over n samples, residuals every ``stride = ceil(rate / max_rate)`` samples.

    Without ``score`` the windows are contiguous. With ``score`` (one value per sample, lower = a better
    start) the log is cut into slots of 1.2 L and each window starts at the best-scored sample of the
    first 0.2 L of its slot: an engine run starts with the teeth at most on a flank (never with the mesh
    deflected), so a window should not start in the middle of an engagement.
    """
    L = max(20, int(round(window_s * rate)))
    L = min(L, n - 1)
    stride = max(1, int(math.ceil(rate / max_rate)))
    if score is None:
        W = max(1, (n - 1) // L)
        return Windows(starts=np.arange(W, dtype=np.int64) * L, length=L, stride=stride)
    slot = L + max(1, L // 5)
    W = max(1, (n - 1 - L) // slot + 1)
    starts = []
    for w in range(W):
        a = w * slot
        b = min(a + slot - L, n - 1 - L)
        starts.append(a + int(np.argmin(score[a:b + 1])) if b >= a else min(a, n - 1 - L))
    return Windows(starts=np.asarray(starts, dtype=np.int64), length=L, stride=stride)


class Predictor:
    """Runs windows of the log through the engine and forms residuals (module docstring).

    Parameters
    ----------
    template : Scenario
        The replay scenario: ``controller.kind = "none"``, ``sample_rate`` = the log's, no
        ``[sensors]``; its plant is replaced per evaluation.
    torque, y_m, y_l : ndarray
        The log's torque [N m] and centred readings [rad] (y_l None: motor encoder only).
    windows : Windows
    sigma : (float, float)
        Residual scales of the motor and load angle [rad].
    workers : int
        Threads.
    """

    def __init__(self, template, torque, y_m, y_l, windows: Windows, sigma=(1.0, 1.0), workers: int = 2):
        self.template = template
        self.torque = np.ascontiguousarray(torque, dtype=np.float64)
        self.y_m = y_m
        self.y_l = y_l
        self.windows = windows
        self.sigma = tuple(float(s) for s in sigma)
        self.workers = max(1, int(workers))
        self.rows = windows.rows()
        self.n_sig = 2 if y_l is not None else 1
        self._pool = ThreadPoolExecutor(max_workers=self.workers) if self.workers > 1 else None
        L = windows.length
        self._sim = template.simulation.__class__(**{**template.simulation.__dict__, "duration": L / template.controller.sample_rate,
                                                       "output_rate": template.controller.sample_rate,
                                                       "max_events": max(1000, 20 * L)})

    def select(self, keep) -> None:
        """Keep only the windows ``keep`` (a boolean mask or indices)."""
        w = self.windows
        self.windows = Windows(starts=w.starts[keep], length=w.length, stride=w.stride, burn=w.burn)

    def close(self):
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    @property
    def n_residuals(self) -> int:
        return self.windows.count * len(self.rows) * self.n_sig

    # -- one window --------------------------------------------------------------------
    def initial_state(self, plant, z) -> tuple:
        """(theta_m, omega_m, theta_l, omega_l) of nuisance z = (theta_m0, omega_m0, s0, v0)."""
        N, beta = plant.gear_ratio, plant.backlash
        s0 = min(1.0, max(-1.0, float(z[2])))
        return (float(z[0]), float(z[1]), (float(z[0]) - beta * s0) / N, (float(z[1]) - float(z[3])) / N)

    def run_window(self, plant, w: int, z, full: bool = False):
        """(theta_m, theta_l) predicted at the window's samples (all L of them with ``full``, else the residual rows)."""
        from gearplay.results.result import SimulationError
        from gearplay.sim.run import simulate

        k0 = int(self.windows.starts[w])
        L = self.windows.length
        sim = self._sim.__class__(**{**self._sim.__dict__, "initial_state": self.initial_state(plant, z)})
        sc = self.template.replace(plant=plant, simulation=sim)
        try:
            res = simulate(sc, torque_input=self.torque[k0:k0 + L])
        except (SimulationError, ValueError):
            n = L if full else len(self.rows)
            return np.full(n, np.nan), np.full(n, np.nan)
        idx = np.arange(L) if full else self.rows
        return res.theta_m[idx], res.theta_l[idx]

    def run_all(self, plant, Z, full: bool = False) -> tuple:
        """Predictions of every window: arrays (W, n_rows) of theta_m and theta_l."""
        W = self.windows.count
        parts = self._map(lambda w: self.run_window(plant, w, Z[w], full), range(W))
        return np.array([p[0] for p in parts]), np.array([p[1] for p in parts])

    def _map(self, fn, items):
        if self._pool is None:
            return [fn(i) for i in items]
        return list(self._pool.map(fn, items))

    # -- residuals ------------------------------------------------------------------------
    def measured(self) -> tuple:
        """(W, n_rows) arrays of the centred readings at the residual rows (y_l None without a load encoder)."""
        idx = self.windows.starts[:, None] + self.rows[None, :]
        return self.y_m[idx], (self.y_l[idx] if self.y_l is not None else None)

    def residuals(self, plant, Z, offset: float = 0.0) -> np.ndarray:
        """The residual vector: per window, r_m at its rows then r_l (module docstring); NaN -> large."""
        pm, pl = self.run_all(plant, Z)
        mm, ml = self.measured()
        rm = (pm - mm) / self.sigma[0]
        if ml is None:
            r = rm
        else:
            rl = (pl + offset - ml) / self.sigma[1]
            r = np.concatenate([rm, rl], axis=1)
        r = r.ravel()
        bad = ~np.isfinite(r)
        if bad.any():
            r[bad] = 1e6
        return r
