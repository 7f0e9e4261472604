"""The drive's linear models per mode, as python-control systems, and their modal numbers.

Every model is the scenario's own plant (:class:`~gearplay.model.params.PlantParams`) with
the gear's nonlinearity fixed in one mode and friction left out (at a constant-speed operating
point the Coulomb levels are constant torques: they shift the operating point, not the small
signal). Inputs ``T_m`` (motor torque [N m]) and ``T_L`` (the load torque, resisting, with the
engine's sign: ``disturbance`` of docs/scenario.md [N m]); outputs
``theta_m`` [rad], ``omega_m`` [rad/s], ``theta_l`` [rad], ``omega_l`` [rad/s] and ``T_e``,
the torque the gear puts on the load [N m]. Angles are deviations from the operating point.

Contact, elastic mesh (``contact = "elastic"``), states (theta_m, omega_m, theta_l, omega_l)::

    J_m omega_m' = T_m - B_m omega_m - T_e / N
    J_l omega_l' = -T_L - B_l omega_l + T_e
    T_e = k (theta_m / N - theta_l) + c (omega_m / N - omega_l)      (k, c load side)

Contact, rigid teeth (``rigid``, ``paper``): one body on the motor side, states (theta_m, omega_m),
theta_l = theta_m / N::

    J omega_m' = T_m - T_L / N - B omega_m,   J = J_m + J_l / N^2,  B = B_m + B_l / N^2   (eq 5)
    T_e = (J_l / N) omega_m' + (B_l / N) omega_m + T_L

Gap (backlash mode): two free bodies, T_e = 0::

    J_m omega_m' = T_m - B_m omega_m,    J_l omega_l' = -T_L - B_l omega_l

With ``[actuator] lag`` tau a model may carry the current loop, T_m' = (u - T_m) / tau, with the
command ``u`` as its input (:func:`with_actuator`).

Modal numbers of the elastic contact mode (closed forms, docs/realistic-plant.md): the
resonance omega_r = sqrt(k / mu_l), mu_l = J_l N^2 J_m / (J_l + N^2 J_m); the anti-resonance of
T_m -> omega_m, omega_a = sqrt(k / J_l) (the load alone on the mesh); the inertia ratio
R = J_l / (N^2 J_m), omega_r = omega_a sqrt(1 + R).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

INPUTS = ("T_m", "T_L")
OUTPUTS = ("theta_m", "omega_m", "theta_l", "omega_l", "T_e")


def _ss(A, B, C, D, name, inputs=INPUTS, states=None):
    import control as ct

    return ct.ss(np.asarray(A, float), np.asarray(B, float), np.asarray(C, float), np.asarray(D, float),
                 inputs=list(inputs), outputs=list(OUTPUTS), states=states, name=name)


def contact_model(plant):
    """The contact mode's linear model (elastic mesh or rigid pair), a named ``StateSpace``.

    Parameters
    ----------
    plant : PlantParams
        ``contact = "elastic"``: the two-mass model with the mesh stiffness k and damping c
        (load side); otherwise the rigid pair of eq 5.

    Returns
    -------
    control.StateSpace
        Inputs ``T_m, T_L`` [N m]; outputs ``theta_m, omega_m, theta_l, omega_l, T_e``;
        equations in the module docstring.
    """
    jm, jl, bm, bl, n = plant.motor_inertia, plant.load_inertia, plant.motor_damping, plant.load_damping, plant.gear_ratio
    if plant.contact == "elastic":
        k, c = plant.mesh_stiffness, plant.mesh_damping
        # T_e = k (th_m/N - th_l) + c (w_m/N - w_l): the row of T_e over the state
        te = np.array([k / n, c / n, -k, -c])
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1] = -te / (n * jm)
        A[1, 1] -= bm / jm
        A[2, 3] = 1.0
        A[3] = te / jl
        A[3, 3] -= bl / jl
        B = np.array([[0.0, 0.0], [1.0 / jm, 0.0], [0.0, 0.0], [0.0, -1.0 / jl]])
        C = np.vstack([np.eye(4), te])
        D = np.zeros((5, 2))
        return _ss(A, B, C, D, "contact", states=["theta_m", "omega_m", "theta_l", "omega_l"])
    J, Bt = plant.J, plant.B
    A = np.array([[0.0, 1.0], [0.0, -Bt / J]])
    B = np.array([[0.0, 0.0], [1.0 / J, -1.0 / (n * J)]])
    C = np.array([[1.0, 0.0], [0.0, 1.0], [1.0 / n, 0.0], [0.0, 1.0 / n],
                  [0.0, -(jl / n) * Bt / J + bl / n]])
    D = np.array([[0.0, 0.0]] * 4 + [[(jl / n) / J, 1.0 - (jl / n) / (n * J)]])
    return _ss(A, B, C, D, "contact", states=["theta_m", "omega_m"])


def gap_model(plant):
    """The backlash (gap) mode: two free bodies, T_e = 0, a named ``StateSpace`` (module docstring)."""
    jm, jl, bm, bl = plant.motor_inertia, plant.load_inertia, plant.motor_damping, plant.load_damping
    A = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, -bm / jm, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, -bl / jl]])
    B = np.array([[0.0, 0.0], [1.0 / jm, 0.0], [0.0, 0.0], [0.0, -1.0 / jl]])
    C = np.vstack([np.eye(4), np.zeros(4)])
    return _ss(A, B, C, np.zeros((5, 2)), "gap", states=["theta_m", "omega_m", "theta_l", "omega_l"])


def with_actuator(sys, lag: float | None):
    """``sys`` behind the current loop T_m' = (u - T_m) / lag: inputs ``u, T_L`` (``lag`` None: ``sys``).

    Parameters
    ----------
    sys : control.StateSpace
        A model of this module (inputs ``T_m, T_L``).
    lag : float or None
        tau [s], ``actuator.lag``.
    """
    if lag is None:
        return sys
    import control as ct

    act = ct.ss([[-1.0 / lag]], [[1.0 / lag]], [[1.0]], [[0.0]], inputs=["u"], outputs=["T_m"], name="actuator")
    return ct.interconnect([act, sys], inputs=["u", "T_L"], outputs=list(OUTPUTS), name=f"{sys.name}+actuator")


def mode_models(sc) -> dict:
    """The scenario's plant per mode: ``{"contact": StateSpace, "gap": StateSpace}`` (module docstring)."""
    return {"contact": contact_model(sc.plant), "gap": gap_model(sc.plant)}


@dataclass(frozen=True)
class ModalTable:
    """The contact mode's resonance numbers, from the model and from the closed forms.

    Attributes
    ----------
    contact : str
        The plant's contact model.
    inertia_ratio : float
        R = J_l / (N^2 J_m) [-].
    resonance_hz, antiresonance_hz : float or None
        From the model: the undamped natural frequencies sqrt(eig(M^-1 K)) of the contact model's
        A matrix (its velocity rows over its position columns are -M^-1 K) and the zeros'
        natural frequency of T_m -> omega_m [Hz]; None for rigid contact.
    resonance_closed_hz, antiresonance_closed_hz : float or None
        sqrt(k / mu_l) / 2 pi and sqrt(k / J_l) / 2 pi [Hz].
    poles : list of dict
        The contact model's poles (python-control ``damp``): ``re, im`` [1/s], ``wn_hz`` [Hz], ``zeta``.
    resonance_zeta, antiresonance_zeta : float or None
        Damping ratios of the resonant pole pair and of the anti-resonant zero pair [-].
    """

    contact: str
    inertia_ratio: float
    resonance_hz: float | None
    antiresonance_hz: float | None
    resonance_closed_hz: float | None
    antiresonance_closed_hz: float | None
    resonance_zeta: float | None
    antiresonance_zeta: float | None
    poles: tuple

    def as_dict(self) -> dict:
        from dataclasses import asdict

        d = asdict(self)
        d["poles"] = [dict(p) for p in self.poles]
        return d


def _pair(roots):
    """(wn [rad/s], zeta) of the complex pair with the largest natural frequency, or (None, None)."""
    cx = [r for r in np.atleast_1d(roots) if abs(r.imag) > 1e-12 * max(1.0, abs(r))]
    if not cx:
        return None, None
    r = max(cx, key=abs)
    wn = abs(r)
    return float(wn), float(-r.real / wn)


def modal_table(plant) -> ModalTable:
    """Resonance and anti-resonance of the contact mode, from the model and in closed form.

    Parameters
    ----------
    plant : PlantParams

    Returns
    -------
    ModalTable

    Notes
    -----
    The model's undamped resonance is read from its own A matrix: with the state
    (theta_m, omega_m, theta_l, omega_l), the velocity rows over the position columns are
    -M^-1 K, whose non-zero eigenvalue is k / mu_l. The anti-resonance is the natural frequency
    of the zeros of T_m -> omega_m, J_l s^2 + (B_l + c) s + k = 0.
    """
    n = plant.gear_ratio
    R = plant.load_inertia / (n * n * plant.motor_inertia)
    sys = contact_model(plant)
    with np.errstate(divide="ignore", invalid="ignore"):  # (a pole at 0 has no damping ratio)
        wn, zeta, poles = sys.damp()
    pl = tuple({"re": float(p.real), "im": float(p.imag), "wn_hz": float(w / (2 * math.pi)),
                "zeta": float(z) if np.isfinite(z) else None}
               for p, w, z in zip(poles, wn, zeta))
    if plant.contact != "elastic":
        return ModalTable(plant.contact, R, None, None, None, None, None, None, pl)
    from gearplay.model.mesh import reduced_load_inertia

    A = sys.A
    mk = -A[np.ix_([1, 3], [0, 2])]  # M^-1 K
    lam = np.linalg.eigvals(mk)
    w_res = math.sqrt(float(np.max(lam.real)))
    zs = sys[1, 0].zeros()  # T_m -> omega_m
    w_zero, z_zero = _pair(zs)
    _, z_res = _pair(poles)
    mu = reduced_load_inertia(plant.motor_inertia, plant.load_inertia, n)
    k = plant.mesh_stiffness
    tp = 2 * math.pi
    return ModalTable(
        contact=plant.contact,
        inertia_ratio=R,
        resonance_hz=w_res / tp,
        antiresonance_hz=None if w_zero is None else w_zero / tp,
        resonance_closed_hz=math.sqrt(k / mu) / tp,
        antiresonance_closed_hz=math.sqrt(k / plant.load_inertia) / tp,
        resonance_zeta=z_res,
        antiresonance_zeta=z_zero,
        poles=pl,
    )
