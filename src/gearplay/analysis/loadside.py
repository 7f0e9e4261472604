"""The load side of the gear driven by a periodic motor angle: a describing function with memory.

In a backlash limit cycle of a drive whose controller acts on the motor (pid), the motor angle is
the filtered, nearly sinusoidal signal (the motor's inertia and the controller are the low-pass
part); the load's motion and the gear torque are not (the load coasts across the gap and is hit
at the flanks). This module takes the motor angle theta_m(t) as the input of the nonlinear element
and computes the periodic steady state of everything behind the gear, in motor-side units
(y = N theta_l, J' = J_l / N^2, B' = B_l / N^2, F' = F_l / N, beta the half play)::

    gap (|theta_m - y| < beta):  J' y'' = -B' y' - F' sign(y')       (stuck at y' = 0: no force)
    riding on flank s (theta_m - y = s beta):  y = theta_m - s beta, while s f >= 0,
        f = J' theta_m'' + B' theta_m' + F' sign(theta_m')          (the gear torque on the load)
    impact (the free load reaches flank s closing): y'+ = theta_m' + e* (theta_m' - y'-)

The motor's motion is the element's input; the gear torque's reaction on the motor is the
element's second output, fed back through the motor's dynamics in the harmonic balance
(:func:`residuals`). An impact of restitution e between the two bodies changes the load's speed by
(1 + e) mu / J' (theta_m' - y'), mu = J_m J' / (J_m + J') (momentum conserved), so relative to the
motor's (input) motion the load leaves at e* = (1 + e) J_m / (J_m + J') - 1 times the closing
speed, and rides on the flank when e* <= 0 (a plastic impact: the common speed is below the
motor's input speed, the motor catches up at once). e is ``plant.restitution`` (rigid teeth) or,
for an elastic mesh, the effective restitution exp(-2 zeta g(zeta)) of :mod:`gearplay.model.mesh`
(the mesh's compliance during the short contact left out). After an impact with e* (theta_m' - y')
below ``stick``, or one whose bounce would return within a grid step, the load rides (the finite
sequence of ever smaller bounces of the plant's ``stick_velocity``).

The gear torque on the load over the period is f = J' y'' + B' y' + F' sign(y') (the load's
momentum balance), so its harmonics follow from those of y and of sign(y'):
F_k = (J' (j k w)^2 + B' j k w) Y_k + F' S_k, impulses included.

The motor's equation, harmonic k (odd: half-wave symmetric cycles), with the pid's command
v = -(K_y y + K_m theta_m) of :meth:`gearplay.analysis.loop.PidLoop.gains`, V_k = -(K_y Y_k + K_m M_k),
and the applied torque u = sat(v) at the torque limit (U_k = V_k while |v(t)| stays below it; else
the harmonics of the clipped v(t) synthesised from its V_k: the saturation's describing function
for one harmonic; the conditional integration of pid's anti-windup is not represented)::

    R_k = (J_m s_k^2 + B_m s_k) M_k - U_k + F_k + F_m C_k = 0,   s_k = j k w

with C_k the harmonics of sign(theta_m'(t)) (the motor's Coulomb friction F_m). One harmonic
(M_1 = A) is the describing-function balance; more harmonics (``harmonics`` > 1) solve the
balance beyond the filtering hypothesis (an alternating frequency-time harmonic balance:
Cameron & Griffin 1989).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

N_GRID = 2048  # samples per period for the event search and the harmonics


@dataclass(frozen=True)
class LoadSide:
    """The load behind the gear, motor-side units (module docstring).

    Attributes
    ----------
    beta : float
        Half the play [rad, motor side].
    inertia, damping, coulomb : float
        J' = J_l / N^2 [kg m^2], B' = B_l / N^2 [N m s/rad], F' = F_l / N [N m] (the load's
        kinetic friction; sticking in the gap needs no breakaway level: nothing pushes).
    restitution : float
        e of an impact between the two bodies, in [0, 1].
    motor_inertia, motor_damping, motor_coulomb : float
        J_m, B_m, F_m of the motor (for :func:`residuals`).
    torque_limit : float or None
        The controller's torque limit [N m] (None: unlimited), for :func:`residuals`.
    """

    beta: float
    inertia: float
    damping: float
    coulomb: float
    restitution: float
    motor_inertia: float
    motor_damping: float
    motor_coulomb: float
    torque_limit: float | None = None

    @property
    def relative_restitution(self) -> float:
        """e* = (1 + e) J_m / (J_m + J') - 1, clipped at 0: the load's rebound off the motor's input motion."""
        return max(0.0, (1.0 + self.restitution) * self.motor_inertia / (self.motor_inertia + self.inertia) - 1.0)

    @classmethod
    def of_plant(cls, plant, torque_limit: float | None = None) -> "LoadSide":
        """The element of a :class:`~gearplay.model.params.PlantParams` (and the controller's torque limit [N m])."""
        n = plant.gear_ratio
        e = plant.restitution
        if plant.contact == "elastic":
            from gearplay.model.mesh import mesh_properties

            e = mesh_properties(plant).restitution
        return cls(plant.backlash, plant.load_inertia / n**2, plant.load_damping / n**2, plant.load_coulomb / n,
                   float(e), plant.motor_inertia, plant.motor_damping, plant.motor_coulomb, torque_limit)


class _Motor:
    """theta_m(t) = Re sum_i M_i exp(j k_i w t), k_i = 1, 3, 5, ... and its derivatives."""

    def __init__(self, M, w):
        self.M = np.asarray(M, dtype=complex)
        self.k = 2 * np.arange(self.M.size) + 1
        self.w = float(w)
        self.kw = self.k * self.w
        self._terms = [[(complex(m * (1j * kw) ** d), complex(0.0, kw)) for m, kw in zip(self.M, self.kw)] for d in range(3)]

    def __call__(self, t, d=0):
        if isinstance(t, float):  # the scalar path of the root finders: plain complex arithmetic
            return sum((c * cmath.exp(jkw * t)).real for c, jkw in self._terms[d])
        e = np.exp(1j * np.multiply.outer(np.asarray(t, dtype=float), self.kw))
        return ((e * ((1j * self.kw) ** d * self.M)).sum(axis=-1)).real


def _free(t, t0, y0, v0, side):
    """(y, v) of the free load from (t0, y0, v0): viscous + Coulomb deceleration until it stops (module docstring)."""
    jp, bp, fp = side.inertia, side.damping, side.coulomb
    tau = np.asarray(t, dtype=float) - t0
    s = math.copysign(1.0, v0) if v0 != 0.0 else 0.0
    if s == 0.0:
        return np.full_like(tau, y0), np.zeros_like(tau)
    if bp > 0.0:
        T = jp / bp
        c = fp / bp
        t_stop = T * math.log1p(abs(v0) / c) if c > 0 else math.inf
        tt = np.minimum(tau, t_stop)
        ex = np.exp(-tt / T)
        v = (v0 + s * c) * ex - s * c
        y = y0 + (v0 + s * c) * T * (1.0 - ex) - s * c * tt
    else:
        a = fp / jp
        t_stop = abs(v0) / a if a > 0 else math.inf
        tt = np.minimum(tau, t_stop)
        v = v0 - s * a * tt
        y = y0 + v0 * tt - 0.5 * s * a * tt * tt
    v = np.where(tau >= t_stop, 0.0, v)
    return y, v


def _first(mask) -> int:
    """The first True index of ``mask``, -1 if none."""
    if not mask.size:
        return -1
    i = int(np.argmax(mask))
    return i if mask[i] else -1


class _Walker:
    """The element's hybrid trajectory over a time window, segment by segment."""

    def __init__(self, side: LoadSide, motor: _Motor, stick: float):
        self.side, self.m, self.stick = side, motor, stick
        self.h = 2.0 * math.pi / motor.w / N_GRID
        self.xtol = 1e-13 * self.h * N_GRID  # [s]: 1e-13 of the period
        self.segments = []  # (kind, t0, t1, data)

    def force(self, t):
        """The gear torque on a riding load [N m, motor side]."""
        s = self.side
        mp = self.m(t, 1)
        sg = float((mp > 0) - (mp < 0)) if isinstance(mp, float) else np.sign(mp)
        return s.inertia * self.m(t, 2) + s.damping * mp + s.coulomb * sg

    def _grid_after(self, t0, t_end):
        tg = t0 + self.h * np.arange(1, int((t_end - t0) / self.h) + 1)
        tg = tg[tg < t_end]
        return np.r_[tg, t_end]

    def ride(self, t0, sig, t_end):
        """Ride on flank ``sig`` from t0 until the gear torque would pull; returns the separation time (or t_end)."""
        if sig * self.force(t0) < 0.0:
            return t0
        tg = self._grid_after(t0, t_end)
        i = _first(sig * self.force(tg) < 0.0)
        if i < 0:
            self.segments.append(("ride", t0, t_end, sig))
            return t_end
        a = float(t0 if i == 0 else tg[i - 1])
        fa = sig * self.force(a)
        t1 = a if fa < 0.0 else brentq(lambda t: sig * self.force(t), a, float(tg[i]), xtol=self.xtol)
        self.segments.append(("ride", t0, t1, sig))
        return t1

    def _gap(self, t, t0, y0, v0, sig):
        yy, _ = _free(np.array([t]), t0, y0, v0, self.side)
        return float(self.m(float(t)) - yy[0]) - sig * self.side.beta

    def fly(self, t0, y0, v0, t_end):
        """Free flight from (t0, y0, v0): (t_hit, flank, y'_hit) of the first flank contact, or (t_end, 0, 0)."""
        b = self.side.beta
        tg = self._grid_after(t0, t_end)
        y, _ = _free(tg, t0, y0, v0, self.side)
        g = self.m(tg) - y
        i = _first(np.abs(g) >= b)
        if i < 0:
            self.segments.append(("free", t0, t_end, (y0, v0)))
            return t_end, 0, 0.0
        sig = 1 if g[i] >= b else -1
        left = tg[i - 1] if i > 0 else None
        if left is None:  # in the first interval: a left end strictly inside the gap, off the rounding at t0
            for frac in (1e-9, 1e-6, 1e-3, 0.1, 0.5):
                if self._gap(t0 + frac * self.h, t0, y0, v0, sig) * sig < 0.0:
                    left = t0 + frac * self.h
                    break
            else:
                left = t0
        args = (t0, y0, v0, sig)
        if sig * self._gap(tg[i], *args) <= 0.0 or sig * self._gap(left, *args) >= 0.0:
            th = float(tg[i])  # on the flank to rounding at the grid point
        else:
            th = brentq(self._gap, float(left), float(tg[i]), args=args, xtol=self.xtol)
        _, vv = _free(np.array([th]), t0, y0, v0, self.side)
        self.segments.append(("free", t0, th, (y0, v0)))
        return th, sig, float(vv[0])

    def _collapses(self, t1, sig, away):
        """True if a bounce leaving at relative speed ``away`` returns within a grid step (ride instead)."""
        s = self.side
        mp = float(self.m(t1, 1))
        acc_free = -(s.damping * mp + s.coulomb * math.copysign(1.0, mp)) / s.inertia
        back = sig * (float(self.m(t1, 2)) - acc_free)  # > 0: the motor accelerates into the load
        return back > 0.0 and 2.0 * away / back < self.h

    def run(self, t0, state, t_end, max_events=20000):
        """Walk from t0 in ``state`` = ("ride", sig) or ("free", y0, v0) to t_end; returns the state at t_end."""
        t, n = t0, 0
        e = self.side.relative_restitution
        while t < t_end and n < max_events:
            n += 1
            if state[0] == "ride":
                sig = state[1]
                t1 = self.ride(t, sig, t_end)
                if t1 >= t_end:
                    return ("ride", sig)
                state = ("free", float(self.m(t1)) - sig * self.side.beta, float(self.m(t1, 1)))
                t = t1
                continue
            t1, sig, v = self.fly(t, state[1], state[2], t_end)
            if sig == 0:
                y, vv = _free(np.array([t_end]), t, state[1], state[2], self.side)
                return ("free", float(y[0]), float(vv[0]))
            mp = float(self.m(t1, 1))
            rel = mp - v
            away = e * abs(rel)
            pushes = sig * self.force(t1) >= 0.0
            if pushes and (away <= self.stick or self._collapses(t1, sig, away)):
                state = ("ride", sig)
            else:
                state = ("free", float(self.m(t1)) - sig * self.side.beta, mp + e * rel)
            t = t1
        if n >= max_events:
            raise RuntimeError("load-side element: event budget exceeded")
        return state

    def sample(self, t0, T, n=N_GRID):
        """y and y' on the uniform grid t0 + i T / n of one period, from the recorded segments."""
        tg = t0 + T * np.arange(n) / n
        y = np.full(n, np.nan)
        v = np.full(n, np.nan)
        for kind, a, b, data in self.segments:
            sel = (tg >= a) & (tg <= b)
            if not sel.any():
                continue
            if kind == "ride":
                y[sel] = self.m(tg[sel]) - data * self.side.beta
                v[sel] = self.m(tg[sel], 1)
            else:
                y[sel], v[sel] = _free(tg[sel], a, data[0], data[1], self.side)
        return y, v


def _state_vec(state, m, t, beta):
    if state[0] == "ride":
        return np.array([float(m(t)) - state[1] * beta, float(m(t, 1))])
    return np.array([state[1], state[2]])


@dataclass(frozen=True)
class Response:
    """The element's periodic response to a motor angle (harmonics k = 1, 3, 5, ...).

    Attributes
    ----------
    Y, F, S, C : complex arrays
        Harmonics (Re sum X_k e^{j k w t}) of y = N theta_l [rad], of the gear torque on the load
        f [N m, motor side], of sign(y') and of sign(theta_m').
    periodic : bool
        The walk converged to a periodic orbit (else the last period is used).
    y0, v0 : float
        y and y' at t = 0 of the last period (an initial state for a simulation).
    contact : bool
        The load touched a flank in the last period.
    """

    Y: np.ndarray
    F: np.ndarray
    S: np.ndarray
    C: np.ndarray
    periodic: bool
    y0: float
    v0: float
    contact: bool


def _harm(x, H):
    X = np.fft.rfft(x) * (2.0 / x.size)
    return X[1:2 * H:2]


def _shoot(walker, m, T, guess, beta, scale):
    """The half-wave symmetric orbit: (y0, y'0) at t = 0 with state(T/2) = -state(0) (Newton); None if not found."""
    from scipy.optimize import fsolve

    m0 = float(m(0.0))

    def state0(v):
        y0 = min(max(m0 + v[0] * scale[0], m0 - beta), m0 + beta)
        return ("free", y0, v[1] * scale[1])

    def f(v):
        walker.segments = []
        try:
            st = walker.run(0.0, state0(v), 0.5 * T)
        except (RuntimeError, ValueError, ArithmeticError):
            return [1e6, 1e6]
        y1, v1 = _state_vec(st, m, 0.5 * T, beta)
        st0 = state0(v)
        return [(y1 + st0[1]) / scale[0], (v1 + st0[2]) / scale[1]]

    v0 = [(guess[0] - m0) / scale[0], guess[1] / scale[1]]
    sol, _, ier, _ = fsolve(f, v0, full_output=True, xtol=1e-11)
    if ier != 1 or max(abs(x) for x in f(sol)) > 1e-8:
        return None
    return state0(sol)


def response(side: LoadSide, M, w: float, periods: int = 12, tol: float = 1e-7, shoot: bool = True) -> Response:
    """The element's periodic steady state for theta_m(t) = Re sum_i M_i e^{j (2i+1) w t}.

    Parameters
    ----------
    side : LoadSide
    M : complex array
        The motor angle's odd harmonics [rad].
    w : float
        omega [rad/s].
    periods : int
        At most this many periods are walked forward towards the periodic orbit; if it has not
        settled, the half-wave symmetric orbit is found by shooting (Newton on state(T/2) =
        -state(0)) if ``shoot``, which also finds orbits the forward walk does not settle on (an
        orbit without contact, the load at rest, does not count).
    tol : float
        Relative change of the state (y - theta_m, y') per period that counts as periodic.

    Returns
    -------
    Response

    Notes
    -----
    The walk starts on the half-wave symmetric branch: the load leaving the forward flank at the
    motor's peak forward speed. A motor amplitude too small to reach the load's flanks gives the
    orbit at rest (no contact, zero harmonics).
    """
    m = _Motor(M, w)
    T = 2.0 * math.pi / w
    H = m.M.size
    amp = float(np.sum(np.abs(m.M)))
    stick = 1e-7 * amp * w
    walker = _Walker(side, m, stick)
    tg = T * np.arange(N_GRID) / N_GRID
    i0 = int(np.argmax(m(tg, 1)))
    t = float(tg[i0])
    state = ("free", float(m(t)) - side.beta, float(m(t, 1)))
    t_next = T
    prev = None
    periodic = False
    scale = np.array([amp + side.beta, (amp + side.beta) * w])
    for _ in range(periods):
        walker.segments = []
        state = walker.run(t, state, t_next)
        vec = _state_vec(state, m, t_next, side.beta)
        rel = vec - np.array([float(m(t_next)), 0.0])
        if prev is not None and np.all(np.abs(rel - prev) <= tol * scale):
            periodic = True
            t = t_next
            break
        prev = rel
        t, t_next = t_next, t_next + T
    shot_used = False
    if not periodic and shoot:
        shot = _shoot(walker, m, T, _state_vec(state, m, t, side.beta), side.beta, scale)
        if shot is not None:
            state, t, periodic, shot_used = shot, 0.0, True, True
    # one more period, recorded (the periodic orbit)
    walker.segments = []
    y_start = _state_vec(state, m, t, side.beta)
    walker.run(t, state, t + T)
    y, v = walker.sample(t, T)
    mp = m(t + T * np.arange(N_GRID) / N_GRID, 1)
    contact = any(s[0] == "ride" for s in walker.segments) or len(walker.segments) > 1
    if shot_used and not contact:  # the shooting found the load at rest: not the orbit sought
        periodic = False
    k = m.k
    Y = _harm(y, H)
    S = _harm(np.sign(v), H)
    C = _harm(np.sign(mp), H)
    s_k = 1j * k * w
    F = (side.inertia * s_k**2 + side.damping * s_k) * Y + side.coulomb * S
    return Response(Y, F, S, C, periodic, float(y_start[0]), float(y_start[1]), bool(contact))


def residuals(side: LoadSide, gains, M, w: float, resp: Response | None = None) -> np.ndarray:
    """R_k of the motor's equation per harmonic (module docstring), complex, [N m].

    Parameters
    ----------
    side : LoadSide
    gains : callable
        omega -> (K_y, K_m), the controller's fundamental response
        (:meth:`gearplay.analysis.loop.PidLoop.gains`).
    M : complex array
        The motor angle's odd harmonics [rad].
    w : float
        omega [rad/s].
    resp : Response, optional
        The element's response (computed if not given).
    """
    resp = resp or response(side, M, w)
    M = np.asarray(M, dtype=complex)
    k = 2 * np.arange(M.size) + 1
    s = 1j * k * w
    Ky, Km = gains(k * w)
    V = -(Ky * resp.Y + Km * M)
    U = V if side.torque_limit is None else _saturated(V, side.torque_limit)
    return (side.motor_inertia * s * s + side.motor_damping * s) * M - U + resp.F + side.motor_coulomb * resp.C


def _saturated(V, limit: float):
    """The odd harmonics of clip(v(t), -limit, limit), v(t) = Re sum V_i e^{j (2i+1) theta} (V itself if |v| <= limit)."""
    H = V.size
    spec = np.zeros(N_GRID // 2 + 1, dtype=complex)
    spec[1:2 * H:2] = V * (N_GRID / 2.0)
    v = np.fft.irfft(spec, n=N_GRID)
    if np.max(np.abs(v)) <= limit:
        return V
    return _harm(np.clip(v, -limit, limit), H)
