"""Independent reference engine: scipy ``solve_ivp`` with event functions.

This is a second, deliberately separate path through the hybrid model of
:mod:`gearplay.model.plant`, used to cross-check the compiled engines
(:mod:`gearplay.sim.driver`, :mod:`gearplay.sim.dopri5`). It shares with them only
the *scenario*, the packed controller kernels (the controller is not what is
being checked) and the result format. The plant right-hand sides, the load
torque, the impact map, the gear torque and the mode rules are written again
here from the equations in the :mod:`gearplay.model.plant` docstring, and events
are located by scipy's event machinery instead of the engines' one-sided
bisection on the closed form / dense output.

Integration
-----------
One plant mode (and, in continuous control, one supervisor decision) at a
time: ``solve_ivp`` runs until a *terminal* event function fires, the reset
of that event is applied and integration restarts. In a contact mode only
(theta_m, omega_m) are integrated; the load follows exactly
(theta_l = (theta_m - sigma beta)/N, omega_l = omega_m/N).

Method: ``DOP853`` (Dormand-Prince 8(5,3)) at rtol = 1e-11, atol = 1e-13.
Between events every mode is smooth and non-stiff (the slowest rates are the
viscous ones, B/J ~ 0.1 1/s, the fastest the controller's, ~ lambda = 25 1/s
and the atan smoothing), so an explicit high-order method is both the most
accurate and the cheapest per digit; its 7th-order dense output lets scipy
locate event roots (brentq, xtol ~ 4 eps) on a polynomial whose error is of
the same order as the step's (~1e-11 relative). It is neither of the
compiled engines' methods (closed form for sampled data, DOPRI5 with its
4th-order dense output for continuous control): a different order, step
sequence and event location, so agreement is meaningful. Radau/LSODA would
add Jacobian work for a problem without stiffness (``gearplay.apps.bench`` runs
this module with other methods through :data:`METHOD`, :data:`RTOL`,
:data:`ATOL`).

Event functions (an event is a crossing to > 0, ``direction = +1``)::

    closure on flank s (backlash mode)      s (theta_m - N theta_l) - beta - g
    rigid separation (contact on flank s)   -s T_g - 1e-15 (1 + |T_m|)
    paper separation (contact on flank s)   -s omega_m - 1e-13
    supervisor switch (continuous control)  +/- phi(x) (see _paper_switch)

with the rounding guard g = 8e-16 (|theta_m| + N |theta_l| + beta): a
crossing smaller than the guards is no event, so a restart *on* the flank
after a bounce or a separation does not fire again. The guard decides only
*whether* the teeth meet; the impact is then located where the gap itself
reaches the flank (brentq on the dense output just before the guarded
root). Locating it at the guard would make it late by g/v, and the reset
onto the flank would hand the bodies that overshoot's energy at every
bounce: under a pressing torque a bounce sequence then never dies out
(v ~ sqrt(2 a g / (1 - e^2)), above the default stick_velocity once the
drive has turned ~10 rad).

Auxiliary terminal events make scipy's detection (sign change between the
ends of a step) safe against functions that cross twice inside one step:
the apex of the gap (s v_rel crossing zero downwards) restarts the
integration and, if the gap had crossed the flank inside the last step,
the closure is located there on the dense output (a graze); the valley
(s v_rel crossing zero upwards) restarts it at the bottom of each bounce,
so that the location of the next impact starts from a point below the
flank even when a whole (microscopic) flight fits in one step. At
every terminal event the supervisor is checked the same way (the closure
runs through the band beta - gap_tolerance < delta <= beta where the
contact-mode law takes over just before the teeth meet). In continuous
control the actuator limit (|u| = limit) also restarts the integration so
that the kink of the saturation is not inside a step.

Mode rules (mirroring the rules, not the code, of the compiled engine)
---------------------------------------------------------------------
* closure: the impact map (Newton restitution e, plastic below
  ``stick_velocity``) is applied and an ``impact`` row recorded; if the
  impact was plastic the bodies meet at zero relative speed and: ``paper``
  model: contact (exit on speed) if sigma omega_m > 0, otherwise, as for
  ``rigid``: contact (exit on torque) if sigma T_g >= 0 for the rigid
  motion, else backlash. A ``contact`` row is recorded when contact starts.
* exit: the state is put exactly on the flank; for the speed rule, if the
  free accelerations would push the bodies through the wall the contact
  stays, now with the torque rule, and nothing is recorded; otherwise
  ``separation`` (or, with beta = 0, ``flank-change`` to the other flank,
  exit on torque).
* start: backlash mode if beta > 0, else contact on the flank given by the
  sign of T_g.

Control
-------
Sampled data (``sample_rate > 0``): the torque is computed at each sample
t_k = k h from the state there, saturated and held; ``post_sample`` runs
after it; every sample interval is a separate integration. Continuous
(``sample_rate = 0``): the saturated law is evaluated inside the right-hand
side with the supervisor decision frozen per segment; a change of the
decision is a terminal event; the integration is also split at the
reference's discontinuity times (the law is evaluated 1e-12 s inside each
piece at its ends, so that no stage sees the other side of a jump). At a
plant event the torque of the reset rules is the law in force just before
it; the decision is taken again from the state after it. A supervisor that
switches back and forth on its surface (200 switches < 1e-9 s apart: a
sliding regime of the switching rule, which the frozen-decision model
cannot resolve) stops the run with a :class:`SimulationError`.

Controllers: the scenario's packed kernels
(:func:`gearplay.control.kernels.supervise` / ``law`` / ``post_sample``), or
a user object following :class:`gearplay.control.packing.Controller` (``mode``,
``torque``, optionally ``post_sample(t, x, u, mode)``) passed as
``simulate_reference(scenario, controller=obj)``; for it, and for any kind
other than paper-smc, a supervisor switch is found by bisection of the
decision itself.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from gearplay.model.config import Scenario
from gearplay.model.reference import breakpoints
from gearplay.results.result import Result, SimulationError

# event codes and output layout (the Result format; see gearplay.results.result)
from gearplay.layout import (EV_COLS, EVT_CONTACT, EVT_FLIP, EVT_IMPACT, EVT_SEPARATION, OUT_CMODE, OUT_COLS, OUT_PMODE,
                             OUT_S, OUT_T, OUT_THM, OUT_TL, OUT_TORQUE, OUT_TZOH, OUT_X1D, OUT_X3D, STATUS_EVENT_BUDGET,
                             STATUS_NONFINITE, STATUS_STEP_BUDGET, X_SIZE)
from gearplay.sim.scipy_parts import (_TOL_SPEED, _TOL_TORQUE, BounceWatch, _PackedController, _Plant, _UserController,
                                      _indicator, budgeted, drive)

__all__ = ["simulate_reference", "METHOD", "RTOL", "ATOL"]

# the defaults of simulate_reference's method / rtol / atol
METHOD = "DOP853"
RTOL = 1e-11
ATOL = 1e-13

_EXIT_TORQUE, _EXIT_SPEED = "torque", "speed"
_MAX_RESTARTS = 5_000_000  # integrations restarted (segments) in one run
_MAX_STUCK = 10_000  # restarts at one and the same instant
_CHATTER_DT = 1e-9  # s: supervisor switches closer than this count as chattering ...
_CHATTER_MAX = 200  # ... and this many in a row stop the run


# ----------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------
class _Run:
    def __init__(self, sc: Scenario, ctl, method: str = METHOD, rtol: float = RTOL, atol: float = ATOL):
        self.sc = sc
        self.method, self.rtol, self.atol = method, float(rtol), float(atol)
        self.pl = _Plant(sc)
        self.ctl = ctl
        sim = sc.simulation
        self.duration = float(sim.duration)
        self.out_dt = 1.0 / sim.output_rate
        self.n_out = int(np.floor(sim.duration * sim.output_rate + 1e-9)) + 1
        self.OUT = np.zeros((self.n_out, OUT_COLS))
        self.j = 0  # next output row
        self.events: list[tuple] = []
        self.max_events = int(sim.max_events)
        self.x = np.asarray(sim.initial_state, dtype=float).copy()
        self.mode = 0
        self.exit = _EXIT_TORQUE
        self.cmode = 0
        self.restarts = 0
        self.rate = float(sc.controller.sample_rate)
        self._h_hint = 1e-4
        self._chatter = 0
        self._bounces = BounceWatch(self.pl.e)
        self._t_sup = -math.inf
        self._stuck = 0
        self._t_last = math.nan

    # -- bookkeeping -----------------------------------------------------------
    def _budgeted(self, rhs, t0):
        """``rhs`` under the work budget (:func:`gearplay.sim.scipy_parts.budgeted`)."""
        return budgeted(rhs, t0, lambda t: self._fail(STATUS_STEP_BUDGET, t, self.x))

    def _fail(self, status, t, x):
        raise SimulationError.from_status(status, np.array([t, *x[:4]]), self.max_events)

    def _record(self, t, typ, side, vrel=0.0, eloss=0.0, bounced=False):
        self.events.append((t, typ, side, vrel, eloss, 1.0 if bounced else 0.0))

    def _check_budget(self, t, x):
        if len(self.events) > self.max_events:
            self._fail(STATUS_EVENT_BUDGET, t, x)

    def _sat(self, u):
        lim = self.ctl.limit
        return min(max(u, -lim), lim)

    def _write(self, t, x, u, s, x1d, x3d):
        r = self.OUT[self.j]
        r[OUT_T] = t
        r[OUT_THM:OUT_THM + X_SIZE] = x[:X_SIZE]
        r[OUT_TORQUE] = u
        r[OUT_PMODE] = self.mode
        r[OUT_CMODE] = self.cmode
        r[OUT_S] = s
        r[OUT_X1D] = x1d
        r[OUT_X3D] = x3d
        r[OUT_TL] = self.pl.TL(t)
        r[OUT_TZOH] = u  # sampled: a row at the end of a sample gets the next command (run_sampled)
        self.j += 1

    # -- mode logic (the rules of the plant.py docstring) -------------------------
    def _initial_mode(self, t, u):
        """Without play: contact on the flank the gear torque presses; on a flank at zero relative speed:
        contact as after a plastic impact (paper: leaving on speed if sigma omega_m > 0); else the gap."""
        pl = self.pl
        x = self.x
        self.mode, self.exit = 0, _EXIT_TORQUE
        if pl.beta == 0.0:
            x[2] = x[0] / pl.N
            x[3] = x[1] / pl.N
            self.mode = 1 if pl.gear_torque(t, x[1], u) >= 0.0 else -1
            return
        for s in (1, -1):
            tol = 8e-16 * (abs(x[0]) + pl.N * abs(x[2]) + pl.beta)
            if s * (x[0] - pl.N * x[2]) - pl.beta >= -tol and x[1] - pl.N * x[3] == 0.0:
                if pl.paper and s * x[1] > 0.0:
                    self.mode, self.exit = s, _EXIT_SPEED
                elif s * pl.gear_torque(t, x[1], u) >= 0.0:
                    self.mode = s
                if self.mode:
                    self.x = pl.full(x, s)
                return

    def _closure(self, t, x, sigma, u):
        pl = self.pl
        xa, vrel, eloss, bounced = pl.impact(x, sigma)
        self._record(t, EVT_IMPACT, sigma, vrel, eloss, bounced)
        self._bounces.see(self.events, t, x)
        self.x = xa
        if bounced:
            self.mode = 0
            return
        if pl.paper and sigma * xa[1] > 0.0:
            self.mode, self.exit = sigma, _EXIT_SPEED
        elif sigma * pl.gear_torque(t, xa[1], u) >= 0.0:
            self.mode, self.exit = sigma, _EXIT_TORQUE
        else:
            self.mode = 0
            return
        self._record(t, EVT_CONTACT, sigma)

    def _exit(self, t, x, u):
        pl = self.pl
        sigma = self.mode
        x = pl.full(x, sigma)  # exactly on the flank
        self.x = x
        if self.exit == _EXIT_SPEED:
            am, al = pl.free_acc(t, x, u)
            if sigma * (am - pl.N * al) > 0.0:  # the free motion would push through the wall
                self.exit = _EXIT_TORQUE
                return
        if pl.beta == 0.0:
            self._record(t, EVT_FLIP, -sigma)
            self.mode, self.exit = -sigma, _EXIT_TORQUE
            return
        self._record(t, EVT_SEPARATION, sigma)
        self.mode = 0

    # -- right-hand side and event functions of the current segment ---------------
    def _make(self, u_of):
        """RHS and event list for the current mode; u_of(t, x) gives the applied torque."""
        pl = self.pl
        mode = self.mode
        N, beta = pl.N, pl.beta
        Jm, Jl, Bm, Bl, J, B = pl.Jm, pl.Jl, pl.Bm, pl.Bl, pl.J, pl.B
        TL = pl.TL
        evs = []  # (function, key)
        if mode == 0:

            def rhs(t, y):
                u = u_of(t, y)
                return np.array([y[1], (u - Bm * y[1]) / Jm, y[3], (-Bl * y[3] - TL(t)) / Jl])

            for s in (1, -1):

                def close(t, y, s=s):
                    return s * (y[0] - N * y[2]) - beta - pl.gap_guard(y)

                def apex(t, y, s=s):
                    return s * (y[1] - N * y[3])

                def valley(t, y, s=s):
                    return s * (y[1] - N * y[3])

                close.direction = 1.0
                apex.direction = -1.0
                valley.direction = 1.0
                evs.append((close, ("close", s)))
                evs.append((apex, ("apex", s)))
                evs.append((valley, ("valley", s)))
            full = lambda y: y  # noqa: E731
        else:
            sig = mode

            def full(y):
                return (y[0], y[1], (y[0] - sig * beta) / N, y[1] / N)

            def rhs(t, y):
                u = u_of(t, full(y))
                return np.array([y[1], (u - B * y[1] - TL(t) / N) / J])

            if self.exit == _EXIT_SPEED:

                def ex(t, y):
                    return -sig * y[1] - _TOL_SPEED

            else:

                def ex(t, y):
                    u = u_of(t, full(y))
                    tl = TL(t)
                    wd = (u - B * y[1] - tl / N) / J
                    tg = Jl / N * wd + Bl / N * y[1] + tl
                    return -sig * tg - _TOL_TORQUE * (1.0 + abs(u))

            ex.direction = 1.0
            evs.append((ex, ("exit", sig)))
        return rhs, evs, full

    # -- one integration interval with the input policy fixed ---------------------
    def _interval(self, ta, tb, u_of, out_end, continuous, t_ctl=None):
        """Integrate from ta to tb, handling events; write rows j with t_j <= out_end.

        ``u_of(t, x)``: applied torque; ``continuous``: add supervisor and
        saturation events and re-decide the controller mode at restarts.
        """
        t = ta
        skip = set()
        while True:
            self.restarts += 1
            # no progress in time (restarts at one instant) is a failure long before the total budget
            self._stuck = self._stuck + 1 if t == self._t_last else 0
            self._t_last = t
            if self.restarts > _MAX_RESTARTS or self._stuck > _MAX_STUCK:
                self._fail(STATUS_STEP_BUDGET, t, self.x)
            if t >= tb:
                # the interval ended on an event: its remaining rows see the state after it
                while self.j < self.n_out and self.j * self.out_dt <= out_end + 1e-12 * (1.0 + out_end):
                    self._out_row(min(self.j * self.out_dt, tb), self.x.copy(), u_of, continuous, t_ctl)
                break
            rhs, evs, full = self._make(u_of)
            if continuous:
                evs += self._control_events(t_ctl)
            # restart events that fired at zero length stay off until time advances
            evs = [(f, k) for f, k in evs if k not in skip]
            y0 = self.pl.reduced(self.x, self.mode)
            # an exit condition already true at the start (the held torque jumped)
            imm = None
            for f, k in evs:
                if k[0] in ("close", "exit") and f(t, y0) > 0.0:
                    imm = k
                    break
            if imm is not None:
                skip = set()
                self._apply(imm, t, self.x, u_of(t, self.x))
                if continuous:
                    self.cmode = self.ctl.mode(t_ctl(t), self.x)
                continue
            fns = []
            for f, k in evs:
                f.terminal = True
                fns.append(f)
            # first step: the rest of the interval (sampled) or the last step size; the
            # error control rejects and shrinks it if needed (saves scipy's initial probe)
            h0 = tb - t if not continuous else min(tb - t, self._h_hint)
            # dense output only when a row falls strictly inside, or after an event
            tolb = 1e-12 * (1.0 + tb)
            want = continuous or (self.j < self.n_out and t + tolb < self.j * self.out_dt < tb - tolb)
            kw = dict(method=self.method, rtol=self.rtol, atol=self.atol, events=fns, first_step=h0)
            sol = solve_ivp(self._budgeted(rhs, t), (t, tb), y0, dense_output=want, **kw)
            if sol.status == 1 and not want:  # same integration again, now with the interpolant
                sol = solve_ivp(self._budgeted(rhs, t), (t, tb), y0, dense_output=True, **kw)
            if sol.status == -1:
                self._fail(STATUS_STEP_BUDGET, t, self.x)
            if sol.sol is not None and len(sol.sol.ts) >= 2:
                self._h_hint = max(float(np.max(np.diff(sol.sol.ts))), 1e-9)
            t_stop = float(sol.t[-1])
            key = None
            if sol.status == 1:
                for (f, k), te in zip(evs, sol.t_events):
                    if len(te) and te[-1] == t_stop:
                        key = k
                        break
            dense, t_ev, key = self._locate(sol, evs, t, t_stop, key)
            self._rows_until(t, t_ev, key, out_end, full, dense, u_of, continuous, t_ctl)
            if key is None:
                self.x = self.pl.full(sol.y[:, -1], self.mode)
                if not np.all(np.isfinite(self.x)):
                    self._fail(STATUS_NONFINITE, tb, self.x)
                break
            x_ev = np.asarray(full(dense(t_ev)), dtype=float)
            if not np.all(np.isfinite(x_ev)):
                self._fail(STATUS_NONFINITE, t_ev, x_ev)
            kind = key[0]
            if kind not in ("apex", "valley", "sat"):
                skip = set()
            if kind in ("close", "exit"):
                self._apply(key, t_ev, x_ev, u_of(t_ev, x_ev))
                self._check_budget(t_ev, self.x)
                if continuous:
                    self.cmode = self.ctl.mode(t_ctl(t_ev), self.x)
                t = t_ev
            elif kind == "sup":
                self._check_chatter(t_ev, x_ev)
                t, self.x, self.cmode = self._probe(dense, t_ev, full, t_ctl)
            else:  # apex / valley of the gap, actuator limit: a plain restart
                self.x = self.pl.full(self.pl.reduced(x_ev, self.mode), self.mode)
                if t_ev - t <= 1e-13 * (1.0 + abs(t)):
                    skip.add(key)
                else:
                    skip = set()
                t = t_ev
                if continuous:
                    self.cmode = self.ctl.mode(t_ctl(t), self.x)

    def _locate(self, sol, evs, t, t_stop, key):
        """(dense, t_ev, key): the interpolant of the integration that ended at t_stop and its event.

        A closure is refined on the interpolant; a crossing scipy cannot see,
        because the function crossed twice inside the last step (a graze of
        the flank, found at the apex, or the supervisor's band [beta - tol,
        beta] run through by the closure that ended the step) is found by
        :meth:`_missed` and wins if it comes first.
        """
        dense = sol.sol
        if dense is None:  # no event and no row inside: only the end state is needed
            y_end = sol.y[:, -1]

            def dense(tt, y_end=y_end):
                return y_end
        t_ev = t_stop
        if key is not None:
            if key[0] == "close":
                t_ev = self._refine_close(dense, t, t_ev, key[1])
            found = self._missed(evs, dense, t, t_ev, key)
            if found is not None and (key[0] in ("apex", "valley", "sat") or found[0] < t_ev):
                t_ev, key = found
                if key[0] == "close":
                    t_ev = self._refine_close(dense, t, t_ev, key[1])
        return dense, t_ev, key

    def _rows_until(self, t, t_ev, key, out_end, full, dense, u_of, continuous, t_ctl):
        """Output rows in [t, t_ev) after an event, or up to ``out_end`` without one."""
        lim = t_ev if key is not None else out_end
        while self.j < self.n_out:
            to = self.j * self.out_dt
            if key is not None and to >= t_ev:
                break
            if key is None and to > lim + 1e-12 * (1.0 + lim):
                break
            to = min(max(to, t), t_ev)
            x = np.asarray(full(dense(to)), dtype=float)
            self._out_row(to, x, u_of, continuous, t_ctl)

    def _check_chatter(self, t_ev, x_ev):
        """A supervisor that switches back and forth on its surface (a Filippov sliding regime of
        the switching law) has no well-defined event sequence: stop after _CHATTER_MAX fast switches."""
        self._chatter = self._chatter + 1 if t_ev - self._t_sup < _CHATTER_DT * (1.0 + abs(t_ev)) else 0
        self._t_sup = t_ev
        if self._chatter > _CHATTER_MAX:
            x = ", ".join(f"{v:.6g}" for v in x_ev)
            raise SimulationError(
                f"simulation stopped at t = {t_ev:.9g} s: the controller's supervisor chatters "
                f"({_CHATTER_MAX} switches less than {_CHATTER_DT:g} s apart, a sliding regime of the "
                f"switching law that continuous-time control cannot resolve); state (theta_m, omega_m, "
                f"theta_l, omega_l) = ({x})"
            )

    def _apply(self, key, t, x, u):
        if key[0] == "close":
            self._closure(t, x, key[1], u)
        else:
            self._exit(t, x, u)
        self._check_budget(t, self.x)

    def _missed(self, evs, dense, t0, t1, fired):
        """Earliest crossing (to > 0) before t1 in the last step of a crossing-type event."""
        best = None
        ts = dense.ts
        tlo = float(ts[-2]) if len(ts) >= 2 else t0
        for f, k in evs:
            if k[0] not in ("close", "sup") or k == fired:
                continue
            g1 = f(t1, dense(t1))
            if g1 <= 0.0:
                continue
            lo = tlo
            if f(lo, dense(lo)) > 0.0:
                lo = t0
                if f(lo, dense(lo)) > 0.0:
                    continue
            r = brentq(lambda tt: f(tt, dense(tt)), lo, t1, xtol=4 * np.finfo(float).eps, rtol=4 * np.finfo(float).eps)
            # brentq may land on either side; step to the first point past the crossing
            r = self._past(lambda tt: f(tt, dense(tt)) > 0.0, r, t1)
            if best is None or r < best[0]:
                best = (r, k)
        return best

    def _refine_close(self, dense, t0, tb, sigma):
        """The crossing of the flank itself (delta = sigma beta) just before the guarded detection at tb.

        The guard only decides *whether* there is an impact; locating it at the
        guard would make it late by guard/v and the reset would hand the bodies
        the energy of that overshoot at every bounce.
        """
        N, beta = self.pl.N, self.pl.beta

        def gu(tt):
            y = dense(tt)
            return sigma * (y[0] - N * y[2]) - beta

        yb = dense(tb)
        v = sigma * (yb[1] - N * yb[3])
        if v <= 0.0 or gu(tb) < 0.0:
            return tb
        lo = max(t0, tb - 4.0 * self.pl.gap_guard(yb) / v)
        if gu(lo) >= 0.0:
            lo = t0
            if gu(lo) >= 0.0:
                return tb
        eps = np.finfo(float).eps
        r = brentq(gu, lo, tb, xtol=4 * eps, rtol=4 * eps)
        return self._past(lambda tt: gu(tt) >= 0.0, r, tb)

    @staticmethod
    def _past(pred, r, hi):
        if pred(r):
            return r
        d = 4 * np.finfo(float).eps * max(1.0, abs(r))
        while r + d < hi:
            if pred(r + d):
                return r + d
            d *= 2.0
        return hi

    def _probe(self, dense, t_root, full, t_ctl):
        """State and new decision just past a supervisor switch found at t_root."""
        old = self.cmode
        d = 0.0
        base = 4 * np.finfo(float).eps * max(1.0, abs(t_root))
        dmax = 1e-10 * (1.0 + abs(t_root))
        while True:
            tt = t_root + d
            x = np.asarray(full(dense(tt)), dtype=float)
            m = self.ctl.mode(t_ctl(tt), x)
            if m != old or d >= dmax:
                return tt, self.pl.full(self.pl.reduced(x, self.mode), self.mode), m
            d = base if d == 0.0 else 4.0 * d

    # -- continuous control ----------------------------------------------------------
    def _control_events(self, t_ctl, full=None):
        """Switch and limit restarts of continuous control; ``full``: integrated vector -> state."""
        ctl, cmode, mode, pl = self.ctl, self.cmode, self.mode, self.pl
        if full is None:
            full = (lambda y: y) if mode == 0 else (lambda y: pl.full(y, mode))
        evs = []
        phi = ctl.switch_function(cmode)
        if phi is None:
            phi = _indicator(ctl, cmode)
        if phi is not None:
            f = lambda t, y, phi=phi: phi(t_ctl(t), full(y))  # noqa: E731
            f.direction = 1.0
            evs.append((f, ("sup",)))
        if math.isfinite(ctl.limit):
            lim = ctl.limit

            def sat(t, y):
                return abs(ctl.torque(t_ctl(t), full(y), cmode)[0]) - lim

            sat.direction = 0.0
            evs.append((sat, ("sat",)))
        return evs

    def _out_row(self, to, x, u_of, continuous, t_ctl):
        if continuous:
            ur, s, x1d, x3d = self.ctl.torque(t_ctl(to), x, self.cmode)
            self._write(to, x, self._sat(ur), s, x1d, x3d)
        else:
            _, _, x1d, x3d = self.ctl.torque(to, x, self.cmode)
            self._write(to, x, self._u, self._s, x1d, x3d)

    # -- the two loops ---------------------------------------------------------------
    def run_sampled(self):
        h = 1.0 / self.rate
        n = int(math.ceil(self.duration / h - 1e-9))
        for k in range(n):
            tk = k * h
            t_end = self.duration if k == n - 1 else min((k + 1) * h, self.duration)
            x = self.x.copy()
            self.cmode = self.ctl.mode(tk, x)
            ur, self._s, _, _ = self.ctl.torque(tk, x, self.cmode)
            u = self._u = self._sat(ur)
            self._zoh_from(tk, u)
            self.ctl.post_sample(tk, x, u, self.cmode)
            if k == 0:
                self._initial_mode(tk, u)
                self._out_row(0.0, self.x, None, False, None)
            self._interval(tk, t_end, lambda t, y, u=u: u, t_end, False)
        self._finish_outputs()
        # the last row: the command the controller computes at the end of the run
        t = self.duration
        cm = self.ctl.mode(t, self.x.copy())
        self._zoh_from(t, self._sat(self.ctl.torque(t, self.x.copy(), cm)[0]))

    def _zoh_from(self, t, u):
        """Rows written at time t (the end of the previous sample) hold torque_zoh = u, the command from t on."""
        i = self.j - 1
        while i >= 0 and self.OUT[i, OUT_T] >= t - 1e-15 * (1.0 + t):
            self.OUT[i, OUT_TZOH] = u
            i -= 1

    def run_continuous(self, breakpoints):
        ctl = self.ctl
        x = self.x
        self.cmode = ctl.mode(0.0, x)
        u0 = self._sat(ctl.torque(0.0, x, self.cmode)[0])
        self._initial_mode(0.0, u0)
        self.cmode = ctl.mode(0.0, self.x)
        edges = [0.0] + [float(b) for b in breakpoints if 0.0 < b < self.duration] + [self.duration]
        first = True
        for ta, tb in zip(edges[:-1], edges[1:]):
            eps = min(1e-12 * (1.0 + tb), 0.25 * (tb - ta))
            lo = ta + eps if ta > 0.0 else ta
            hi = tb - eps if tb < self.duration else tb

            def t_ctl(t, lo=lo, hi=hi):
                return lo if t < lo else (hi if t > hi else t)

            cmode_ref = self

            def u_of(t, x, t_ctl=t_ctl):
                return self._sat(ctl.torque(t_ctl(t), x, cmode_ref.cmode)[0])

            if ta > 0.0:
                self.cmode = ctl.mode(t_ctl(ta), self.x)
            if first:
                self._out_row(0.0, self.x, u_of, True, t_ctl)
                first = False
            self._interval(ta, tb, u_of, tb, True, t_ctl)
        self._finish_outputs()

    def _finish_outputs(self):
        # rows lost to rounding at the very end (t_j within 1e-12 of the duration)
        while self.j < self.n_out:
            t = self.duration
            _, _, x1d, x3d = self.ctl.torque(t, self.x, self.cmode)
            u = self._u if self.rate > 0 else self._sat(self.ctl.torque(t, self.x, self.cmode)[0])
            s = self._s if self.rate > 0 else self.ctl.torque(t, self.x, self.cmode)[1]
            self._write(t, self.x, u, s, x1d, x3d)

    def result(self) -> Result:
        ev = np.array(self.events, dtype=float).reshape(-1, EV_COLS)
        return Result.from_arrays(self.sc, self.OUT[: self.j], ev)


def simulate_reference(scenario: Scenario, controller=None, *, method: str = METHOD, rtol: float = RTOL,
                       atol: float = ATOL) -> Result:
    """Run ``scenario`` on the independent scipy path.

    Parameters
    ----------
    scenario : Scenario
        As for :func:`gearplay.sim.run.simulate`; the controller's
        ``sample_rate`` selects sampled-data (> 0) or continuous (= 0) control.
    controller : object, optional
        A user controller following :class:`gearplay.control.packing.Controller`
        (``mode(t, x)``, ``torque(t, x, mode)`` and optionally
        ``post_sample(t, x, u, mode)``); the scenario's ``torque_limit``
        is applied to its torque. Default: the scenario's packed controller.
    method, rtol, atol
        ``scipy.integrate.solve_ivp`` method and tolerances (default DOP853, 1e-11, 1e-13: tests' reference).

    Returns
    -------
    Result
        Same columns and event rows as the compiled engine.

    Raises
    ------
    SimulationError
        Event budget exceeded (naming time and state), state not finite, or the integrator failed.
    """
    from gearplay.sim.packing import check_initial_state

    check_initial_state(scenario)
    ctl = _PackedController(scenario) if controller is None else _UserController(controller, scenario)
    return drive(_Run(scenario, ctl, method, rtol, atol), scenario)
