"""gearplay.model.reference: the sine memo the sampled engine hands to the law, and reversals on a sample time."""

from __future__ import annotations

import math

import numpy as np

from gearplay.model.config import ReferenceConfig
from gearplay.model.reference import load_reference, pack, set_sine_memo
from gearplay.layout import R_OFFSET, R_PHASE, R_TMEMO, R_W
from gearplay.model.trig import sincos


def test_memo_is_used_only_at_its_time():
    R, RT, RV = pack(ReferenceConfig(amplitude=2.0, period=50.0, phase=0.3))
    assert math.isnan(R[R_TMEMO])  # pack leaves it empty
    t = 3.25
    direct = load_reference(R, RT, RV, t, False)
    s, c = sincos(R[R_W] * t + R[R_PHASE])
    set_sine_memo(R, t, s, c)
    assert load_reference(R, RT, RV, t, False) == direct  # the same values: bit-identical
    set_sine_memo(R, t, 0.5, -0.5)  # deliberately different: proves the memo is read at t ...
    x, v, a, _ = load_reference(R, RT, RV, t, False)
    assert x == R[R_OFFSET] + 2.0 * 0.5 and v == 2.0 * R[R_W] * -0.5
    assert load_reference(R, RT, RV, t + 1e-3, False) == load_reference(*pack(ReferenceConfig(amplitude=2.0, period=50.0, phase=0.3)), t + 1e-3, False)  # ... and only there


def test_reversal_on_a_sample_time_takes_the_next_direction():
    """At a zero of the velocity the push side is the next motion's, whatever the rounding of cos."""
    ref = ReferenceConfig(amplitude=0.5, period=2.0)  # velocity zeros at t = 0.5, 1.5, ...
    R, RT, RV = pack(ref)
    for t, next_side in ((0.5, -1.0), (1.5, 1.0), (2.5, -1.0)):
        assert load_reference(R, RT, RV, t, False)[3] == next_side
        # a perturbed cos of either sign (a rotated sine, another libm) decides the same
        s, c = sincos(R[R_W] * t + R[R_PHASE])
        for dc in (-3e-15, 3e-15):
            set_sine_memo(R, t, s, c + dc)
            assert load_reference(R, RT, RV, t, False)[3] == next_side
        # just before and after the zero: the current and the next direction
        assert load_reference(R, RT, RV, t - 1e-9, False)[3] == -next_side
        assert load_reference(R, RT, RV, t + 1e-9, False)[3] == next_side


def test_sampled_engine_leaves_the_memo_empty():
    from gearplay.apps.bench import test1
    from gearplay.control.registry import spec_of
    from gearplay.layout import EV_COLS, FAIL_SIZE, OUT_COLS, OUT_T, OUT_X3D
    from gearplay.model.contact import contact_of
    from gearplay.sim.chain import pack_chain
    from gearplay.sim.driver import run_driver
    from gearplay.sim.packing import packed as _packed

    sc = test1(0.05, 10000.0)
    spec = spec_of(sc.controller.kind)
    P, D, R, RT, RV, C, CS, x0 = _packed(sc)
    OUT = np.zeros((51, OUT_COLS))
    EV = np.zeros((100, EV_COLS))
    status, n, _, _ = run_driver(spec, contact_of(sc.plant.contact), P, D, R, RT, RV, C, CS, x0, 0.05, 1e-4, 1e-3, OUT,
                                 EV, 99, np.zeros(FAIL_SIZE), pack_chain(sc, spec, 51, 501))
    assert status == 0 and n == 51
    assert math.isnan(R[R_TMEMO])
    # the rows' x3d (from the rotated sine) agree with the direct reference to rounding
    x3d = np.array([load_reference(R, RT, RV, t, True)[0] for t in OUT[:n, OUT_T]])
    np.testing.assert_allclose(OUT[:n, OUT_X3D], x3d, rtol=0, atol=1e-15)
