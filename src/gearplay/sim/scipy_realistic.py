"""Independent reference engine for the realistic plant: scipy ``solve_ivp`` with terminal events.

The realistic plant (elastic mesh that never pulls, bearing friction with
sticking, an optional Stribeck curve) is specified in the docstring of
:mod:`gearplay.model.realistic`. This module writes those rules *again* from
the equations, in plain numpy/Python, as a cross-check of the exact
sampled-data engine (:mod:`gearplay.sim.realistic_loop` with
:mod:`gearplay.sim.linprop`). It shares nothing with them but the scenario,
the controller kernels (:class:`gearplay.sim.scipy_parts._PackedController`),
the ideal plant's impact map and load torque written again in
:class:`gearplay.sim.scipy_parts._Plant`, and the output bookkeeping of
:class:`gearplay.sim.scipy_engine._Run` (rows, zero-order-hold column, the two
control loops). It is used by :func:`gearplay.sim.run.simulate` for

* ``engine = "reference"`` with a realistic plant (any sample rate), and
* continuous-time control (``sample_rate = 0``) with a realistic plant: the
  compiled continuous engine knows only the ideal plant.

Equations (load-side mesh, motor-side play; x = (theta_m, omega_m, theta_l, omega_l))
-----------------------------------------------------------------------------------
Deflection beyond the dead zone on flank s = +/-1 and the mesh torque on the load::

    d_s = s (theta_m / N - theta_l) - beta / N,   d_s' = s (omega_m / N - omega_l)
    T_e = s (k d_s + c d_s')   while engaged on s (and 0 in the play); the motor gets -T_e / N

Engaged iff g_s = min(k d_s, k d_s + c d_s') > 0 (the mesh never pulls).
Torques on each body without its own friction::

    T_m,app = u - B_m omega_m - T_e / N,    T_l,app = -B_l omega_l - T_L(t) + T_e

A slipping body (direction dir = sign(omega) != 0) gets -dir F(omega) with the
Stribeck curve F(v) = F_c + (F_s - F_c) exp(-(v/v_s)^2) evaluated
*continuously* (the sampled engine holds it over a step); a stuck body
(dir = 0) has theta' = omega' = 0 exactly: it is removed from the integration
(its derivatives are identically zero, so DOP853 leaves its components
bit-for-bit unchanged; a run with every body stuck has a zero right-hand
side, and only the time-dependent breakaway functions are watched). In
rigid or paper contact the pair moves as one (motor side, eq 6 with friction)::

    J omega_m' = u - B omega_m - T_L / N - dir (F_m(omega_m) + F_l(omega_m / N) / N)
    T_g = J_l omega_m' / N + B_l omega_m / N + T_L + dir F_l(omega_m / N)

Event functions (terminal, crossing to > 0, each with a rounding guard)::

    elastic, free    engage on s:    min(k d_s, k d_s + c d_s') - g_e
    elastic, engaged release:        -min(k d_s, k d_s + c d_s') - g_e
    rigid/paper free closure on s:   s (theta_m - N theta_l) - beta - g_gap   (then Newton impact map)
    rigid pair       exit:           -s T_g - g_T;    paper pair exit: -s omega_m - 1e-13
    slipping body    stop:           -dir omega - 1e-13
    stuck body       breakaway:      |T_app| - F_s - g_T
    slipping pair    stop:           -dir omega_m - 1e-13
    stuck pair       breakaway:      lo - hi - g_T   (no admissible gear torque y:
                                     y in [N(u - F_s,m), N(u + F_s,m)] n [T_L - F_s,l, T_L + F_s,l], s y >= 0)

plus, in the free mode, the apex of each flank's deflection (s v_rel crossing
zero downwards): a plain restart at which a closure / engagement that crossed
twice inside the last step (a graze) is looked for on the dense output.
The resets (stick, breakaway, pair resolution, entering contact) follow the
rules of :mod:`gearplay.model.realistic` and record the same events
(``impact``, ``contact``, ``separation``, ``stick``, ``slip``, ``flank-change``).

Method: DOP853 at rtol = 1e-11, atol = 1e-13 (as :mod:`gearplay.sim.scipy_engine`),
events located by scipy's brentq on the 7th-order dense output.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from gearplay.layout import (EVT_CONTACT, EVT_FLIP, EVT_IMPACT, EVT_SEPARATION, EVT_SLIP, EVT_STICK, STATUS_NONFINITE,
                             STATUS_STEP_BUDGET)
from gearplay.model.config import Scenario
from gearplay.results.result import Result
from gearplay.sim.scipy_engine import ATOL, METHOD, RTOL, _Run
from gearplay.sim.scipy_parts import _PackedController, _Plant, _UserController, drive

__all__ = ["simulate_realistic_reference"]

_TOL_V = 1e-13  # rad/s: speed guard of the stop / paper-exit functions
_TOL_T = 1e-14  # N m, relative to 1 + |u| + |T_L|: torque guard
_EPS = float(np.finfo(float).eps)
_STUCK_DT = 1e-3  # s: longest step while every body is stuck under continuous control
_MAX_SAME_T = 2000  # restarts at one and the same instant before the run is declared stuck


def _sgn(v):
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


class _RPlant(_Plant):
    """The realistic plant's parameters and formulas (re-derived from model/realistic.py's docstring)."""

    def __init__(self, sc: Scenario):
        super().__init__(sc)
        p = sc.plant
        self.elastic = p.contact == "elastic"
        self.k = float(p.mesh_stiffness)
        self.c = float(p.mesh_damping)
        self.Fcm, self.Fcl = float(p.motor_coulomb), float(p.load_coulomb)
        self.Fsm, self.Fsl = float(p.motor_breakaway), float(p.load_breakaway)
        self.vs = float(p.stribeck_velocity)
        self.fr_m, self.fr_l = self.Fsm > 0.0, self.Fsl > 0.0
        self.fr = self.fr_m or self.fr_l

    def F(self, Fc, Fs, v):
        """Kinetic friction level at speed v: F_c + (F_s - F_c) exp(-(v/v_s)^2)."""
        if self.vs > 0.0 and Fs > Fc:
            r = v / self.vs
            return Fc + (Fs - Fc) * math.exp(-r * r)
        return Fc

    def Fm(self, v):
        return self.F(self.Fcm, self.Fsm, v)

    def Fl(self, v):
        return self.F(self.Fcl, self.Fsl, v)

    def defl(self, y, s):
        return s * (y[0] / self.N - y[2]) - self.beta / self.N, s * (y[1] / self.N - y[3])

    def g_engage(self, y, s):
        d, dd = self.defl(y, s)
        return min(self.k * d, self.k * d + self.c * dd)

    def engage_guard(self, y, s):
        _, dd = self.defl(y, s)
        k = self.k
        return 4e-16 * (k * abs(y[0]) / self.N + k * abs(y[2]) + k * self.beta / self.N + self.c * abs(dd)) + 1e-300

    def applied(self, t, y, u, mode):
        """(T_m,app, T_l,app) in the free or elastic-engaged mode (no own friction)."""
        tm = u - self.Bm * y[1]
        tl = -self.Bl * y[3] - self.TL(t)
        if mode != 0 and self.elastic:
            d, dd = self.defl(y, mode)
            te = mode * (self.k * d + self.c * dd)
            tm -= te / self.N
            tl += te
        return tm, tl

    def body_acc(self, t, y, u, mode, dm, dl):
        """(omega_m', omega_l') of two separately moving bodies; a stuck body does not accelerate."""
        tm, tl = self.applied(t, y, u, mode)
        am = 0.0 if (self.fr_m and dm == 0) else (tm - (dm * self.Fm(y[1]) if self.fr_m else 0.0)) / self.Jm
        al = 0.0 if (self.fr_l and dl == 0) else (tl - (dl * self.Fl(y[3]) if self.fr_l else 0.0)) / self.Jl
        return am, al

    def pair_acc(self, t, w, u, p):
        """omega_m' of the pair slipping in direction p (rigid body seen from the motor)."""
        fric = p * (self.Fm(w) + self.Fl(w / self.N) / self.N) if self.fr else 0.0
        return (u - self.B * w - self.TL(t) / self.N - fric) / self.J

    def pair_tg(self, t, w, u, p):
        """Gear torque on the load of the slipping pair (carries the load's friction)."""
        a = self.pair_acc(t, w, u, p)
        fl = p * self.Fl(w / self.N) if self.fr_l else 0.0
        return self.Jl * a / self.N + self.Bl * w / self.N + self.TL(t) + fl

    def pair_gap(self, t, u, s):
        """lo - hi of the admissible gear torques of the stuck pair on flank s (> 0: none)."""
        N, TL = self.N, self.TL(t)
        lo = max(N * (u - self.Fsm), TL - self.Fsl)
        hi = min(N * (u + self.Fsm), TL + self.Fsl)
        if s > 0:
            lo = max(lo, 0.0)
        else:
            hi = min(hi, 0.0)
        return lo - hi

    def torque_guard(self, t, u):
        return _TOL_T * (1.0 + abs(u) + abs(self.TL(t)))

    def on_flank(self, y, s):
        return np.array([y[0], y[1], (y[0] - s * self.beta) / self.N, y[1] / self.N], dtype=float)


def _resolve(T, Fs, w, d, has):
    """Direction of one body: a moving body keeps sign(w); at rest it sticks iff |T| <= F_s."""
    if not has:
        return _sgn(w) if w != 0.0 else (d if d != 0 else 1)
    if d != 0 and w != 0.0:
        return _sgn(w)
    if abs(T) <= Fs:
        return 0
    return _sgn(T)


class _RRun(_Run):
    """One run on the realistic plant: the mode logic and the integration of each segment.

    Mode: ``mode`` (0 free, +/-1 engaged / in contact on that flank), ``dm``, ``dl``
    (each body's direction, 0 = stuck; in a rigid / paper pair dm = dl = the pair's).
    """

    def __init__(self, sc: Scenario, ctl, method=METHOD, rtol=RTOL, atol=ATOL):
        super().__init__(sc, ctl, method, rtol, atol)
        self.pl = _RPlant(sc)
        self.dm = self.dl = 0
        self.aux = 0  # 1 while a paper pair leaves on speed (s omega_m > 0 at entry), 0 on torque (gearplay.model.contact.pair)
        self._same_t = 0

    # -- events recorded --------------------------------------------------------------
    def _stick_slip(self, t, side, torque, before, after):
        if before != 0 and after == 0:
            self._record(t, EVT_STICK, side, torque)
        elif before == 0 and after != 0:
            self._record(t, EVT_SLIP, side, torque)

    def _resolve_bodies(self, t, x, u, mode, record=True, dm=None, dl=None):
        """Directions of both bodies (free / elastic modes); a stuck body gets omega = 0 exactly."""
        pl = self.pl
        dm = self.dm if dm is None else dm
        dl = self.dl if dl is None else dl
        tm, tl = pl.applied(t, x, u, mode)
        dm2 = _resolve(tm, pl.Fsm, x[1], dm, pl.fr_m)
        dl2 = _resolve(tl, pl.Fsl, x[3], dl, pl.fr_l)
        if pl.fr_m and dm2 == 0:
            x[1] = 0.0
        if pl.fr_l and dl2 == 0:
            x[3] = 0.0
        if record:
            if pl.fr_m:
                self._stick_slip(t, 1, tm, dm, dm2)
            if pl.fr_l:
                self._stick_slip(t, -1, tl, dl, dl2)
        self.dm, self.dl = dm2, dl2

    def _pair_rest(self, t, x, u, s, rigid=False):
        """(mode, dm, dl) of the pair on flank s at rest (rigid / paper contact; ``rigid``: the paper pair whose
        wall held at omega_m = 0, now under the rigid rule); x is put on the flank."""
        pl = self.pl
        N = pl.N
        x[:] = pl.on_flank([x[0], 0.0], s)
        net = u - pl.TL(t) / N
        p = _sgn(net)

        def holds(f):  # stuck on flank f, or slipping together in direction p with a compressive mesh
            if pl.pair_gap(t, u, f) <= 0.0:
                return 0
            if p != 0 and abs(net) > pl.Fsm + pl.Fsl / N:
                if f * pl.pair_tg(t, 0.0, u, p) >= 0.0 and p * pl.pair_acc(t, 0.0, u, p) > 0.0:
                    return p
            return None

        d = holds(s)
        if d is not None:
            return s, d, d
        no_gap = pl.beta == 0.0  # no play: leaving flank s is arriving on flank -s
        if no_gap and (d := holds(-s)) is not None:
            return -s, d, d
        tm, tl = pl.applied(t, x, u, 0)
        dm = _resolve(tm, pl.Fsm, 0.0, 0, pl.fr_m)
        dl = _resolve(tl, pl.Fsl, 0.0, 0, pl.fr_l)
        am, al = pl.body_acc(t, x, u, 0, dm, dl)
        if no_gap or ((rigid or not pl.paper) and s * (am - N * al) > 0.0):  # free, they would push into each other
            return s, p, p
        return 0, dm, dl

    def _pair_event(self, t, x, u, s, rigid=False):
        """A stuck pair breaks, or a slipping pair comes to rest, on flank s."""
        before = self.dm
        mode, dm, dl = self._pair_rest(t, x, u, s, rigid)
        self.aux = 0
        torque = u - self.pl.TL(t) / self.pl.N
        if mode == -s:  # no play: the pair left flank s for flank -s
            self._record(t, EVT_FLIP, mode)
            self._stick_slip(t, 2, torque, before, dm)
        elif mode == 0:
            self._record(t, EVT_SEPARATION, s)
            tm, tl = self.pl.applied(t, x, u, 0)  # the teeth parted: each body that moves broke away
            self._stick_slip(t, 1, tm, 0, dm)
            self._stick_slip(t, -1, tl, 0, dl)
        else:
            self._stick_slip(t, 2, torque, before, dm)
        self.mode, self.dm, self.dl = mode, dm, dl

    def _enter_contact(self, t, x, u, s):
        """After a plastic impact on flank s (the bodies at the common speed omega_m)."""
        pl = self.pl
        w = x[1]
        self.aux = int(pl.paper and s * w > 0.0)
        if w == 0.0 and pl.fr:
            mode, dm, dl = self._pair_rest(t, x, u, s)
        else:
            p = _sgn(w) or s
            if (pl.paper and s * w > 0.0) or s * pl.pair_tg(t, w, u, p) >= 0.0:
                mode, dm, dl = s, p, p
            else:
                self.mode = 0
                self._resolve_bodies(t, x, u, 0, record=False, dm=p, dl=p)
                return
        self.mode, self.dm, self.dl = mode, dm, dl
        if mode != 0:
            self._record(t, EVT_CONTACT, s)
            if dm == 0:
                self._record(t, EVT_STICK, 2, u - pl.TL(t) / pl.N)

    def _closure(self, t, x, s, u):
        pl = self.pl
        xa, vrel, eloss, bounced = pl.impact(x, s)
        self._record(t, EVT_IMPACT, s, vrel, eloss, bounced)
        self._bounces.see(self.events, t, x)
        self.x = xa
        if bounced:
            self.mode = 0
            dm = _sgn(xa[1]) if (self.dm != 0 or xa[1] != 0.0) else 0
            dl = _sgn(xa[3]) if (self.dl != 0 or xa[3] != 0.0) else 0
            self._resolve_bodies(t, self.x, u, 0, dm=dm, dl=dl)
            return
        self._enter_contact(t, self.x, u, s)

    def _exit(self, t, x, u):
        """The rigid / paper pair leaves its flank."""
        pl = self.pl
        s = self.mode
        self.x = x = pl.on_flank(x, s)
        if pl.paper and self.aux:  # the speed rule at omega_m = 0: the wall holds if the free motion pushes into it
            self.aux = 0
            tm, tl = pl.applied(t, x, u, 0)
            dm, dl = (_resolve(tm, pl.Fsm, 0.0, 0, pl.fr_m), _resolve(tl, pl.Fsl, 0.0, 0, pl.fr_l)) if pl.fr else (self.dm, self.dl)
            am, al = pl.body_acc(t, x, u, 0, dm, dl)
            if s * (am - pl.N * al) > 0.0:
                if pl.fr:
                    self._pair_event(t, x, u, s, rigid=True)
                return
        if pl.beta == 0.0:
            self._record(t, EVT_FLIP, -s)
            self.mode = -s
            return
        self._record(t, EVT_SEPARATION, s)
        self.mode = 0
        if pl.fr and x[1] * self.dm <= 0.0:
            self._resolve_bodies(t, x, u, 0, dm=0, dl=0)

    def _apply(self, key, t, x, u):
        """The reset of event ``key`` at (t, x) under torque u."""
        kind = key[0]
        x = np.array(x, dtype=float)
        pl = self.pl
        if kind == "engage":
            self._record(t, EVT_IMPACT, key[1], x[1] - pl.N * x[3])
            self._record(t, EVT_CONTACT, key[1])
            self.mode = key[1]
            self.x = x
        elif kind == "release":
            self._record(t, EVT_SEPARATION, self.mode)
            self.mode = 0
            self.x = x
        elif kind == "close":
            self._closure(t, x, key[1], u)
        elif kind in ("stop", "break"):
            body = key[1]
            tm, tl = pl.applied(t, x, u, self.mode)
            if body == 1:
                x[1] = 0.0
                d2 = _resolve(tm, pl.Fsm, 0.0, 0, True)
                self._stick_slip(t, 1, tm, self.dm, d2)
                self.dm = d2
            else:
                x[3] = 0.0
                d2 = _resolve(tl, pl.Fsl, 0.0, 0, True)
                self._stick_slip(t, -1, tl, self.dl, d2)
                self.dl = d2
            self.x = x
        elif kind in ("pstop", "pbreak"):
            self._pair_event(t, x, u, self.mode)
            self.x = x
        else:  # "exit"
            self._exit(t, x, u)
        self._check_budget(t, self.x)

    def _initial_mode(self, t, u):
        pl = self.pl
        x = self.x
        self.dm, self.dl = _sgn(x[1]), _sgn(x[3])
        if pl.elastic:
            self.mode = 0
            for s in (1, -1):
                if pl.g_engage(x, s) > 0.0:
                    self.mode = s
            if pl.fr:
                self._resolve_bodies(t, x, u, self.mode, record=False)
            return
        if pl.beta == 0.0:
            x[2], x[3] = x[0] / pl.N, x[1] / pl.N
            s = 1 if pl.pair_tg(t, x[1], u, _sgn(x[1])) >= 0.0 else -1  # the gear torque of the moving pair
            if pl.fr and x[1] == 0.0:
                self.mode, self.dm, self.dl = self._pair_rest(t, x, u, s)  # never free without play
            else:
                self.mode, self.dl = s, self.dm
            return
        for s in (1, -1):  # on a flank at zero relative speed: the teeth are in contact already
            tol = 8e-16 * (abs(x[0]) + pl.N * abs(x[2]) + pl.beta)
            if s * (x[0] - pl.N * x[2]) - pl.beta >= -tol and x[1] - pl.N * x[3] == 0.0:
                self.x = x = pl.on_flank(x, s)
                w = x[1]
                if w == 0.0 and pl.fr:
                    self.mode, self.dm, self.dl = self._pair_rest(t, x, u, s)
                    return
                p = _sgn(w) or s
                if (pl.paper and s * w > 0.0) or s * pl.pair_tg(t, w, u, p) >= 0.0:
                    self.mode, self.dm, self.dl, self.aux = s, p, p, int(pl.paper and s * w > 0.0)
                    return
                break
        self.mode = 0
        if pl.fr:
            self._resolve_bodies(t, x, u, 0, record=False)

    # -- the current mode: state map, right-hand side, event functions ----------------------
    def _is_pair(self):
        return self.mode != 0 and not self.pl.elastic

    def _full(self):
        if self._is_pair():
            s, pl = self.mode, self.pl
            return lambda y: pl.on_flank(y, s)
        return lambda y: np.asarray(y, dtype=float)

    def _reduced(self, x):
        return np.array(x[:2] if self._is_pair() else x[:4], dtype=float)

    def _make(self, u_of):
        """(rhs, events, full) of the current mode; u_of(t, x) is the applied torque."""
        if self._is_pair():
            return self._make_pair(u_of)
        pl = self.pl
        mode, dm, dl = self.mode, self.dm, self.dl
        stuck_m = pl.fr_m and dm == 0
        stuck_l = pl.fr_l and dl == 0
        full = self._full()

        def rhs(t, y):
            if stuck_m and stuck_l:
                return np.zeros(4)
            am, al = pl.body_acc(t, y, u_of(t, y), mode, dm, dl)
            return np.array([0.0 if stuck_m else y[1], am, 0.0 if stuck_l else y[3], al])

        evs = []
        if mode == 0 and (pl.elastic or pl.beta > 0.0):
            for s in (1, -1):
                if pl.elastic:
                    def cross(t, y, s=s):
                        return pl.g_engage(y, s) - pl.engage_guard(y, s)
                    key = ("engage", s)
                else:
                    def cross(t, y, s=s):
                        return s * (y[0] - pl.N * y[2]) - pl.beta - pl.gap_guard(y)
                    key = ("close", s)

                def apex(t, y, s=s):
                    return s * (y[1] - pl.N * y[3])

                cross.direction, apex.direction = 1.0, -1.0
                evs += [(cross, key), (apex, ("apex", s))]
        elif mode != 0:
            def release(t, y):
                return -pl.g_engage(y, mode) - pl.engage_guard(y, mode)

            release.direction = 1.0
            evs.append((release, ("release",)))
        for body, has, d, iw in ((1, pl.fr_m, dm, 1), (-1, pl.fr_l, dl, 3)):
            if not has:
                continue
            if d == 0:
                Fs = pl.Fsm if body == 1 else pl.Fsl
                i = 0 if body == 1 else 1

                def brk(t, y, Fs=Fs, i=i):
                    u = u_of(t, y)
                    return abs(pl.applied(t, y, u, mode)[i]) - Fs - pl.torque_guard(t, u)

                brk.direction = 1.0
                evs.append((brk, ("break", body)))
            else:
                def stop(t, y, d=d, iw=iw):
                    return -d * y[iw] - _TOL_V

                stop.direction = 1.0
                evs.append((stop, ("stop", body)))
        return rhs, evs, full

    def _make_pair(self, u_of):
        pl = self.pl
        s, p = self.mode, self.dm
        full = self._full()
        evs = []
        if pl.fr and p == 0:
            def rhs(t, y):
                return np.zeros(2)

            def pbreak(t, y):
                u = u_of(t, full(y))
                return pl.pair_gap(t, u, s) - pl.torque_guard(t, u)

            pbreak.direction = 1.0
            return rhs, [(pbreak, ("pbreak",))], full

        def rhs(t, y):
            return np.array([y[1], pl.pair_acc(t, y[1], u_of(t, full(y)), p)])

        if pl.paper and self.aux:
            def ex(t, y):
                return -s * y[1] - _TOL_V
        else:
            def ex(t, y):
                u = u_of(t, full(y))
                return -s * pl.pair_tg(t, y[1], u, p) - pl.torque_guard(t, u)
        ex.direction = 1.0
        evs.append((ex, ("exit",)))
        if pl.fr and not (pl.paper and self.aux):
            def pstop(t, y):
                return -p * y[1] - _TOL_V

            pstop.direction = 1.0
            evs.append((pstop, ("pstop",)))
        return rhs, evs, full

    # -- one integration interval under a fixed input policy ---------------------------------
    def _progress(self, t):
        """Fail a run that restarts at one instant over and over (a reset that does not change the mode)."""
        self.restarts += 1
        self._same_t = self._same_t + 1 if t == self._t_last else 0
        self._t_last = t
        if self._same_t > _MAX_SAME_T or self.restarts > 5_000_000:
            self._fail(STATUS_STEP_BUDGET, t, self.x)

    def _all_stuck(self):
        pl = self.pl
        if self._is_pair():
            return pl.fr and self.dm == 0
        return (pl.fr_m and self.dm == 0) and (pl.fr_l and self.dl == 0)

    def _interval(self, ta, tb, u_of, out_end, continuous, t_ctl=None):
        """Integrate from ta to tb, handling every event; write the rows with t_j <= out_end."""
        t = ta
        skip = set()
        while True:
            self._progress(t)
            if t >= tb:
                while self.j < self.n_out and self.j * self.out_dt <= out_end + 1e-12 * (1.0 + out_end):
                    self._out_row(min(self.j * self.out_dt, tb), self.x.copy(), u_of, continuous, t_ctl)
                return
            rhs, evs, full = self._make(u_of)
            if continuous:
                evs += self._control_events(t_ctl, full)
            evs = [(f, k) for f, k in evs if k not in skip]
            y0 = self._reduced(self.x)
            # a reset condition already true at the start (the held torque jumped; a breakaway at once)
            imm = next((k for f, k in evs if k[0] not in ("apex", "sat", "sup") and f(t, y0) > 0.0), None)
            if imm is not None:
                skip = set()
                self._apply(imm, t, self.x, u_of(t, self.x))
                if continuous:
                    self.cmode = self.ctl.mode(t_ctl(t), self.x)
                continue
            sol, key, t_ev = self._solve(rhs, evs, t, tb, y0, continuous)
            dense = sol.sol
            if key is None:
                self._rows_until(t, tb, None, out_end, full, dense, u_of, continuous, t_ctl)
                self.x = full(sol.y[:, -1])
                if not np.all(np.isfinite(self.x)):
                    self._fail(STATUS_NONFINITE, tb, self.x)
                return
            if key[0] == "close":
                t_ev = self._refine_close(dense, t, t_ev, key[1])
            elif key[0] not in ("apex", "sat", "sup"):
                t_ev = self._just_past(evs, key, dense, t_ev)
            if key[0] == "apex":
                found = self._missed_r(evs, dense, t, t_ev)
                if found is not None:
                    t_ev, key = found
                    if key[0] == "close":
                        t_ev = self._refine_close(dense, t, t_ev, key[1])
            self._rows_until(t, t_ev, key, out_end, full, dense, u_of, continuous, t_ctl)
            x_ev = full(dense(t_ev))
            if not np.all(np.isfinite(x_ev)):
                self._fail(STATUS_NONFINITE, t_ev, x_ev)
            if key[0] == "sup":
                self._check_chatter(t_ev, x_ev)
                t, self.x, self.cmode = self._probe_r(dense, t_ev, full, t_ctl)
                skip = set()
            elif key[0] in ("apex", "sat"):
                self.x = x_ev
                skip = skip | {key} if t_ev - t <= 1e-13 * (1.0 + abs(t)) else set()
                t = t_ev
            else:
                skip = set()
                self._apply(key, t_ev, x_ev, u_of(t_ev, x_ev))
                t = t_ev
            if continuous and key[0] != "sup":
                self.cmode = self.ctl.mode(t_ctl(t), self.x)

    def _solve(self, rhs, evs, t, tb, y0, continuous):
        """One solve_ivp call up to the first terminal event: (solution with dense output, key, time)."""
        for f, _ in evs:
            f.terminal = True
        fns = [f for f, _ in evs]
        h0 = min(tb - t, self._h_hint) if continuous else tb - t
        max_step = _STUCK_DT if (continuous and self._all_stuck()) else np.inf
        kw = dict(method=self.method, rtol=self.rtol, atol=self.atol, events=fns or None, first_step=h0,
                  max_step=max_step, dense_output=True)
        sol = solve_ivp(self._budgeted(rhs, t), (t, tb), y0, **kw)
        if sol.status == -1:
            self._fail(STATUS_STEP_BUDGET, t, self.x)
        if continuous and len(sol.sol.ts) >= 2 and not self._all_stuck():
            self._h_hint = max(float(np.max(np.diff(sol.sol.ts))), 1e-9)
        t_stop = float(sol.t[-1])
        if sol.status == 1:
            for (f, k), te in zip(evs, sol.t_events):
                if len(te) and te[-1] == t_stop:
                    return sol, k, t_stop
        return sol, None, t_stop

    def _just_past(self, evs, key, dense, t_ev):
        """The first time at or after scipy's root where the event function is > 0.

        scipy's brentq stops within 4 eps (1 + |t|) of the root, on either side: a
        restart before the crossing would see the reversed condition of the new mode
        (an engagement located early is a release at once).
        """
        f = next(fn for fn, k in evs if k == key)
        hi = t_ev + 1e-12 * (1.0 + abs(t_ev))
        return self._past(lambda tt: f(tt, dense(tt)) > 0.0, t_ev, hi)

    def _missed_r(self, evs, dense, t0, t1):
        """The earliest engagement / closure crossed twice inside the last step before the apex at t1."""
        best = None
        ts = dense.ts
        tlo = float(ts[-2]) if len(ts) >= 2 else t0
        for f, k in evs:
            if k[0] not in ("engage", "close") or f(t1, dense(t1)) <= 0.0:
                continue
            lo = tlo if f(tlo, dense(tlo)) <= 0.0 else t0
            if f(lo, dense(lo)) > 0.0:
                continue
            fn = lambda tt, f=f: f(tt, dense(tt))  # noqa: E731
            r = brentq(fn, lo, t1, xtol=4 * _EPS, rtol=4 * _EPS)
            r = self._past(lambda tt, fn=fn: fn(tt) > 0.0, r, t1)
            if best is None or r < best[0]:
                best = (r, k)
        return best

    def _probe_r(self, dense, t_root, full, t_ctl):
        """(t, x, decision) just past a supervisor switch found at t_root."""
        old = self.cmode
        d = 0.0
        base = 4 * _EPS * max(1.0, abs(t_root))
        dmax = 1e-10 * (1.0 + abs(t_root))
        while True:
            tt = t_root + d
            x = full(dense(tt))
            m = self.ctl.mode(t_ctl(tt), x)
            if m != old or d >= dmax:
                return tt, x, m
            d = base if d == 0.0 else 4.0 * d


def simulate_realistic_reference(scenario: Scenario, controller=None, *, method: str = METHOD, rtol: float = RTOL,
                                 atol: float = ATOL) -> Result:
    """Run ``scenario`` (a realistic plant) on the independent scipy path.

    Parameters
    ----------
    scenario : Scenario
        Any plant (the ideal one runs too, through the same rules with k, c, F = 0);
        ``controller.sample_rate`` > 0: torque held over each sample; = 0: the law
        evaluated inside the right-hand side (continuous-time control).
    controller : object, optional
        A :class:`gearplay.control.packing.Controller` object, or a
        :class:`~gearplay.sim.scipy_parts._PackedController`; default the scenario's kind.
    method, rtol, atol
        ``solve_ivp`` settings (default DOP853, 1e-11, 1e-13).

    Returns
    -------
    Result
        The columns and event rows of the compiled engines (plant_mode: 0 free,
        +/-1 engaged / in contact on that flank; stick / slip events with side
        +1 motor, -1 load, 2 the pair and their torque in ``relative_velocity``).

    Raises
    ------
    SimulationError
        Event budget exceeded, non-finite state, integrator failure or a
        reset that repeats at one instant without end.
    """
    from gearplay.sim.packing import check_initial_state

    check_initial_state(scenario)
    if controller is None:
        ctl = _PackedController(scenario)
    elif isinstance(controller, _PackedController):
        ctl = controller
    else:
        ctl = _UserController(controller, scenario)
    return drive(_RRun(scenario, ctl, method, rtol, atol), scenario)
