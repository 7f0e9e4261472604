"""The measured FRF of the simulated drive against the linear contact model (issue 22's small-amplitude target)."""

from __future__ import annotations

import numpy as np
import pytest

import gearplay
from gearplay.analysis.frf import (check_band, contact_amplitude, default_preload, design_multisine, discrete_models,
                                   frf_pair)


@pytest.fixture(scope="module")
def elastic_frf():
    sc = gearplay.load_scenario("elastic-test1")
    return sc, frf_pair(sc, (1.0, 100.0), realizations=2, periods=2)


def test_small_amplitude_matches_the_linear_model(elastic_frf):
    """Target: within 1 dB and 5 deg where the coherence exceeds 0.95 (measured: 1e-4 dB, 1e-3 deg, every line)."""
    _, (small, _) = elastic_frf
    assert small.contact_fraction == 1.0  # the brake's preload keeps the teeth together
    for name in ("omega_m", "omega_l"):
        e = small.errors(name)
        assert e["lines"] == small.freqs.size  # every line coherent
        assert e["max_db"] < 1.0 and e["max_deg"] < 5.0
        assert e["max_db"] < 1e-2 and e["max_deg"] < 1e-1  # what it is, with margin
    # the band crosses the anti-resonance (27.7 Hz) and the resonance (34.1 Hz)
    mag = np.abs(small.H["omega_m"])
    f = small.freqs
    assert f[np.argmin(mag[(f > 20) & (f < 40)]) + np.count_nonzero(f <= 20)] == pytest.approx(27.7, abs=1.5)


def test_large_amplitude_opens_the_gear_and_bends_the_frf(elastic_frf):
    _, (small, large) = elastic_frf
    assert large.amplitude == pytest.approx(10 * small.amplitude)
    assert large.contact_fraction < 0.9
    r = large.H["omega_m"] / large.predicted["omega_m"]
    assert np.max(np.abs(20 * np.log10(np.abs(r)))) > 0.5
    assert np.min(large.coherence["omega_m"]) < 0.99


def test_contact_amplitude_keeps_half_the_preload():
    sc = gearplay.load_scenario("physical-test1")
    ms = design_multisine((0.5, 50.0), sc.controller.sample_rate, 2)
    pre = default_preload(sc)
    A = contact_amplitude(sc, ms, pre, discrete_models(sc))
    assert 0 < A < sc.controller.torque_limit
    assert ms.bins[0] == 1 and ms.freqs[-1] <= 50.0


@pytest.mark.parametrize("band, msg", [((0.0, 10.0), "needs 0 < F1 < F2"), ((10.0, 5.0), "needs 0 < F1 < F2"),
                                       ((1.0, 5000.0), "below the Nyquist frequency"), ((1e-9, 10.0), "F1 below")])
def test_band_outside_the_sampling_range(band, msg):
    with pytest.raises(ValueError, match=rf"^--band .*{msg}"):
        check_band(band, 10000.0)
