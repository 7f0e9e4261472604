"""Dispatch from the packed controller array to the built-in control laws.

Every built-in controller is three pure kernels:

* ``supervise(C, CS, t, x) -> cmode``   which law runs (0 = contact, 1 = backlash)
* ``law(C, CS, t, x, cmode, R, RT, RV) -> (u, s, x1d, x3d)`` the torque before
  the actuator limit [N m], the active sliding variable and the references
* ``post_sample(C, CS, t, x, u_applied, cmode)`` the discrete-state update
  after a sample (observers, integrators, hysteresis). Sampled mode only:
  in continuous mode CS stays at its initial value (no hidden state in the
  right-hand side).
"""

from __future__ import annotations

from .._jit import njit
from .paper_smc import BM, CM, K_KIND, paper_law, paper_supervise

KIND_PAPER, KIND_HYBRID, KIND_PID, KIND_NONE = 0, 1, 2, 3
KIND_CODE = {"paper-smc": KIND_PAPER, "hybrid-smc": KIND_HYBRID, "pid": KIND_PID, "none": KIND_NONE}
CS_SIZE = 32


@njit
def supervise(C, CS, t, x):
    kind = int(C[K_KIND])
    if kind == KIND_PAPER:
        return paper_supervise(C, t, x)
    return CM


@njit
def law(C, CS, t, x, cmode, R, RT, RV):
    kind = int(C[K_KIND])
    if kind == KIND_PAPER:
        return paper_law(C, t, x, cmode, R, RT, RV)
    return 0.0, 0.0, 0.0, 0.0


@njit
def post_sample(C, CS, t, x, u, cmode):
    return


__all__ = ["supervise", "law", "post_sample", "CM", "BM", "KIND_CODE", "CS_SIZE"]
