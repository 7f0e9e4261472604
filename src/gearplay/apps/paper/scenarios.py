"""The paper's runs: Test 1 / Test 2 per variant, and the 16 robustness corners.

Mohammed, Al-Samarraie & Jaber (2022), section 5: the Table 2 plant, the
Table 3 controller (lambda = 25, gamma = 100, atan smoothing), the Table 4
bounds and T_L = 0.00035 sin(2 pi t / 50), from rest, 100 s, continuous-time
control (``ControllerConfig(sample_rate=0)``, the paper's MATLAB setting).
A *variant* is ``<contact>-<reading>``: plant contact model ``paper`` /
``rigid`` x controller reading ``literal`` / ``corrected`` (docs/errata.md).
"""

from __future__ import annotations

import itertools

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2, paper_table4_bounds

__all__ = ["TESTS", "CONTACTS", "READINGS", "VARIANTS", "PAPER_DURATION", "SAMPLED_RATE", "CORNER_REL", "CORNER_FIELDS",
           "CORNER_SYMBOLS", "scenario", "corner_plants", "corner_coefficients"]

TESTS = {
    "test1": ReferenceConfig(),
    "test2": ReferenceConfig(kind="steps", times=(0.0, 15.0, 35.0, 55.0, 75.0), values=(1.0, -2.0, 0.5, -1.5, -0.75)),
}
CONTACTS = ("paper", "rigid")
READINGS = ("literal", "corrected")
VARIANTS = tuple(f"{c}-{r}" for c in CONTACTS for r in READINGS)
PAPER_DURATION = 100.0  # [s]
SAMPLED_RATE = 10000.0  # [Hz] the sampled-data check and the chattering comparison
CORNER_REL = 0.2  # +/-20 % on J_m, J_l, B_m, B_l
CORNER_FIELDS = ("motor_inertia", "load_inertia", "motor_damping", "load_damping")
CORNER_SYMBOLS = ("J_m", "J_l", "B_m", "B_l")


def scenario(test: str, variant: str, duration: float = PAPER_DURATION, *, smoothing: str = "atan",
             sample_rate: float = 0.0, plant=None, nominal=None) -> Scenario:
    """The scenario of one run of the paper's section 5.

    Parameters
    ----------
    test : str
        A key of :data:`TESTS` (``test1``: x3d = 2 sin(2 pi t / 50) rad;
        ``test2``: x3d = 1, -2, 0.5, -1.5, -0.75 rad switching at 15, 35, 55, 75 s).
    variant : str
        ``<contact>-<reading>``, one of :data:`VARIANTS`.
    duration : float
        Simulated time [s].
    smoothing : str
        ``atan`` (eq 39) or ``sign``.
    sample_rate : float
        Controller rate [Hz]; 0 = continuous-time control.
    plant : PlantParams, optional
        Replaces the true plant (the corners).
    nominal : PlantParams, optional
        The controller's model (None = the plant itself).

    Returns
    -------
    Scenario
    """
    contact, reading = variant.split("-")
    true = plant if plant is not None else paper_table2(contact=contact)
    ctrl = ControllerConfig(sample_rate=sample_rate, reading=reading, smoothing=smoothing,
                            bounds=paper_table4_bounds(), nominal=nominal)
    return Scenario(f"paper-{test}-{variant}", true, controller=ctrl, reference=TESTS[test],
                    simulation=SimulationConfig(duration=float(duration)))


def corner_plants(contact: str):
    """The 16 corners of the robustness box.

    Yields
    ------
    (label, signs, plant)
        ``plant`` = Table 2 with J_m, J_l, B_m, B_l each x (1 +/- CORNER_REL);
        ``label`` like ``"J_m+ J_l− B_m+ B_l−"``; ``signs`` the four +/-1.
    """
    base = paper_table2(contact=contact)
    for signs in itertools.product((-1, 1), repeat=len(CORNER_FIELDS)):
        ch = {f: getattr(base, f) * (1 + s * CORNER_REL) for f, s in zip(CORNER_FIELDS, signs)}
        label = " ".join(f"{sym}{'+' if s > 0 else '−'}" for sym, s in zip(CORNER_SYMBOLS, signs))
        yield label, signs, base.replace(**ch)


def corner_coefficients() -> list[dict]:
    """How far the corners move the controller's model coefficients, against Table 4.

    Returns
    -------
    list of dict
        Per coefficient (a_c, b_c, a_1, a_2, b_b, d (CM), d (BM)): ``nominal``,
        ``max_dev`` = max over the corners of |coefficient - nominal|,
        ``bound`` (Table 4) and ``ratio`` = max_dev / bound.

    Notes
    -----
    The disturbance rows map the T_L amplitude through each corner's
    inertias: d_c = T_L / (J N) in CM, d_b = T_L / J_l in BM.
    """
    nom = paper_table2()
    b = paper_table4_bounds()
    amp = DisturbanceConfig().amplitude  # the T_L amplitude of the runs
    rows = {"a_c": ("da_c", lambda p: p.a_c), "b_c": ("db_c", lambda p: p.b_c), "a_1": ("da_1", lambda p: p.a_1),
            "a_2": ("da_2", lambda p: p.a_2), "b_b": ("db_b", lambda p: p.b_b)}
    out = []
    plants = [p for _, _, p in corner_plants("rigid")]
    for name, (key, fn) in rows.items():
        dev = max(abs(fn(p) - fn(nom)) for p in plants)
        out.append({"coefficient": name, "nominal": fn(nom), "max_dev": dev, "bound": getattr(b, key), "ratio": dev / getattr(b, key)})
    d_c = max(amp / (p.J * p.gear_ratio) for p in plants)
    d_b = max(amp / p.load_inertia for p in plants)
    out.append({"coefficient": "d (CM)", "nominal": amp / (nom.J * nom.gear_ratio), "max_dev": d_c, "bound": b.d_c, "ratio": d_c / b.d_c})
    out.append({"coefficient": "d (BM)", "nominal": amp / nom.load_inertia, "max_dev": d_b, "bound": b.d_b, "ratio": d_b / b.d_b})
    return out
