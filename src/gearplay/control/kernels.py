"""Dispatch from the packed controller array to the built-in control laws.

Every built-in controller is three pure kernels:

* ``supervise(C, CS, t, x) -> cmode``   which law runs (0 = contact, 1 = backlash)
* ``law(C, CS, t, x, cmode, R, RT, RV) -> (u, s, x1d, x3d)`` the torque before
  the actuator limit [N m], the active sliding variable and the references
* ``post_sample(C, CS, t, x, u_applied, cmode)`` the discrete-state update
  after a sample (observers, integrators, hysteresis). Sampled mode only:
  in continuous mode CS stays at its initial value (no hidden state in the
  right-hand side).

Kinds: 0 paper-smc (:mod:`.paper_smc`), 1 hybrid-smc (:mod:`.hybrid_smc`),
2 pid (:mod:`.pid`), 3 none (zero torque).

Kind-fixed copies. The compiled loops call copies of these three functions
whose global ``FIXED_KIND`` is one kind (``gearplay.sim.sampled.inline_clone(...,
kind=k)``). The tests ``FIXED_KIND == KIND_x`` then compare two compile-time
constants, numba's dead-branch pruning removes the other kinds' branches
before typing, and a loop compiled for the paper controller contains (and
compiles) no other controller: about 7 s less first compile per engine.
With ``FIXED_KIND = -1`` (these module-level functions) the kind is read
from ``C`` at run time.
"""

from __future__ import annotations

from gearplay._jit import njit
from gearplay.control.hybrid_smc import hybrid_law, hybrid_post_sample, hybrid_supervise, pack_hybrid
from gearplay.control.paper_smc import BM, CM, K_KIND, paper_law, paper_supervise
from gearplay.control.pid import pack_pid, pid_law, pid_post_sample, pid_supervise

KIND_PAPER, KIND_HYBRID, KIND_PID, KIND_NONE = 0, 1, 2, 3
KIND_CODE = {"paper-smc": KIND_PAPER, "hybrid-smc": KIND_HYBRID, "pid": KIND_PID, "none": KIND_NONE}
CS_SIZE = 32
FIXED_KIND = -1  # the kind of a kind-fixed copy (see the module docstring); -1: C[K_KIND] at run time


@njit
def supervise(C, CS, t, x):
    if FIXED_KIND == KIND_PAPER or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_PAPER):
        return paper_supervise(C, t, x)
    if FIXED_KIND == KIND_HYBRID or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_HYBRID):
        return hybrid_supervise(C, CS, t, x)
    if FIXED_KIND == KIND_PID or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_PID):
        return pid_supervise(C, CS, t, x)
    return CM


@njit
def law(C, CS, t, x, cmode, R, RT, RV):
    if FIXED_KIND == KIND_PAPER or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_PAPER):
        return paper_law(C, t, x, cmode, R, RT, RV)
    if FIXED_KIND == KIND_HYBRID or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_HYBRID):
        return hybrid_law(C, CS, t, x, cmode, R, RT, RV)
    if FIXED_KIND == KIND_PID or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_PID):
        return pid_law(C, CS, t, x, cmode, R, RT, RV)
    return 0.0, 0.0, 0.0, 0.0


@njit
def post_sample(C, CS, t, x, u, cmode):
    if FIXED_KIND == KIND_HYBRID or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_HYBRID):
        hybrid_post_sample(C, CS, t, x, u, cmode)
    elif FIXED_KIND == KIND_PID or (FIXED_KIND < 0 and int(C[K_KIND]) == KIND_PID):
        pid_post_sample(C, CS, t, x, u, cmode)


def _register() -> None:
    # gearplay.control.pack_controller imports this module before it looks the
    # packers up, so registering here is enough (no edit of control/__init__.py).
    from gearplay.control.packing import register_packer

    register_packer("hybrid-smc", pack_hybrid)
    register_packer("pid", pack_pid)


_register()

__all__ = ["supervise", "law", "post_sample", "CM", "BM", "KIND_CODE", "CS_SIZE", "KIND_HYBRID", "KIND_PID"]
