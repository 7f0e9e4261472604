"""An independent simulator of a drive with backlash, for the identification campaign.

Nothing here comes from gearplay's engines: fixed-step RK4 at a fine step (``substeps`` per
control sample), its own contact logic and its own controller, so that a log it writes tests
``gearplay identify`` against a plant that is *not* the model's:

* friction is smooth, F tanh(omega / eps) (steep: eps ~ 1e-3 rad/s), not Coulomb with sticking;
* the mesh is an elastic dead zone on the load side (k, c; it never pulls), or rigid teeth with
  impacts (restitution e, momentum conserved, plastic below ``V_STICK``) and a locked pair in
  contact that separates when the contact force would pull;
* encoders: floor((theta + n) / q) q, n Gaussian; a one-sample computation delay in the loop;
* the experiment of "someone else": a PD keeper on the motor encoder (speed from its own
  filtered difference) following slow sine reversals N A sin(2 pi t / T), plus a random-phase
  multisine, saturated at the torque limit (or gearplay experiment's reference N A (1 - cos) and
  multisine, run on this plant).

Equations (load-side deflection delta = theta_m / N - theta_l, b = beta / N)::

    elastic:  T_g = max(0, k (delta - b) + c delta')      delta > b
              T_g = min(0, k (delta + b) + c delta')      delta < -b,   else 0
    J_m omega_m' = u - B_m omega_m - F_m tanh(omega_m / eps_m) - T_g / N
    J_l omega_l' = T_g - B_l omega_l - F_l tanh(omega_l / eps_l)

    rigid, in contact on flank s (theta_m - N theta_l = s beta), omega_m = N omega_l:
    (J_m + J_l / N^2) omega_m' = u - B_m omega_m - F_m tanh(omega_m / eps_m) - (B_l omega_l + F_l tanh(omega_l / eps_l)) / N
    T_g = J_l omega_l' + B_l omega_l + F_l tanh(omega_l / eps_l); separation when s T_g < 0.
    impact at |theta_m - N theta_l| = beta with v = omega_m - N omega_l: the pair's momentum
    J_m omega_m + J_l omega_l / N is kept and v -> -e v (plastic if e |v| < V_STICK).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

V_STICK = 1e-4  # [rad/s] slower rebounds stick


@dataclass(frozen=True)
class TruePlant:
    """The true drive (SI; k, c on the load side; k = 0: rigid teeth)."""

    J_m: float
    J_l: float
    B_m: float
    B_l: float
    N: float
    beta: float
    F_m: float
    F_l: float
    k: float = 0.0
    c: float = 0.0
    e: float = 0.0
    eps_m: float = 1e-3
    eps_l: float = 1e-3

    def array(self):
        return np.array([self.J_m, self.J_l, self.B_m, self.B_l, self.N, self.beta, self.F_m, self.F_l, self.k, self.c,
                         self.e, self.eps_m, self.eps_l])


@dataclass(frozen=True)
class Rig:
    """Sensing, actuation and the keeper of the truth's experiment."""

    sample_rate: float = 10000.0
    duration: float = 20.0
    motor_counts: int = 2 ** 16
    load_counts: int = 2 ** 18
    motor_noise: float = 0.0
    load_noise: float = 0.0
    torque_limit: float = 1.0
    substeps: int = 20
    K_p: float = 0.0
    K_d: float = 0.0
    speed_filter: float = 50.0  # [Hz]
    ref_amplitude: float = 0.0  # load side [rad]
    ref_period: float = 5.0
    ref_from_rest: bool = False  # x = A (1 - cos(2 pi t / T)) (gearplay experiment's) instead of A sin(2 pi t / T)


@numba.njit(cache=True)
def _rhs(p, x, u, mode):
    Jm, Jl, Bm, Bl, N, beta, Fm, Fl, k, c = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]
    em, el = p[11], p[12]
    fm = Bm * x[1] + Fm * math.tanh(x[1] / em)
    if mode != 0:  # rigid pair on flank mode
        wl = x[1] / N
        fl = Bl * wl + Fl * math.tanh(wl / el)
        a = (u - fm - fl / N) / (Jm + Jl / (N * N))
        return x[1], a, wl, a / N
    fl = Bl * x[3] + Fl * math.tanh(x[3] / el)
    T = 0.0
    if k > 0.0:
        d = x[0] / N - x[2]
        dd = x[1] / N - x[3]
        b = beta / N
        if d > b:
            T = max(0.0, k * (d - b) + c * dd)
        elif d < -b:
            T = min(0.0, k * (d + b) + c * dd)
    return x[1], (u - fm - T / N) / Jm, x[3], (T - fl) / Jl


@numba.njit(cache=True)
def _rk4(p, x, u, mode, dt):
    k1 = _rhs(p, x, u, mode)
    x2 = np.empty(4)
    for i in range(4):
        x2[i] = x[i] + 0.5 * dt * k1[i]
    k2 = _rhs(p, x2, u, mode)
    for i in range(4):
        x2[i] = x[i] + 0.5 * dt * k2[i]
    k3 = _rhs(p, x2, u, mode)
    for i in range(4):
        x2[i] = x[i] + dt * k3[i]
    k4 = _rhs(p, x2, u, mode)
    out = np.empty(4)
    for i in range(4):
        out[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return out


@numba.njit(cache=True)
def _contact_force(p, x, u, mode):
    N, Bl, Fl, el = p[4], p[3], p[7], p[12]
    d = _rhs(p, x, u, mode)
    wl = x[1] / N
    return p[1] * d[3] + Bl * wl + Fl * math.tanh(wl / el)


@numba.njit(cache=True)
def _impact(p, x, side):
    Jm, Jl, N, e = p[0], p[1], p[4], p[10]
    mom = Jm * x[1] + Jl * x[3] / N
    v = x[1] - N * x[3]
    v2 = -e * v
    if abs(v2) < V_STICK:
        v2 = 0.0
    # J_m w_m + (J_l/N^2) (N w_l) = mom, w_m - N w_l = v2
    jl = Jl / (N * N)
    wm = (mom + jl * v2) / (Jm + jl)
    x[1] = wm
    x[3] = (wm - v2) / N
    x[0] = N * x[2] + side * p[5]  # on the flank
    return 0 if v2 != 0.0 else side


@numba.njit(cache=True)
def _advance_rigid(p, x, u, mode, dt):
    """One substep of the rigid plant: free flight with the impact located by bisection, or the locked pair."""
    N, beta = p[4], p[5]
    if mode != 0:
        xn = _rk4(p, x, u, mode, dt)
        xn[2] = (xn[0] - mode * beta) / N
        if mode * _contact_force(p, xn, u, mode) < 0.0:
            return xn, 0
        return xn, mode
    xn = _rk4(p, x, u, 0, dt)
    g = xn[0] - N * xn[2]
    if abs(g) <= beta:
        return xn, 0
    side = 1 if g > 0.0 else -1
    lo, hi = 0.0, dt
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        xm = _rk4(p, x, u, 0, mid)
        if abs(xm[0] - N * xm[2]) > beta:
            hi = mid
        else:
            lo = mid
    xm = _rk4(p, x, u, 0, hi)
    m = _impact(p, xm, side)
    rest = dt - hi
    if rest > 0.0:
        if m != 0:
            xm = _rk4(p, xm, u, m, rest)
            xm[2] = (xm[0] - m * beta) / N
        else:
            xm = _rk4(p, xm, u, 0, rest)
            if abs(xm[0] - N * xm[2]) > beta:  # a second contact within the rest: put it on the flank
                xm[0] = N * xm[2] + side * beta
    return xm, m


@numba.njit(cache=True)
def _run(p, rig, x0, u_ff, noise_m, noise_l, keeper, out_u, out_ym, out_yl, out_x):
    """The closed loop over len(u_ff) samples; writes the log columns and the true state."""
    h = 1.0 / rig[0]
    qm = 2.0 * math.pi / rig[1] if rig[1] > 0 else 0.0
    ql = 2.0 * math.pi / rig[2] if rig[2] > 0 else 0.0
    lim, sub = rig[3], int(rig[4])
    Kp, Kd, fc, A, Tp, rest = keeper[0], keeper[1], keeper[2], keeper[3], keeper[4], keeper[5]
    a = 1.0 - math.exp(-2.0 * math.pi * fc * h)
    N = p[4]
    rigid = p[8] == 0.0
    x = x0.copy()
    mode = 0
    w_est = 0.0
    y_prev = 0.0
    u_prev = 0.0
    for kk in range(len(u_ff)):
        t = kk * h
        ym = x[0] + noise_m[kk]
        yl = x[2] + noise_l[kk]
        if qm > 0.0:
            ym = math.floor(ym / qm) * qm
        if ql > 0.0:
            yl = math.floor(yl / ql) * ql
        out_ym[kk] = ym
        out_yl[kk] = yl
        for i in range(4):
            out_x[kk, i] = x[i]
        if kk > 0:
            w_est += a * ((ym - y_prev) / h - w_est)
        y_prev = ym
        # the keeper's command from this reading, applied from the next sample on (one sample of computation)
        u_apply = u_prev
        W = 2.0 * math.pi / Tp
        if rest > 0.0:
            ref = N * A * (1.0 - math.cos(W * t))
            vref = N * A * W * math.sin(W * t)
        else:
            ref = N * A * math.sin(W * t)
            vref = N * A * W * math.cos(W * t)
        u_new = Kp * (ref - (ym + 0.5 * qm)) + Kd * (vref - w_est) + u_ff[kk]
        u_prev = max(-lim, min(lim, u_new))
        out_u[kk] = u_apply
        dt = h / sub
        for _ in range(sub):
            if rigid:
                x, mode = _advance_rigid(p, x, u_apply, mode, dt)
            else:
                x = _rk4(p, x, u_apply, 0, dt)
    return x


def multisine(duration, rate, f_lo, f_hi, rms, n_lines=40, seed=0):
    """A random-phase multisine: n_lines log-spaced lines on the grid 1/duration in [f_lo, f_hi], given RMS [N m]."""
    rng = np.random.default_rng(seed)
    df = 1.0 / duration
    lines = np.unique(np.round(np.geomspace(f_lo, f_hi, n_lines) / df).astype(int))
    t = np.arange(int(round(duration * rate))) / rate
    u = np.zeros_like(t)
    for m in lines:
        u += np.sin(2 * np.pi * m * df * t + rng.uniform(0, 2 * np.pi))
    return u * (rms / np.sqrt(np.mean(u ** 2)))


def simulate_log(plant: TruePlant, rig: Rig, u_ff=None, seed=0, x0=None):
    """Run the truth's experiment; returns (log dict: t, torque, theta_m, theta_l; true state (n, 4))."""
    n = int(round(rig.duration * rig.sample_rate))
    if u_ff is None:
        u_ff = np.zeros(n)
    rng = np.random.default_rng(seed)
    nm = rng.normal(0.0, rig.motor_noise, n) if rig.motor_noise > 0 else np.zeros(n)
    nl = rng.normal(0.0, rig.load_noise, n) if rig.load_noise > 0 else np.zeros(n)
    x0 = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)
    out_u, out_ym, out_yl, out_x = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, 4))
    rig_a = np.array([rig.sample_rate, rig.motor_counts, rig.load_counts, rig.torque_limit, rig.substeps])
    keeper = np.array([rig.K_p, rig.K_d, rig.speed_filter, rig.ref_amplitude, rig.ref_period,
                       1.0 if rig.ref_from_rest else 0.0])
    _run(plant.array(), rig_a, x0, np.ascontiguousarray(u_ff, dtype=float), nm, nl, keeper, out_u, out_ym, out_yl, out_x)
    t = np.arange(n) / rig.sample_rate
    return {"t": t, "torque": out_u, "theta_m": out_ym, "theta_l": out_yl}, out_x


def write_csv(path, log, load_encoder=True):
    """The log as CSV (t, torque, theta_m[, theta_l]), 17 significant digits."""
    cols = ["t", "torque", "theta_m"] + (["theta_l"] if load_encoder else [])
    arr = np.column_stack([log[c] for c in cols])
    np.savetxt(path, arr, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
