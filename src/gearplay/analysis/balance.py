"""Harmonic balance: the crossings of a describing function's locus with a loop's Nyquist curve.

A loop with one nonlinearity of describing function N(A) and the linear part G(j omega) (from the
nonlinearity's output back to its input, negative feedback) has a first-harmonic periodic solution
x = A sin(omega t) where::

    Delta(omega, A) = 1 + N(A) G(j omega) = 0      <=>      G(j omega) = -1 / N(A)

i.e. where the curve -1 / N(A) (A from small to large) crosses the Nyquist curve of G. Each
crossing is a predicted limit cycle of amplitude A and frequency omega. More generally
(:mod:`gearplay.analysis.loadside`) Delta(omega, A) is any characteristic function, analytic in
s = j omega, whose zero in s is the quasi-linear loop's pole pair.

Stability (Loeb's criterion, Gelb & Vander Velde 1968 sec. 4.6; Slotine & Li 1991 sec. 5.5):
perturb A by dA at the crossing; the root s = j omega moves by ds = -(dDelta/dA) / (dDelta/ds) dA,
and dDelta/ds = -j dDelta/domega. The cycle is stable when a larger amplitude moves the root into
the left half plane (Re ds < 0 for dA > 0), which with Delta = U + j V is::

    dU/dA dV/domega - dU/domega dV/dA > 0

Derivatives are central differences in log omega and log A. The criterion is local; the
simulation check of :mod:`gearplay.analysis.cycles` is the ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Crossing:
    """One predicted limit cycle.

    Attributes
    ----------
    amplitude : float
        A, the amplitude of the nonlinearity's input (its unit: see ``input``).
    omega : float
        [rad/s].
    stable : bool
        Loeb's criterion (module docstring).
    residual : float
        |Delta| at the solution relative to the size of its terms.
    input : str
        What A is the amplitude of (e.g. ``"theta_m [rad]"``).
    extra : dict
        Formulation-specific numbers (the other signals' amplitudes, ...).
    """

    amplitude: float
    omega: float
    stable: bool
    residual: float
    input: str
    extra: dict = field(default_factory=dict)

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2.0 * math.pi)

    def as_dict(self) -> dict:
        return {"amplitude": self.amplitude, "frequency_hz": self.frequency_hz, "stable": self.stable,
                "residual": self.residual, "input": self.input, **self.extra}


def curve_intersections(g, q):
    """Where two polylines in the complex plane cross.

    Parameters
    ----------
    g, q : complex arrays, shapes (n,), (m,)
        The vertices of the two curves (e.g. G(j omega_i) and -1/N(A_j)).

    Returns
    -------
    list of (float, float)
        For each crossing, the fractional vertex indices (i + s, j + t) on ``g`` and ``q``.
    """
    g = np.asarray(g, dtype=complex)
    q = np.asarray(q, dtype=complex)
    ok_g = np.isfinite(g[:-1]) & np.isfinite(g[1:])
    a, da = g[:-1], np.diff(g)
    out = []
    for j in range(q.size - 1):
        b, db = q[j], q[j + 1] - q[j]
        if not (np.isfinite(b) and np.isfinite(db)):
            continue
        den = da.real * db.imag - da.imag * db.real
        r = b - a
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (r.real * db.imag - r.imag * db.real) / den
            t = (r.real * da.imag - r.imag * da.real) / den
        hit = np.nonzero(ok_g & (den != 0) & (s >= 0) & (s < 1) & (t >= 0) & (t < 1))[0]
        out.extend((float(i + s[i]), float(j + t[i])) for i in hit)
    return out


def _interp_log(grid, x):
    i = int(min(max(math.floor(x), 0), len(grid) - 2))
    f = x - i
    return float(grid[i] * (grid[i + 1] / grid[i]) ** f)


def refine(delta, w0: float, a0: float, a_min: float = 0.0):
    """Newton (``scipy.optimize.fsolve``) on Delta(omega, A) = 0 from (w0, a0), in log omega, log (A - a_min).

    Returns
    -------
    (omega, A, relative residual) or None if it did not converge.
    """
    from scipy.optimize import fsolve

    def unpack(v):
        return math.exp(min(max(v[0], -700.0), 700.0)), a_min + math.exp(min(max(v[1], -700.0), 700.0))

    def f(v):
        try:
            d = delta(*unpack(v))
        except (ArithmeticError, RuntimeError, ValueError):
            return [1e30, 1e30]
        if not np.isfinite(d):
            return [1e30, 1e30]
        return [d.real, d.imag]

    v0 = [math.log(w0), math.log(max(a0 - a_min, 1e-300))]
    with np.errstate(all="ignore"):
        sol, info, ier, _ = fsolve(f, v0, full_output=True, xtol=1e-12)
    if ier != 1:
        return None
    w, A = unpack(sol)
    try:
        return w, A, float(abs(delta(w, A)))
    except (ArithmeticError, RuntimeError, ValueError):
        return None


def loeb_stable(delta, w: float, A: float, a_min: float = 0.0, eps: float = 1e-4) -> bool:
    """Loeb's criterion at the crossing (omega, A) of Delta (module docstring)."""
    def d(lw, la):
        return delta(math.exp(lw), a_min + math.exp(la))

    lw, la = math.log(w), math.log(A - a_min)
    dA = (d(lw, la + eps) - d(lw, la - eps)) / (2 * eps)  # per log(A - a_min): same sign as per A
    dW = (d(lw + eps, la) - d(lw - eps, la)) / (2 * eps)
    return bool(dA.real * dW.imag - dW.real * dA.imag > 0.0)


def solve_balance(G, N, w_grid, a_grid, a_min: float, input_name: str, scale=None) -> list:
    """Every crossing of -1/N(A) with G(j omega), refined, with its stability.

    Parameters
    ----------
    G : callable
        omega [rad/s] (array) -> G(j omega) (complex array).
    N : callable
        A (array) -> N(A) (complex array), the describing function.
    w_grid, a_grid : arrays
        The frequencies and amplitudes to search (increasing).
    a_min : float
        The amplitude below which N = 0 (the dead zone's or the play's half-width; 0 if none).
    input_name : str
        For :attr:`Crossing.input`.
    scale : callable, optional
        (omega, A) -> the size of Delta's terms (default 1 + |N G|).

    Returns
    -------
    list of Crossing
    """
    def delta(w, A):
        return 1.0 + complex(np.asarray(N(np.array([A])))[0]) * complex(np.asarray(G(np.array([w])))[0])

    gw = np.asarray(G(w_grid))
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -1.0 / np.asarray(N(a_grid))
    found = []
    for fi, fj in curve_intersections(gw, q):
        w0, a0 = _interp_log(w_grid, fi), _interp_log(a_grid, fj)
        r = refine(delta, w0, a0, a_min)
        if r is None:
            continue
        w, A, res = r
        size = scale(w, A) if scale else 1.0 + abs(complex(np.asarray(N(np.array([A])))[0]) * complex(np.asarray(G(np.array([w])))[0]))
        if res > 1e-6 * size or not (w_grid[0] <= w <= w_grid[-1]):
            continue
        if any(abs(c.omega / w - 1) < 1e-6 and abs(c.amplitude / A - 1) < 1e-6 for c in found):
            continue
        found.append(Crossing(A, w, loeb_stable(delta, w, A, a_min), res / size, input_name))
    return sorted(found, key=lambda c: c.omega)
