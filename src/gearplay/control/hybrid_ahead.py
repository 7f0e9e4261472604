"""What hybrid-smc reads ahead of the sample: the reference it tracks and the turns of the need.

* :func:`_reference`: the shaped reference (:func:`gearplay.control.profile.shaped_reference`) with
  the start-up catch-up while it runs;
* :func:`_friction_turns`: where the need that chooses the flank is read with the load's Coulomb
  friction turned (docs/hybrid-smc.md items 15, 17);
* :func:`_move_ahead`: a step from rest within two planned crossings (item 18).

Kernels of :mod:`gearplay.control.hybrid_smc` (the slots: :mod:`gearplay.control.hybrid_slots`).
"""

from __future__ import annotations

import math

from gearplay._jit import njit
from gearplay.control.hybrid_slots import H_VMAX, S_LDIR, S_SUE, S_SUED, S_SUT, S_SUUP
from gearplay.control.profile import caught_up, shaped_reference
from gearplay.layout import PR_CFRIC, R_AMP, R_KIND, R_W, XH_MODE
from gearplay.model.reference import SINE, STEPS


@njit
def _reference(C, CS, R, RT, RV, t):
    """The reference the law tracks: :func:`shaped_reference`, with the start-up catch-up while it runs."""
    x3r, v3r, a3r, x3d = shaped_reference(C, R, RT, RV, t)
    if CS[S_SUT] >= 0.0:
        x3r, v3r, a3r = caught_up(C, CS, t, x3r, v3r, a3r, S_SUT, S_SUE, S_SUED, S_SUUP)
    return x3r, v3r, a3r, x3d


@njit
def _friction_turns(C, CS, R, RT, RV, t, x, v3r, tp, N):
    """True where, with measured feedback, the need that chooses the flank is read with the load's Coulomb
    friction turned (-2 F_c,l sign of the load's last direction):

    * the reference has turned and the load not yet (it is slow): T_L_hat (its rate capped by the
      readings' scatter) still holds the friction of the old direction, which turns with the load
      (docs/hybrid-smc.md item 15);
    * the reference turns within half a planned crossing: the load, released now, stops on its friction
      at once and the reference comes back to it while the motor crosses, so the crossing is centred on
      the turn instead of starting there (item 17).

    The second test evaluates the reference at t + t_p / 2 only where its speed can turn by then: a sine without
    the start-up catch-up (``CS[S_SUT]`` < 0: ``_reference`` is the raw sine there too) has |a_r| <= A W^2, so a
    speed |v3r| beyond A W^2 t_p / 2 (with a margin far above the rounding of both evaluations) keeps its sign,
    and the answer (False) is the one the evaluation would give; it saves a sincos per sample.
    """
    if math.isnan(x[XH_MODE]):
        return False
    if v3r * CS[S_LDIR] < 0.0:
        return abs(x[3]) * N <= C[H_VMAX]
    if tp > 0.0 and v3r * CS[S_LDIR] > 0.0 and C[PR_CFRIC] > 0.0:
        if int(R[R_KIND]) == SINE and CS[S_SUT] < 0.0:
            aw = abs(R[R_AMP] * R[R_W])
            if abs(v3r) > (1.0 + 1e-9) * aw * R[R_W] * 0.5 * tp + 1e-9 * aw:
                return False  # the sine's speed keeps its sign over t_p / 2 (docstring)
        _, vh, _, _ = _reference(C, CS, R, RT, RV, t + 0.5 * tp)
        return vh * CS[S_LDIR] < 0.0
    return False


@njit
def _move_ahead(C, CS, R, RT, RV, t, x, v3r, vp, tp, N):
    """The direction (+-1) of a move that begins within two planned crossings (the reference at t + 2 t_p, or
    at t + t_p where that has already come to rest: ``vp``) while the reference rests and the load stands on
    its friction (measured feedback, a nominal load with Coulomb friction, a step reference); 0: none.

    At rest on friction the observer's T_L_hat is the friction's reaction to the torque the law holds the
    load with, so the need says nothing about the move ahead; its start needs J_l a_ref + F_c,l on its own
    flank. Two crossings ahead leave room for a landing slower than planned (the sensed landing, a coarse
    load encoder) (docs/hybrid-smc.md item 18)."""
    if v3r != 0.0 or tp <= 0.0 or not C[PR_CFRIC] > 0.0 or math.isnan(x[XH_MODE]) or abs(x[3]) * N > C[H_VMAX]:
        return 0.0
    if int(R[R_KIND]) != STEPS:
        return 0.0  # steps only: point-to-point moves keep the preview (docs/hybrid-smc.md item 18)
    _, v2, _, _ = _reference(C, CS, R, RT, RV, t + 2.0 * tp)
    if v2 == 0.0:
        v2 = vp
    return 0.0 if v2 == 0.0 else (1.0 if v2 > 0.0 else -1.0)
