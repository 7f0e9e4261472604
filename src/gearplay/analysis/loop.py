"""The pid's sampled-data loop in linear form, against the contact-mode plant; margins, bandwidth, Ms.

The cascade of :mod:`gearplay.control.pid` (its gains from :func:`gearplay.control.pid.design_pid`)
with a constant reference is, per sample k (h = 1 / sample_rate)::

    u_k = -C_v(z) [ N K_p y_l,k + w_m,k ],    C_v(z) = K_v + K_i h / (z - 1)

(the integrator I_k+1 = I_k + K_i h e_v,k of ``pid_post_sample``, unsaturated), held over
[t_k, t_k+1] (ZOH). The measured signals:

* without ``[sensors]``: the exact state at t_k, y_l = theta_l, w_m = omega_m;
* with ``[sensors]`` (quantisation and noise left out): the readings of sample k - d
  (``sensors.delay`` d), y_l = z^-d theta_l (without a load encoder z^-d theta_m / N), and the
  speed of the filtered backward difference of :mod:`gearplay.control.estimators`,
  w_m = F(z) z^-d theta_m, F(z) = a (z - 1) / (h (z - (1 - a))), a = 1 - exp(-2 pi f_c h),
  f_c = ``controller.design.speed_filter``.

The plant is the contact-mode model of :mod:`gearplay.analysis.plant` behind the current loop
(``actuator.lag``), discretised exactly for the held torque (ZOH, ``control.c2d``). Broken at the
torque, the loop gain is::

    L(z) = C_v(z) [ N K_p M_l(z) + M_w(z) ]

with M_l, M_w the transfers from u to the measured y_l, w_m. Margins (python-control
``stability_margins``), the sensitivity peak Ms = max |1 / (1 + L)| = 1 / (stability margin), and
the bandwidth: the lowest frequency where the complementary sensitivity T = L / (1 + L) falls 3 dB
below its low-frequency value.

For the harmonic balance (a nonlinearity acting in continuous time inside the loop) the same
controller acts on continuous signals: its fundamental response at omega is the discrete transfer
at z = exp(j omega h) times the hold's (1 - exp(-j omega h)) / (j omega h) (:meth:`PidLoop.gains`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

#: controller kinds with a linear form (the loop part); ``none`` has no loop at all
LINEAR_KINDS = ("pid",)


def check_linear_kind(kind: str) -> None:
    """ValueError naming ``controller.kind`` if the kind has no linear form (the loop analysis)."""
    if kind in LINEAR_KINDS:
        return
    why = {"paper-smc": "a switching (sliding-mode) law", "hybrid-smc": "a switching (sliding-mode) law with a mode supervisor",
           "none": "no controller"}.get(kind, "no linear form known to gearplay.analysis")
    raise ValueError(f"controller.kind: {kind} has no linear form ({why}); the loop and limit-cycle analysis needs "
                     f"one of {', '.join(LINEAR_KINDS)}")


@dataclass(frozen=True)
class PidLoop:
    """The pid loop's linear pieces (module docstring).

    Attributes
    ----------
    h : float
        Sample period [s].
    N, K_p, K_v, K_i : float
        Gear ratio and the cascade's gains (1/s, N m s/rad, N m/rad).
    delay : int
        Measurement delay [samples].
    filter_a : float or None
        The speed filter's a (None: exact speed, no ``[sensors]``).
    load_encoder : bool
        False: the load angle is taken as theta_m / N.
    lag : float or None
        Current-loop time constant [s].
    plant : control.StateSpace
        The contact-mode plant (with the actuator), discretised (ZOH), input ``u``.
    L : control.StateSpace
        The loop gain broken at the torque (discrete, dt = h).
    """

    h: float
    N: float
    K_p: float
    K_v: float
    K_i: float
    delay: int
    filter_a: float | None
    load_encoder: bool
    lag: float | None
    plant: object
    L: object

    def cv(self, z):
        """C_v(z) = K_v + K_i h / (z - 1) at the complex point(s) ``z``."""
        return self.K_v + self.K_i * self.h / (z - 1.0)

    def gains(self, w):
        """The controller's fundamental response to continuous signals at omega = ``w`` [rad/s].

        Returns
        -------
        (K_y, K_m) : complex arrays
            u = -(K_y Y + K_m Theta_m) for the phasors Y of N theta_l (motor units) and
            Theta_m of theta_m: the pid, the measurement (delay, speed filter or the exact
            speed j omega), the hold (1 - e^{-j omega h}) / (j omega h) and the current loop
            1 / (1 + j omega tau). Without a load encoder K_y is 0 (y is theta_m: in K_m).
        """
        w = np.asarray(w, dtype=float)
        s = 1j * w
        z = np.exp(s * self.h)
        hold = (1.0 - np.exp(-s * self.h)) / (s * self.h)
        if self.lag is not None:
            hold = hold / (1.0 + s * self.lag)
        dly = z ** (-self.delay)
        speed = s if self.filter_a is None else self.filter_a * (z - 1.0) / (self.h * (z - (1.0 - self.filter_a)))
        c = self.cv(z) * hold * dly
        if self.load_encoder:
            return c * self.K_p, c * speed
        return np.zeros_like(c), c * (speed + self.K_p)


def _delay(d: int, h: float):
    """z^-d as a discrete state space (d states; a static 1 for d = 0)."""
    import control as ct

    if d == 0:
        return ct.ss([], [], [], [[1.0]], dt=h)
    A = np.eye(d, k=-1)
    B = np.zeros((d, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, d))
    C[0, -1] = 1.0
    return ct.ss(A, B, C, [[0.0]], dt=h)


def pid_loop(sc) -> PidLoop:
    """The linear loop of the scenario's pid against its contact-mode plant.

    Parameters
    ----------
    sc : Scenario
        ``controller.kind`` must have a linear form (:data:`LINEAR_KINDS`); its gains come from
        :func:`gearplay.control.pid.design_pid` (the nominal model), the plant from ``[plant]``.

    Returns
    -------
    PidLoop

    Raises
    ------
    ValueError
        One line naming ``controller.kind`` (no linear form) or the design's field.
    """
    import control as ct

    from gearplay.analysis.plant import contact_model, with_actuator
    from gearplay.control.estimators import speed_filter_hz
    from gearplay.control.pid import design_pid

    check_linear_kind(sc.controller.kind)
    d = design_pid(sc)
    h = d.sample_period
    N = sc.plant.gear_ratio
    lag = sc.actuator.lag if sc.actuator is not None else None
    cont = with_actuator(contact_model(sc.plant), lag)
    plant = ct.c2d(ct.ss(cont.A, cont.B[:, :1], cont.C, cont.D[:, :1], inputs=["u"], outputs=list(cont.output_labels),
                         name="contact"), h, method="zoh")
    out = list(plant.output_labels)
    sens = sc.sensors
    delay = int(sens.delay) if sens is not None else 0
    load_enc = sens is None or bool(sens.load_encoder)
    a = None
    # one copy of the plant, its measured combination as one output (series products keep it minimal)
    if sens is None:
        row = N * d.K_p * plant.C[out.index("theta_l")] + plant.C[out.index("omega_m")]
        meas = ct.ss(plant.A, plant.B, row[None, :], [[0.0]], dt=h)
    else:
        a = 1.0 - math.exp(-2.0 * math.pi * speed_filter_hz(sc) * h)
        c_l = plant.C[out.index("theta_l")] if load_enc else plant.C[out.index("theta_m")] / N
        two = ct.ss(plant.A, plant.B, np.vstack([c_l, plant.C[out.index("theta_m")]]), np.zeros((2, 1)), dt=h)
        F = ct.ss([[1.0 - a]], [[1.0]], [[-a * a / h]], [[a / h]], dt=h)  # a (z - 1) / (h (z - (1 - a)))
        mix = ct.ss(F.A, np.hstack([np.zeros((F.nstates, 1)), F.B]), F.C, np.hstack([[[N * d.K_p]], F.D]), dt=h)
        meas = _delay(delay, h) * (mix * two)
    Cv = ct.ss([[1.0]], [[1.0]], [[d.K_i * h]], [[d.K_v]], dt=h)  # K_v + K_i h / (z - 1)
    L = Cv * meas
    L = ct.ss(L.A, L.B, L.C, L.D, dt=h, inputs=["u"], outputs=["-u"], name="L")
    return PidLoop(h, N, d.K_p, d.K_v, d.K_i, delay, a, load_enc, lag, plant, L)


def _grid(h: float, n: int = 4000):
    return np.logspace(-3, math.log10(math.pi / h * (1 - 1e-6)), n)


def loop_margins(loop: PidLoop) -> dict:
    """Gain and phase margins, crossover frequencies, Ms, bandwidth and closed-loop stability of ``loop.L``.

    Returns
    -------
    dict
        ``gain_margin`` [-] and ``gain_margin_db`` [dB]: the factor by which the gain may grow
        (None: no phase crossover with |L| < 1), at ``phase_crossover_hz``; ``lower_gain_margin``:
        the factor by which it may shrink, for a conditionally stable loop (a phase crossover with
        |L| > 1 at low frequency: the double integrator of position and PI), at
        ``lower_phase_crossover_hz``; ``phase_margin_deg`` (the smallest) at ``gain_crossover_hz``; ``Ms`` (max |S|, S = 1 / (1 + L)),
        ``Ms_hz``, ``bandwidth_hz`` (T = L / (1 + L) 3 dB below |T| at the lowest grid frequency),
        ``closed_loop_stable`` (every pole of the closed loop inside the unit circle),
        ``max_pole_radius``.
    """
    import control as ct
    from scipy.optimize import brentq

    L = loop.L
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gms, pms, _, wpcs, wgcs, _ = ct.stability_margins(L, returnall=True)
    gms, wpcs = np.atleast_1d(gms), np.atleast_1d(wpcs)
    up = [(float(g), float(w)) for g, w in zip(gms, wpcs) if np.isfinite(g) and g > 1.0]
    l_nyq = complex(L(-1.0 + 0j))  # the phase is -180 deg or 0 at the Nyquist frequency
    if l_nyq.real < 0 and abs(l_nyq) < 1.0:
        up.append((1.0 / abs(l_nyq), math.pi / loop.h))
    lo = [(float(g), float(w)) for g, w in zip(gms, wpcs) if np.isfinite(g) and 0.0 < g < 1.0]
    gm_up = min(up) if up else (None, None)
    gm_lo = max(lo) if lo else (None, None)
    pms, wgcs = np.atleast_1d(pms), np.atleast_1d(wgcs)
    jp = int(np.argmin(pms)) if pms.size else None
    w = _grid(loop.h)
    Lw = L(np.exp(1j * w * loop.h))
    S = 1.0 / (1.0 + Lw)
    T = Lw * S
    i = int(np.argmax(np.abs(S)))
    # a finer search for max |S| around the grid's maximum
    Ms = float(np.abs(S[i]))
    t0 = abs(T[0])
    target = t0 * 10 ** (-3 / 20)
    below = np.nonzero(np.abs(T) < target)[0]
    bw = None
    if below.size:
        j = int(below[0])
        if j > 0:
            f = lambda x: abs(L(np.exp(1j * x * loop.h)) / (1.0 + L(np.exp(1j * x * loop.h)))) - target  # noqa: E731
            bw = brentq(f, w[j - 1], w[j]) / (2 * math.pi)
    cl = ct.feedback(L, 1)
    rmax = float(np.max(np.abs(cl.poles())))
    tp = 2 * math.pi
    db = lambda g: None if g is None else 20 * math.log10(g)  # noqa: E731
    hz = lambda w: None if w is None else float(w) / tp  # noqa: E731
    return {
        "gain_margin": gm_up[0], "gain_margin_db": db(gm_up[0]), "phase_crossover_hz": hz(gm_up[1]),
        "lower_gain_margin": gm_lo[0], "lower_gain_margin_db": db(gm_lo[0]), "lower_phase_crossover_hz": hz(gm_lo[1]),
        "phase_margin_deg": None if jp is None else float(pms[jp]),
        "gain_crossover_hz": None if jp is None else hz(wgcs[jp]),
        "Ms": Ms,
        "Ms_hz": float(w[i]) / tp,
        "bandwidth_hz": bw,
        "closed_loop_stable": bool(rmax < 1.0),
        "max_pole_radius": rmax,
    }


def loop_response(loop: PidLoop, f_hz) -> dict:
    """L, S = 1 / (1 + L) and T = L S at the frequencies ``f_hz`` [Hz] (complex arrays)."""
    w = 2 * math.pi * np.asarray(f_hz, dtype=float)
    Lw = loop.L(np.exp(1j * w * loop.h))
    S = 1.0 / (1.0 + Lw)
    return {"L": Lw, "S": S, "T": Lw * S}
