"""The motor-only observer's model of the mesh unloading when the teeth part (gearplay.control.observer._unload).

Without a load encoder the load is predicted open loop in the gap. When the contact law's torque turns, the rigid
pair's prediction parts the teeth at once, but the elastic mesh still pushes the load until its deflection is
gone (about 4 ms on the realistic built-ins): the load flew 4 mrad/s faster than its estimate, and each step's
braking landing met the flank at 0.2 rad/s, the bounce at 0.48 rad/s (docs/hybrid-smc.md item 25).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from conftest import load_benchmark

import gearplay
from gearplay.control import observer as O
from gearplay.control.packing import pack_controller
from gearplay.layout import ES_SIZE, K_JL, K_JM, K_KMESH, K_N, SN_H, SN_SIZE

envelope = load_benchmark("envelope")


def _motor_only(reference="steps", **extra):
    for value, ov, keep in envelope.AXES["load_counts"][2]:
        if value == 0:  # no load encoder
            return envelope._scenario(envelope.BASE, {**ov, **extra}, keep, reference)
    raise AssertionError("the envelope has no motor-only point")


def test_the_unloading_transfers_the_mesh_impulse_of_the_oscillator():
    """q(t) = q1 + (q0 - q1) cos(omega t) until q = 0: the load's speed gain is sig k / J_l int q dt."""
    C, _ = pack_controller(_motor_only())
    N, Jm, Jl, k = C[K_N], C[K_JM], C[K_JL], C[K_KMESH]
    w = math.sqrt(k * (N * N * Jm + Jl) / (N * N * Jm * Jl))
    X = np.zeros(ES_SIZE)
    SN, ES = np.zeros(SN_SIZE), np.zeros(ES_SIZE)
    O.pack(_motor_only(), SN, ES)
    assert ES[O.O_WN] == pytest.approx(w, rel=1e-12)
    SN[SN_H] = 1e-6
    tg0, tg1 = 0.27, -0.53  # the mesh's gear torque before, the rigid pair's under the new command (flank +1)
    O._unload(C, ES, X, 1.0, tg0, tg1)
    q0, q1 = tg0 / k, tg1 / k
    ts = math.acos(-q1 / (q0 - q1)) / w
    assert X[O.B_UTS] == pytest.approx(ts, rel=1e-12) and 3e-3 < ts < 5e-3
    dw = sum(O._unloading(C, SN, ES, X) for _ in range(int(ts / SN[SN_H]) + 10)) * SN[SN_H] / Jl
    want = k / Jl * (q1 * ts + (q0 - q1) * math.sin(w * ts) / w)
    assert dw == pytest.approx(want, rel=1e-3) and want > 3e-3  # rad/s
    assert O._unloading(C, SN, ES, X) == 0.0  # over: the teeth have parted
    X2 = np.zeros(ES_SIZE)
    O._unload(C, ES, X2, 1.0, -0.1, tg1)  # the mesh carried nothing toward the flank: nothing to unload
    assert X2[O.B_UTS] == 0.0 and X2[O.B_THL] == 0.0


def test_it_is_on_only_without_a_load_encoder_and_with_an_elastic_model():
    def amesh(sc):
        SN, ES = np.zeros(SN_SIZE), np.zeros(ES_SIZE)
        O.pack(sc, SN, ES)
        return ES[O.O_AMESH]

    assert amesh(_motor_only()) > 0.0
    assert amesh(gearplay.load_scenario("realistic-test2")) == 0.0  # the load encoder corrects the load
    sc = _motor_only()
    rigid = sc.nominal.replace(contact="rigid", mesh_stiffness=0.0, mesh_damping=0.0)
    assert amesh(sc.replace(controller=sc.controller.__class__(**{**sc.controller.__dict__, "nominal": rigid}))) == 0.0


def test_a_motor_only_step_lands_softly():
    """The first step of the envelope's motor-only steps (6 s): its braking landing 0.474 rad/s on the tree before
    (0.2 at the first touch, then the bounce), 0.073 with the unloading, 0.048 with the coast's push too
    (docs/hybrid-smc.md item 26), within the motor-only target of 0.1 rad/s."""
    sc = _motor_only()
    res = gearplay.simulate(sc.replace(simulation=replace(sc.simulation, duration=6.0)))
    impacts = [abs(e["relative_velocity"]) for e in res.events if e["type"] == "impact"]
    assert impacts and max(impacts) <= 0.1
