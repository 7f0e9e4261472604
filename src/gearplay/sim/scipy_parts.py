"""The scipy engine's plant and controller adapters, written again from the equations.

:class:`_Plant` re-implements the hybrid plant of :mod:`gearplay.model.plant`
from its docstring equations in plain numpy (no shared code with the
compiled engines: it is the independent check); :class:`_PackedController`
runs a packed built-in controller's kernels from Python, :class:`_UserController`
a plain-Python :class:`gearplay.control.packing.Controller`.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay.model.config import Scenario

# rounding guards of the event functions (a crossing smaller than this is no event)
_EPS_GAP = 8e-16  # relative to |theta_m| + N |theta_l| + beta
_TOL_SPEED = 1e-13  # rad/s
_TOL_TORQUE = 1e-15  # N m, relative to 1 + |T_m|


#: The reference solvers' work budget (:func:`budgeted`): evaluations allowed at once, and the least
#: simulated time [s] per further evaluation (legitimate runs need ~1e-5 s or more per evaluation).
WORK_FLOOR = 50_000
WORK_RATE = 1e-8


def budgeted(rhs, t0, fail):
    """``rhs`` under a work budget: after :data:`WORK_FLOOR` evaluations in one integration from ``t0`` the
    solver must have advanced at least :data:`WORK_RATE` s of simulated time per evaluation on average, else
    ``fail(t)`` is called (it raises): a plant too stiff for an explicit reference solver would otherwise
    never return. Deterministic (evaluations, not wall time)."""
    count = [0]

    def f(t, y):
        count[0] += 1
        if count[0] > WORK_FLOOR and count[0] > WORK_FLOOR + (t - t0) / WORK_RATE:
            fail(t)
        return rhs(t, y)

    return f


#: an unresolved bounce (:class:`BounceWatch`): at most this long after the previous bounce [s, relative to 1 + |t|] ...
ZENO_DT = 1e-6
#: ... and this many in a row stop the run
ZENO_MAX = 200


class BounceWatch:
    """Stops a run whose teeth chatter in bounces the event functions cannot resolve.

    After a bounce with separation speed w = e |v| the free flight rises w^2 / (2 a) above the flank; when
    that is below the rounding guard of the gap event (``_EPS_GAP``) the flight is never seen, and the
    next impact is found only once the teeth have gone through the flank by the guard, at a speed
    ~ sqrt(2 a g) that restitution cannot bring below ``stick_velocity``: a Zeno sequence of impacts
    ~1e-8 s apart that would take the whole event budget at milliseconds per event. An impact is
    *unresolved* if it bounced, follows a bounce on the same flank within :data:`ZENO_DT` and is faster
    than twice the separation speed that bounce left (a resolved flight returns at that speed);
    :data:`ZENO_MAX` of them in a row raise the one-line :class:`SimulationError`.
    """

    def __init__(self, restitution: float):
        self.e = float(restitution)
        self.count = 0

    def see(self, events: list, t: float, x) -> None:
        """After the impact ``events[-1]`` (recorded at time ``t``, state ``x`` just before it)."""
        from gearplay.layout import EVT_IMPACT
        from gearplay.results.result import SimulationError

        ev = events[-1]
        prev = events[-2] if len(events) > 1 else None
        unresolved = (ev[5] and prev is not None and prev[1] == EVT_IMPACT and prev[5] and prev[2] == ev[2]
                      and ev[0] - prev[0] < ZENO_DT * (1.0 + abs(ev[0])) and abs(ev[3]) > 2.0 * self.e * abs(prev[3]))
        self.count = self.count + 1 if unresolved else 0
        if self.count > ZENO_MAX:
            state = ", ".join(f"{v:.6g}" for v in x[:4])
            raise SimulationError(
                f"simulation stopped at t = {t:.9g} s: the teeth chatter ({ZENO_MAX} bounces in a row less than "
                f"{ZENO_DT:g} s apart whose flights are below the reference engine's resolution: a Zeno sequence; "
                f"a larger plant.stick_velocity or a smaller plant.restitution ends it); state (theta_m, omega_m, "
                f"theta_l, omega_l) = ({state})")


# ----------------------------------------------------------------------------
# the plant, written again from the plant.py docstring equations
# ----------------------------------------------------------------------------
class _Plant:
    def __init__(self, sc: Scenario):
        p = sc.plant
        self.Jm = float(p.motor_inertia)
        self.Jl = float(p.load_inertia)
        self.Bm = float(p.motor_damping)
        self.Bl = float(p.load_damping)
        self.N = float(p.gear_ratio)
        self.beta = float(p.backlash)
        self.e = float(p.restitution)
        self.paper = p.contact == "paper"
        self.vstick = float(p.stick_velocity)
        self.J = self.Jm + self.Jl / self.N**2
        self.B = self.Bm + self.Bl / self.N**2
        d = sc.disturbance
        # T_L(t) = T0 + A sin(W t + phi)
        self.T0, self.A, self.W, self.phi = 0.0, 0.0, 0.0, 0.0
        if d.kind == "sine":
            self.T0, self.A, self.W, self.phi = float(d.offset), float(d.amplitude), 2 * math.pi / d.period, float(d.phase)
        elif d.kind == "constant":
            self.T0 = float(d.offset + d.amplitude)

    def TL(self, t):
        if self.A == 0.0:
            return self.T0
        return self.T0 + self.A * math.sin(self.W * t + self.phi)

    def full(self, y, mode):
        """4-state from the integrated state of ``mode``."""
        if mode == 0:
            return np.array(y[:4], dtype=float)
        return np.array([y[0], y[1], (y[0] - mode * self.beta) / self.N, y[1] / self.N])

    def reduced(self, x, mode):
        return np.array(x[:4] if mode == 0 else x[:2], dtype=float)

    def free_acc(self, t, x, u):
        """Backlash mode (eq 14): (domega_m/dt, domega_l/dt)."""
        return (u - self.Bm * x[1]) / self.Jm, (-self.Bl * x[3] - self.TL(t)) / self.Jl

    def contact_acc(self, t, wm, u):
        """Contact mode (eq 6): domega_m/dt of the rigid body."""
        return (u - self.B * wm - self.TL(t) / self.N) / self.J

    def gear_torque(self, t, wm, u):
        """T_g = J_l domega_l/dt + B_l omega_l + T_L of the rigid motion (eq 3)."""
        wdl = self.contact_acc(t, wm, u) / self.N
        return self.Jl * wdl + self.Bl * wm / self.N + self.TL(t)

    def gap_guard(self, x):
        return _EPS_GAP * (abs(x[0]) + self.N * abs(x[2]) + self.beta) + 1e-300

    def impact(self, x, sigma):
        """Newton impact on flank sigma; returns (x_after, v_rel, energy lost, bounced)."""
        m1 = self.Jm
        m2 = self.Jl / self.N**2
        v1 = x[1]
        v2 = self.N * x[3]
        vrel = v1 - v2
        e = self.e
        if abs(vrel) < self.vstick:
            e = 0.0
        M = m1 + m2
        p = m1 * v1 + m2 * v2
        if e == 0.0:
            w1 = w2 = p / M
        else:
            # velocities after: momentum kept, relative velocity -e vrel
            w1 = (p - m2 * e * vrel) / M
            w2 = (p + m1 * e * vrel) / M
        xa = np.array([x[0], w1, (x[0] - sigma * self.beta) / self.N, w2 / self.N])
        mu = m1 * m2 / M
        return xa, vrel, 0.5 * mu * (1.0 - e * e) * vrel * vrel, e > 0.0



# ----------------------------------------------------------------------------
# controllers: packed kernels or a user object (the Controller protocol)
# ----------------------------------------------------------------------------
class _PackedController:
    """A controller spec's kernels called from Python (the scipy engine's view of a packed controller)."""

    def __init__(self, sc: Scenario, spec=None):
        from gearplay.control.registry import CONTROLLERS, spec_of
        from gearplay.control.paper_smc import PS_READING
        from gearplay.layout import K_BETA, K_GAPTOL, K_LIMIT, K_N, LOG_SIZE, XH_SIZE
        from gearplay.sim.packing import packed

        spec = spec or spec_of(sc.controller.kind)
        _, _, self.R, self.RT, self.RV, self.C, self.CS, _ = packed(sc, spec)
        self._sup, self._law, self._post = spec.kernels()
        self._post_log = spec.post_reads_log
        self.limit = float(self.C[K_LIMIT])
        self.is_paper = spec is CONTROLLERS["paper-smc"]
        self._N = float(self.C[K_N])
        self._beta = float(self.C[K_BETA])
        self._tol = float(self.C[K_GAPTOL])
        self._literal = self.is_paper and self.C[PS_READING] == 1.0
        self._y = np.full(XH_SIZE, np.nan)  # the kernels' record XH: the exact state, no estimator
        self._log = np.zeros(LOG_SIZE)

    def _record(self, x):
        self._y[:4] = x
        return self._y

    def mode(self, t, x):
        return int(self._sup(self.C, self.CS, float(t), self._record(x)))

    def torque(self, t, x, cmode):
        from gearplay.layout import LOG_S, LOG_X1D
        from gearplay.model.reference import load_reference

        self._log[:] = 0.0
        u = self._law(self.C, self.CS, float(t), self._record(x), int(cmode), self.R, self.RT, self.RV, self._log)
        x3d = load_reference(self.R, self.RT, self.RV, float(t), False)[0]
        return float(u), float(self._log[LOG_S]), float(self._log[LOG_X1D]), float(x3d)

    def post_sample(self, t, x, u, cmode):
        args = (self.C, self.CS, float(t), self._record(x), float(u), int(cmode))
        if self._post_log:
            args += (self._log,)  # the record of the last torque call, the sample's
        self._post(*args)

    def switch_function(self, cmode):
        """Continuous phi(t, x) > 0 iff the decision differs from ``cmode``, or None."""
        if not self.is_paper:
            return None
        return _paper_switch(self._N, self._beta, self._tol, self._literal, cmode)


def _paper_switch(N, beta, tol, literal, cmode):
    """Switching function of ``paper_supervise`` (control/paper_smc.py).

    The contact-mode law runs iff (a_p >= 0 and q_p > 0) or (a_n >= 0 and q_n > 0)
    with a_p = tol - |delta - beta|, a_n = tol - |delta + beta|, q_p = x2
    (corrected) or x1 (literal), q_n = -x2. phi_CM = max(min(a_p, q_p), min(a_n, q_n))
    is continuous, >= 0 under CM and <= 0 under BM; the event function is
    phi_CM while the backlash law runs and -phi_CM while the contact law runs.
    """
    sgn = 1.0 if cmode == 1 else -1.0  # BM = 1 in paper_smc

    def phi(t, x):
        delta = x[0] - N * x[2]
        ap = tol - abs(delta - beta)
        an = tol - abs(delta + beta)
        qp = x[0] if literal else x[1]
        return sgn * max(min(ap, qp), min(an, -x[1]))

    return phi


class _UserController:
    def __init__(self, obj, sc: Scenario):
        from gearplay.model.reference import pack

        self.obj = obj
        lim = sc.controller.torque_limit
        self.limit = math.inf if lim is None else float(lim)
        self.is_paper = False
        self.R, self.RT, self.RV = pack(sc.reference)

    def mode(self, t, x):
        return int(self.obj.mode(float(t), np.array(x, dtype=float)))

    def torque(self, t, x, cmode):
        from gearplay.model.reference import load_reference

        r = self.obj.torque(float(t), np.array(x, dtype=float), int(cmode))
        u, s, x1d = ((tuple(r) if isinstance(r, (tuple, list)) else (r,)) + (0.0, 0.0))[:3]
        x3d = load_reference(self.R, self.RT, self.RV, float(t), False)[0]
        return float(u), float(s), float(x1d), float(x3d)

    def post_sample(self, t, x, u, cmode):
        fn = getattr(self.obj, "post_sample", None)
        if fn is not None:
            fn(float(t), np.array(x, dtype=float), float(u), int(cmode))

    def switch_function(self, cmode):
        return None


def _indicator(ctl, cmode):
    """Generic switching function: +1 where the decision differs from ``cmode``, else -1."""

    def phi(t, x):
        return 1.0 if ctl.mode(t, x) != cmode else -1.0

    return phi




def drive(run, scenario: Scenario):
    """Run ``run`` (a scipy engine's run object) as the scenario's control asks: sampled (rate > 0) or
    continuous; the Result names the engine (``scipy`` / ``scipy-realistic``) and its work."""
    import dataclasses
    import time

    from gearplay.model.reference import breakpoints

    t0 = time.perf_counter()
    if scenario.controller.sample_rate > 0:
        run.run_sampled()
    else:
        run.run_continuous(breakpoints(scenario.reference, scenario.simulation.duration))
    res = run.result()
    name = "scipy" if scenario.plant.is_ideal else "scipy-realistic"
    return dataclasses.replace(res, engine=name, stats={"wall_s": time.perf_counter() - t0, "events": len(res.events_raw),
                                                        "segments": int(run.restarts)})
