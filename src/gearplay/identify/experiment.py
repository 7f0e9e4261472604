"""``gearplay experiment``: an identification experiment a drive can run safely, designed from rough values.

From the scenario's rough values -- gear ratio N, a guess of J_m and J_l (J = J_m + J_l / N^2), of
the gap beta (and of the mesh stiffness when it is elastic), the torque limit T_max and the sample
rate f_s -- the experiment is (docs/identification.md gives the same equations):

* **position keeper** (controller kind ``keeper``): a low-gain PD on the motor encoder,
  u_k = K_p (N x_k - theta^_m,k) + K_d (N xdot_k - omega^_m,k), critically damped at omega_k on the
  rigid guess, K_p = J omega_k^2, K_d = 2 J omega_k, omega_k = 2 pi min(1 Hz, f_n / 20); speed omega^
  from the filtered backward difference at f_c = 10 omega_k / (2 pi) (docs/realism.md);
* **slow reversals**: x(t) = A (1 - cos(2 pi t / T_r)) (from rest), motor stroke 2 N A = 8 beta (so
  every half period crosses the gap 2 beta and then drives the load three times as far),
  T_r = duration / 4 (eight reversals); the motor crosses the gap at no more than N A 2 pi / T_r
  (the creep speed);
* **torque multisine** u_ff(t) = sum_j a sin(2 pi f_j t + phi_j) on the 1 Hz grid, M log-spaced lines
  in [f_lo, f_hi], f_lo = max(2 Hz, 3 omega_k / 2 pi) (above the keeper), f_hi = min(f_s / 20,
  3 f_n) (f_n the guessed mesh frequency; 200 Hz without one), Schroeder phases
  phi_j = -pi j (j - 1) / M (a low crest factor), equal amplitudes a with peak |u_ff| = 0.25 T_max;
  the planned keeper torque J N A (2 pi / T_r)^2 + K_p x 2 % of N A stays within the rest.

:func:`simulate_experiment` runs it on the scenario's plant through its ``[sensors]`` and
``[actuator]`` (``simulate(sc, torque_input=u_ff)``) and returns the log: t, the applied torque
(``torque_zoh``) and the encoder readings taken at t_k.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Experiment", "design_experiment", "excitation", "experiment_scenario", "simulate_experiment",
           "experiment_record"]

#: peak of the multisine as a fraction of the torque limit
MULTISINE_PEAK = 0.25
#: number of multisine lines
MULTISINE_LINES = 30


@dataclass(frozen=True)
class Experiment:
    """The designed experiment (module docstring); every field in SI units."""

    sample_rate: float  # [Hz]
    duration: float  # [s]
    gear_ratio: float
    torque_limit: float  # [N m]
    keeper_bandwidth: float  # omega_k [rad/s]
    K_p: float  # [N m/rad]
    K_d: float  # [N m s/rad]
    speed_filter: float  # f_c [Hz]
    amplitude: float  # A, load side [rad]
    period: float  # T_r [s]
    frequencies: tuple  # f_j [Hz]
    amplitudes: tuple  # a_j [N m]
    phases: tuple  # phi_j [rad]
    crossing_speed: float  # upper bound of the motor speed in the gap [rad/s]
    planned_peak_torque: float  # [N m]

    def as_dict(self) -> dict:
        return asdict(self)


def _mesh_frequency(plant) -> float:
    if plant.contact != "elastic":
        return math.inf
    from gearplay.model.mesh import mesh_properties

    return float(mesh_properties(plant).frequency_hz)


def design_experiment(sc, duration: float = 20.0) -> Experiment:
    """The experiment of the module docstring from the rough values of ``sc``.

    Raises
    ------
    ValueError
        ``controller.torque_limit`` missing, ``controller.sample_rate`` not > 0, a gap of 0.
    """
    c, p = sc.controller, sc.plant
    if not c.sample_rate or c.sample_rate <= 0:
        raise ValueError("controller.sample_rate: the experiment runs sampled, needs sample_rate > 0")
    if c.torque_limit is None:
        raise ValueError("controller.torque_limit: the experiment needs the drive's torque limit")
    if not p.backlash > 0:
        raise ValueError("plant.backlash: the experiment needs a guess of the gap > 0")
    if not duration > 0:
        raise ValueError(f"--duration: must be > 0 (got {duration!r})")
    fs, T, N, J = float(c.sample_rate), float(c.torque_limit), float(p.gear_ratio), float(p.J)
    fn = _mesh_frequency(p)
    wk = 2 * math.pi * min(1.0, fn / 20.0)
    kp, kd = J * wk ** 2, 2 * J * wk
    fc = 10.0 * wk / (2 * math.pi)
    A = 4.0 * p.backlash / N
    Tr = duration / 4.0
    f_lo = max(2.0, 3.0 * wk / (2 * math.pi))
    f_hi = min(fs / 20.0, 3.0 * fn if math.isfinite(fn) else 200.0)
    if f_hi <= f_lo:
        f_hi = f_lo * 10.0
    lines = np.unique(np.round(np.geomspace(f_lo, f_hi, MULTISINE_LINES)).astype(int))
    M = len(lines)
    phases = -math.pi * np.arange(1, M + 1) * np.arange(0, M) / M
    t = np.arange(int(round(fs))) / fs  # one period of the 1 Hz grid
    unit = np.sin(2 * math.pi * lines[None, :] * t[:, None] + phases[None, :]).sum(axis=1)
    a = MULTISINE_PEAK * T / float(np.max(np.abs(unit)))
    keeper = J * N * A * (2 * math.pi / Tr) ** 2 + kp * 0.02 * N * A
    return Experiment(sample_rate=fs, duration=float(duration), gear_ratio=N, torque_limit=T, keeper_bandwidth=wk,
                      K_p=kp, K_d=kd, speed_filter=fc, amplitude=A, period=Tr,
                      frequencies=tuple(float(f) for f in lines), amplitudes=tuple([a] * M),
                      phases=tuple(float(x) for x in np.mod(phases, 2 * math.pi)),
                      crossing_speed=N * A * 2 * math.pi / Tr, planned_peak_torque=MULTISINE_PEAK * T + keeper)


def excitation(exp: Experiment, n: int) -> np.ndarray:
    """u_ff at the first n samples t_k = k / f_s [N m]."""
    t = np.arange(n) / exp.sample_rate
    u = np.zeros(n)
    for f, a, ph in zip(exp.frequencies, exp.amplitudes, exp.phases):
        u += a * np.sin(2 * math.pi * f * t + ph)
    return u


def experiment_scenario(sc, exp: Experiment):
    """``sc`` running the experiment: the keeper with the designed gains, the sine reference, no load torque
    change, output at every sample."""
    from gearplay.model.config import ReferenceConfig

    opts = dict(sc.controller.options) if sc.controller.kind == "keeper" else {}
    opts.update(position_gain=exp.K_p, speed_gain=exp.K_d, speed_filter=exp.speed_filter)
    ctrl = sc.controller.__class__(**{**sc.controller.__dict__, "kind": "keeper", "options": tuple(sorted(opts.items()))})
    ref = ReferenceConfig(kind="sine", amplitude=exp.amplitude, period=exp.period, phase=-math.pi / 2,
                          offset=exp.amplitude)
    sim = sc.simulation.__class__(**{**sc.simulation.__dict__, "duration": exp.duration, "output_rate": exp.sample_rate,
                                     "initial_state": (0.0, 0.0, 0.0, 0.0)})
    return sc.replace(controller=ctrl, reference=ref, simulation=sim)


def simulate_experiment(sc, exp: Experiment) -> tuple:
    """Run the experiment on ``sc``'s plant; returns (Result, log dict t / torque / theta_m / theta_l).

    The readings are the encoders' (``[sensors]``: quantised, noisy) taken at t_k: the sensing columns
    shifted back by ``sensors.delay`` + 1 samples (the last ones dropped); without ``[sensors]`` the exact
    angles. The torque is the command
    applied from t_k on (``torque_zoh``). ``theta_l`` is absent without a load encoder.
    """
    from gearplay.sim.run import n_control_samples, simulate

    esc = experiment_scenario(sc, exp)
    n = n_control_samples(esc)
    res = simulate(esc, torque_input=excitation(exp, n))
    m = min(n, len(res.t))
    if res.sensing is not None:
        # the sensing row at t_i holds the reading of the sample before, taken ``delay`` samples earlier still
        d = sc.sensors.delay + 1
        ym = np.asarray(res.sensing["theta_m_meas"])[d:m]
        yl = np.asarray(res.sensing["theta_l_meas"])[d:m] if sc.sensors.load_encoder else None
        m = m - d
    else:
        ym = res.theta_m[:m]
        yl = res.theta_l[:m]
    log = {"t": res.t[:m], "torque": res.torque_zoh[:m], "theta_m": ym}
    if yl is not None:
        log["theta_l"] = yl
    return res, log


def experiment_record(exp: Experiment, sc) -> dict:
    """experiment.json: the law, the gains, the reference, the excitation, the bounds (module docstring)."""
    return {
        "scenario": sc.name,
        "equations": {
            "command": "u_k = K_p (N x(t_k) - theta_m_hat_k) + K_d (N xdot(t_k) - omega_m_hat_k) + u_ff(t_k), "
                       "held over [t_k, t_k+1), clipped to +/- torque_limit",
            "reference": "x(t) = amplitude (1 - cos(2 pi t / period)) [rad, load side]",
            "speed": "omega_m_hat_k = omega_m_hat_(k-1) + a ((y_k - y_(k-1)) / h - omega_m_hat_(k-1)), "
                     "a = 1 - exp(-2 pi speed_filter h), y the centred encoder reading",
            "excitation": "u_ff(t) = sum_j amplitudes[j] sin(2 pi frequencies[j] t + phases[j])",
        },
        "sample_rate_hz": exp.sample_rate, "duration_s": exp.duration, "gear_ratio": exp.gear_ratio,
        "torque_limit_nm": exp.torque_limit,
        "keeper": {"K_p_nm_per_rad": exp.K_p, "K_d_nms_per_rad": exp.K_d, "bandwidth_rad_s": exp.keeper_bandwidth,
                   "speed_filter_hz": exp.speed_filter},
        "reference": {"kind": "sine", "amplitude_rad": exp.amplitude, "period_s": exp.period,
                      "offset_rad": exp.amplitude, "motor_stroke_rad": 2 * exp.gear_ratio * exp.amplitude},
        "excitation": {"kind": "multisine", "frequencies_hz": list(exp.frequencies),
                       "amplitudes_nm": list(exp.amplitudes), "phases_rad": list(exp.phases),
                       "peak_nm": MULTISINE_PEAK * exp.torque_limit},
        "bounds": {"crossing_speed_rad_s": exp.crossing_speed, "planned_peak_torque_nm": exp.planned_peak_torque},
    }
