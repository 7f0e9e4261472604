"""What a controller makes of its measurements: the estimators of a ``[sensors]`` run.

With a ``[sensors]`` section the compiled loop (:mod:`gearplay.sim.realistic_loop`) gives the
controller's kernels an estimate ``XH`` (layout ``XH_*``: the four states, the estimator's
contact flank, disturbance estimates) instead of the exact state. Each controller kind names its
estimator in the registry (``ControllerSpec.estimator``); an estimator is a pair

``pack(scenario, SN, ES) -> None``
    fills its parameters and initial state in ``ES`` (layout ``ES_*``, its own block);
``estimate(C, SN, ES, UH, k, t, ym, yl, XH) -> None``
    at sample k (time t) from the encoder readings ``ym``, ``yl`` [rad] (taken at sample
    k - delay; ``yl`` is NaN without a load encoder) and the past commands ``UH[(k - i) % len(UH)]`` (a power-of-two
    length: ``(k - i) & (len(UH) - 1)`` is the same index),
    i >= 1 [N m], writes ``XH``.

Readings are counter values floor(theta / q) q; an estimator uses the centred value
floor(theta / q) q + q / 2 (:func:`centred`), whose error is uniform in [-q/2, q/2).

:func:`difference_estimate` is the industrial one (every kind but hybrid-smc): angles as read,
speeds from a first-order filtered backward difference, omega_k = omega_(k-1) + a ((y_k - y_(k-1)) / h
- omega_(k-1)), a = 1 - exp(-2 pi f_c h), f_c = ``controller.design.speed_filter`` [Hz]
(default f_s / 20). Without a load encoder the load is taken to follow the motor rigidly,
theta_l = theta_m / N, omega_l = omega_m / N (a semi-closed loop; pid's ``backlash_compensation``
corrects its reversal offset). The mode-aware observer of hybrid-smc is
:mod:`gearplay.control.observer`.
"""

from __future__ import annotations

import importlib
import math

from gearplay._jit import njit
from gearplay.layout import ESL, K_N, SN_H, SN_LOADENC, SN_QL, SN_QM, XH_DM, XH_MODE, XH_THL, XH_THM, XH_TL, XH_WL, XH_WM

#: estimator name -> module holding its ``pack`` and ``estimate``
ESTIMATORS = {"difference": "gearplay.control.estimators", "hybrid-observer": "gearplay.control.observer"}

(E_A,  # filter coefficient a = 1 - exp(-2 pi f_c h)
 E_INIT,  # 1 after the first reading
 E_YM, E_YL,  # the last centred readings [rad]
 E_WM, E_WL,  # the filtered speeds [rad/s]
 ) = ESL.block("difference", "a init y_m y_l w_m w_l")


def estimator_parts(name: str):
    """(pack, estimate) of estimator ``name`` (:data:`ESTIMATORS`)."""
    mod = importlib.import_module(ESTIMATORS[name])
    return mod.pack, mod.estimate


@njit
def centred(y, q):
    """The centred counter value y + q/2 (q = 0: an exact angle, returned as it is)."""
    return y + 0.5 * q if q > 0.0 else y


def speed_filter_hz(sc) -> float:
    """The difference estimator's cut-off f_c [Hz]: ``controller.design.speed_filter`` or f_s / 20."""
    v = sc.controller.option("speed_filter")
    return float(v) if v is not None else sc.controller.sample_rate / 20.0


def pack(sc, SN, ES) -> None:
    """The filtered-difference estimator's coefficient (``ES[E_A]``) and empty state."""
    h = 1.0 / sc.controller.sample_rate
    ES[:] = 0.0
    ES[E_A] = 1.0 - math.exp(-2.0 * math.pi * speed_filter_hz(sc) * h)


@njit
def estimate(C, SN, ES, UH, k, t, ym, yl, XH):
    """Angles as read (centred), speeds by the filtered backward difference; see the module docstring."""
    h = SN[SN_H]
    a = ES[E_A]
    ymc = centred(ym, SN[SN_QM])
    has_l = SN[SN_LOADENC] > 0.0
    ylc = centred(yl, SN[SN_QL]) if has_l else 0.0
    if ES[E_INIT] == 0.0:
        ES[E_YM] = ymc
        ES[E_YL] = ylc
        ES[E_INIT] = 1.0
    ES[E_WM] += a * ((ymc - ES[E_YM]) / h - ES[E_WM])
    ES[E_YM] = ymc
    XH[XH_THM] = ymc
    XH[XH_WM] = ES[E_WM]
    N = C[K_N]
    if has_l:
        ES[E_WL] += a * ((ylc - ES[E_YL]) / h - ES[E_WL])
        ES[E_YL] = ylc
        XH[XH_THL] = ylc
        XH[XH_WL] = ES[E_WL]
    else:
        XH[XH_THL] = ymc / N
        XH[XH_WL] = ES[E_WM] / N
    XH[XH_MODE] = math.nan
    XH[XH_TL] = math.nan
    XH[XH_DM] = math.nan
