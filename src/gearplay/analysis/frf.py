"""The measured frequency response of the simulated drive: a multisine on the compiled engine, H1 and coherence.

The experiment (``controller.kind = "none"``: open loop; ``gearplay.simulate(sc, torque_input=u)``):

* **operating point**: the drive turns forward at the motor speed omega_0 against a constant
  brake torque T_pre on the load (``disturbance.kind = "constant"``, offset T_pre), engaged on the
  forward flank: the gear carries T_e0 = T_pre + F_l + B_l omega_0 / N (load side), the motor
  torque is T_0 = B_m omega_0 + F_m + T_e0 / N. At constant speed the Coulomb levels are constant
  torques: small signals see the linear contact model of :mod:`gearplay.analysis.plant`;
* **excitation**: u_k = T_0 + A s_r(k), s_r a random-phase multisine of unit peak with flat lines
  on the bins k_i Delta f of one period M h (Delta f = the band's lower edge, about 60 lines spaced
  logarithmically up to the upper edge), one phase set per realisation r (seeded by
  ``simulation.seed``); each realisation is one run of ``settle + periods`` periods, started in
  the linear model's periodic steady state (the speeds at sample 0; the mesh at zero deflection,
  a transient of the mesh mode decays in the settling period);
* **estimate**: the settled periods of all realisations, concatenated, give the H1 estimate
  H = P_uy / P_uu and the coherence |P_uy|^2 / (P_uu P_yy) (``scipy.signal.csd`` / ``welch`` /
  ``coherence``, rectangular window of one period, no overlap: the lines fall on bins, no
  leakage), read at the excited lines. u is the command applied (``torque_zoh``), y the true
  speeds omega_m, omega_l at the samples, and with ``[sensors]`` the encoder readings' backward
  differences (theta_meas,k - theta_meas,k-1) / h: the whole chain (the current loop, the delay,
  the quantisation and noise);
* **prediction**: the contact model behind the current loop, discretised for the held torque
  (ZOH), y_k = H(z) u_k; for the chain times z^-d (1 - z^-1) / h.

A linear plant makes the realisations agree line by line (coherence 1); a gear that opens
(the brake's preload crossed) or friction that sticks make them disagree (coherence < 1) and bend
H towards the gap model (the free motor).

:func:`contact_amplitude` chooses A so that the linear model's mesh-torque swing stays within half
the preload (the teeth stay in contact); a few times more crosses the gap.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

N_LINES = 60


def check_band(band, sample_rate: float):
    """(f1, f2) [Hz] checked against the sampling range (ValueError naming ``--band``)."""
    f1, f2 = (float(x) for x in band)
    nyq = 0.5 * sample_rate
    if not (math.isfinite(f1) and math.isfinite(f2) and 0.0 < f1 < f2):
        raise ValueError(f"--band {f1:g}:{f2:g}: needs 0 < F1 < F2 [Hz]")
    if f2 >= nyq:
        raise ValueError(f"--band {f1:g}:{f2:g}: F2 must be below the Nyquist frequency sample_rate / 2 = {nyq:g} Hz")
    if f1 < sample_rate / 2e6:
        raise ValueError(f"--band {f1:g}:{f2:g}: F1 below sample_rate / 2e6 = {sample_rate / 2e6:g} Hz "
                         "(one period of the multisine would exceed 2e6 samples)")
    return f1, f2


@dataclass(frozen=True)
class Multisine:
    """A random-phase multisine: ``bins`` of the period of ``M`` samples at period h; ``phases[r]`` per realisation."""

    M: int
    h: float
    bins: np.ndarray
    phases: np.ndarray

    @property
    def freqs(self) -> np.ndarray:
        return self.bins / (self.M * self.h)

    def signal(self, r: int) -> np.ndarray:
        """One period of realisation r, unit peak."""
        spec = np.zeros(self.M // 2 + 1, dtype=complex)
        spec[self.bins] = np.exp(1j * self.phases[r])
        s = np.fft.irfft(spec, n=self.M)
        return s / np.max(np.abs(s))

    def scale(self, r: int) -> float:
        """The unit-peak normalisation of realisation r: s = scale * sum cos(...)."""
        spec = np.zeros(self.M // 2 + 1, dtype=complex)
        spec[self.bins] = np.exp(1j * self.phases[r])
        return 1.0 / np.max(np.abs(np.fft.irfft(spec, n=self.M) * self.M / 2.0))


def design_multisine(band, sample_rate: float, realizations: int, seed: int = 0, n_lines: int = N_LINES) -> Multisine:
    """The multisine for ``band`` = (f1, f2) [Hz]: period 1 / f1 (rounded to whole samples), lines up to f2."""
    f1, f2 = check_band(band, sample_rate)
    h = 1.0 / sample_rate
    M = int(round(sample_rate / f1))
    k2 = int(math.floor(f2 * M * h))
    bins = np.unique(np.round(np.geomspace(1, k2, n_lines)).astype(int)) if k2 > n_lines else np.arange(1, k2 + 1)
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2 * math.pi, size=(realizations, bins.size))
    return Multisine(M, h, bins, phases)


def default_band(sc, loop_bw_hz: float | None = None):
    """(f1, f2) [Hz]: up to 3 x the contact resonance (elastic) or 10 x the loop bandwidth, 200 x the lower edge."""
    from gearplay.analysis.plant import modal_table

    fs = sc.controller.sample_rate
    mt = modal_table(sc.plant)
    cands = [3.0 * mt.resonance_hz] if mt.resonance_hz else []
    cands.append(10.0 * (loop_bw_hz or 5.0))
    f2 = min(max(cands), 0.2 * fs)
    return f2 / 200.0, f2


def discrete_models(sc):
    """The predictions: (plant outputs ``omega_m, omega_l``; gap model's ``omega_m``) as ZOH-discretised systems."""
    import control as ct

    from gearplay.analysis.plant import contact_model, gap_model, with_actuator

    lag = sc.actuator.lag if sc.actuator is not None else None
    h = 1.0 / sc.controller.sample_rate
    out = {}
    for name, sys in (("contact", contact_model(sc.plant)), ("gap", gap_model(sc.plant))):
        s = with_actuator(sys, lag)
        out[name] = ct.c2d(ct.ss(s.A, s.B[:, :1], s.C, s.D[:, :1], outputs=list(s.output_labels)), h, method="zoh")
    return out


def _at(sysd, name, z):
    i = list(sysd.output_labels).index(name)
    return np.asarray(sysd[i, 0](z), dtype=complex)


def _periodic(sysd, name, ms: Multisine, r: int, amplitude: float) -> np.ndarray:
    """The linear model's periodic response of output ``name`` to A s_r over one period (samples 0..M-1)."""
    z = np.exp(2j * math.pi * ms.bins / ms.M)
    spec = np.zeros(ms.M // 2 + 1, dtype=complex)
    spec[ms.bins] = _at(sysd, name, z) * np.exp(1j * ms.phases[r]) * amplitude * ms.scale(r) * ms.M / 2.0
    return np.fft.irfft(spec, n=ms.M)


def operating_point(sc, omega0: float, preload: float) -> dict:
    """Bias torque and the gear's load at motor speed ``omega0`` against the brake ``preload`` (module docstring)."""
    p = sc.plant
    n = p.gear_ratio
    te0 = preload + p.load_coulomb + p.load_damping * omega0 / n
    return {"omega0": float(omega0), "preload": float(preload), "mesh_torque": float(te0),
            "bias_torque": float(p.motor_damping * omega0 + p.motor_coulomb + te0 / n)}


def default_preload(sc) -> float:
    """The brake torque on the load [N m]: 10 % of N times the torque limit (or of N x 1 N m without one)."""
    lim = sc.controller.torque_limit
    return 0.1 * sc.plant.gear_ratio * (lim if lim is not None else 1.0)


def contact_amplitude(sc, ms: Multisine, preload: float, models=None) -> float:
    """The multisine's peak A [N m] whose predicted mesh-torque swing is half the gear's static load T_pre + F_l."""
    models = models or discrete_models(sc)
    swing = max(np.max(np.abs(_periodic(models["contact"], "T_e", ms, r, 1.0))) for r in range(ms.phases.shape[0]))
    return 0.5 * (preload + sc.plant.load_coulomb) / swing


def _speed_for(sc, ms, A, models) -> float:
    """omega_0 [rad/s]: three times the largest predicted speed swing (motor, or N x load), at least 1 rad/s."""
    n = sc.plant.gear_ratio
    sw = 0.0
    for r in range(ms.phases.shape[0]):
        sw = max(sw, np.max(np.abs(_periodic(models["contact"], "omega_m", ms, r, A))),
                 n * np.max(np.abs(_periodic(models["contact"], "omega_l", ms, r, A))))
    return float(max(3.0 * sw, 1.0))


def experiment_scenario(sc, op: dict, x0, duration: float):
    """The open-loop experiment: kind none, the brake as a constant load torque, output at the sample rate."""
    ctrl = dataclasses.replace(sc.controller, kind="none", options=())
    dist = dataclasses.replace(sc.disturbance, kind="constant", amplitude=0.0, offset=op["preload"])
    sim = dataclasses.replace(sc.simulation, duration=float(duration), output_rate=float(sc.controller.sample_rate),
                              initial_state=tuple(float(v) for v in x0))
    return sc.replace(controller=ctrl, disturbance=dist, simulation=sim)


@dataclass(frozen=True)
class FRF:
    """One measured frequency response (module docstring).

    Attributes
    ----------
    amplitude : float
        The multisine's peak [N m].
    freqs : array
        The excited lines [Hz].
    H, coherence, predicted : dict of str to array
        Per output (``omega_m``, ``omega_l``; with ``[sensors]`` also ``dtheta_m_meas``,
        ``dtheta_l_meas``): the H1 estimate [(rad/s)/(N m)], the coherence [-] and the linear
        contact model's response at the lines.
    gap : dict of str to array
        The gap model's response (free bodies) at the lines, for ``omega_m`` (and its encoder).
    op : dict
        The operating point (:func:`operating_point`).
    contact_fraction : float
        The share of the measured samples with the gear engaged (``plant_mode`` != 0).
    """

    amplitude: float
    freqs: np.ndarray
    H: dict
    coherence: dict
    predicted: dict
    gap: dict
    op: dict
    contact_fraction: float

    def errors(self, name: str, min_coherence: float = 0.95) -> dict:
        """Max |error| of H against the prediction [dB, deg] over the lines with coherence > ``min_coherence``."""
        ok = self.coherence[name] > min_coherence
        if not ok.any():
            return {"lines": 0, "max_db": None, "max_deg": None, "f_lo": None, "f_hi": None}
        r = self.H[name][ok] / self.predicted[name][ok]
        return {"lines": int(ok.sum()), "max_db": float(np.max(np.abs(20 * np.log10(np.abs(r))))),
                "max_deg": float(np.max(np.abs(np.degrees(np.angle(r))))),
                "f_lo": float(self.freqs[ok][0]), "f_hi": float(self.freqs[ok][-1])}


def _outputs(sc):
    names = ["omega_m", "omega_l"]
    if sc.sensors is not None:
        names.append("dtheta_m_meas")
        if sc.sensors.load_encoder:
            names.append("dtheta_l_meas")
    return names


def _predict(models, sc, name, f):
    h = 1.0 / sc.controller.sample_rate
    z = np.exp(2j * math.pi * np.asarray(f) * h)
    out = {}
    for mode, sysd in models.items():
        if name.startswith("dtheta"):
            d = sc.sensors.delay
            base = "theta_m" if name == "dtheta_m_meas" else "theta_l"
            out[mode] = (1.0 - 1.0 / z) / h * z ** (-d) * _at(sysd, base, z)
        else:
            out[mode] = _at(sysd, name, z)
    return out


def _signals(res, name, rows, h):
    if name.startswith("dtheta"):
        y = res.sensing[name[1:]]
        return (y[rows] - y[rows - 1]) / h
    return getattr(res, name)[rows]


def measure_frf(sc, amplitude: float, ms: Multisine, omega0: float, preload: float, periods: int = 3, settle: int = 1,
                models=None) -> FRF:
    """Run the multisine experiment at peak ``amplitude`` [N m] and estimate H1 and the coherence (module docstring).

    Parameters
    ----------
    sc : Scenario
        The drive (its controller is replaced by ``none``; its ``[sensors]`` and ``[actuator]`` stay).
    amplitude : float
        A, the multisine's peak [N m].
    ms : Multisine
        From :func:`design_multisine` (one run per realisation).
    omega0, preload : float
        The operating point: motor speed [rad/s] and the brake on the load [N m].
    periods, settle : int
        Periods estimated per realisation, after ``settle`` periods.

    Returns
    -------
    FRF
    """
    import gearplay
    from gearplay.sim.run import n_control_samples
    from scipy import signal

    models = models or discrete_models(sc)
    op = operating_point(sc, omega0, preload)
    fs = sc.controller.sample_rate
    h = 1.0 / fs
    p = sc.plant
    M = ms.M
    names = _outputs(sc)
    U, Y, modes = [], {n: [] for n in names}, []
    for r in range(ms.phases.shape[0]):
        w_m = omega0 + _periodic(models["contact"], "omega_m", ms, r, amplitude)[0]
        w_l = omega0 / p.gear_ratio + _periodic(models["contact"], "omega_l", ms, r, amplitude)[0]
        scn = experiment_scenario(sc, op, (p.backlash, w_m, 0.0, w_l), (settle + periods) * M * h)
        n = n_control_samples(scn)
        u = op["bias_torque"] + amplitude * np.resize(ms.signal(r), n)
        res = gearplay.simulate(scn, torque_input=u)
        rows = np.arange(settle * M, (settle + periods) * M)
        U.append(res.torque_zoh[rows])
        modes.append(res.plant_mode[rows] != 0)
        for nm in names:
            Y[nm].append(_signals(res, nm, rows, h))
    U = np.concatenate(U)
    kw = dict(fs=fs, window="boxcar", nperseg=M, noverlap=0, detrend="constant")
    _, Puu = signal.welch(U, **kw)
    H, coh, pred, gap = {}, {}, {}, {}
    for nm in names:
        y = np.concatenate(Y[nm])
        _, Puy = signal.csd(U, y, **kw)
        _, Pyy = signal.welch(y, **kw)
        b = ms.bins
        H[nm] = Puy[b] / Puu[b]
        coh[nm] = np.abs(Puy[b]) ** 2 / (Puu[b] * Pyy[b])
        pr = _predict(models, sc, nm, ms.freqs)
        pred[nm], gap[nm] = pr["contact"], pr["gap"]
    return FRF(amplitude, ms.freqs, H, coh, pred, gap, op, float(np.mean(np.concatenate(modes))))


def frf_pair(sc, band, realizations: int = 3, periods: int = 3, factor: float = 10.0) -> list:
    """The FRF at the contact amplitude and at ``factor`` times it (crossing the gap), one operating point.

    The speed omega_0 is chosen for the larger amplitude; both amplitudes are capped so that
    T_0 + A stays below the torque limit.
    """
    ms = design_multisine(band, sc.controller.sample_rate, realizations, seed=sc.simulation.seed)
    models = discrete_models(sc)
    pre = default_preload(sc)
    a_c = contact_amplitude(sc, ms, pre, models)
    amps = [a_c, factor * a_c]
    w0 = _speed_for(sc, ms, amps[-1], models)
    lim = sc.controller.torque_limit
    if lim is not None:
        room = 0.95 * lim - operating_point(sc, w0, pre)["bias_torque"]
        if room <= 0:
            raise ValueError(f"controller.torque_limit: {lim:g} N m cannot hold the FRF's operating point "
                             f"({operating_point(sc, w0, pre)['bias_torque']:.3g} N m)")
        amps = [min(a, room) for a in amps]
    return [measure_frf(sc, a, ms, w0, pre, periods=periods, models=models) for a in amps]
