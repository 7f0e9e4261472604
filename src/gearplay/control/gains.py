"""Switching gains from the nominal model and the uncertainty bounds (eqs 27, 38).

The gains are state dependent::

    k_c(x) = c_x2 |x2| + c_0                                (eq 27, section 5)
    k_b(x) = b_x2 |x2| + N (b_x4 |x4| + b_0)                (eq 38, section 5)

with c_x2 = |Delta a_c|, c_0 = bound on |d| (contact), b_x2 = |Delta a_1|,
b_x4 = |Delta a_2|, b_0 = bound on |d| (backlash). This is the paper's
design, which leaves the Delta b u part of delta_c and delta_1 (eqs 10, 16)
out. :func:`rigorous_gain_c` / :func:`rigorous_gain_b` include it.
"""

from __future__ import annotations

from dataclasses import dataclass

from gearplay.model.params import CoefficientBounds, PlantParams


@dataclass(frozen=True)
class SwitchingGains:
    """k_c = c_x2 |x2| + c_0 and k_b = b_x2 |x2| + N (b_x4 |x4| + b_0).

    Units: c_x2, b_x2, b_x4 [1/s]; c_0, b_0 [rad/s^2]; N [-].
    ``rho_c`` = |Delta b_c|/b_cn and ``rho_b`` = |Delta b_b|/b_bn are the
    relative input-gain bounds that the rigorous gains need (< 1).
    """

    c_x2: float
    c_0: float
    b_x2: float
    b_x4: float
    b_0: float
    N: float
    rho_c: float
    rho_b: float

    def k_c(self, x2: float) -> float:
        """Contact-mode gain [rad/s^2] at motor speed x2 [rad/s] (paper rule)."""
        return self.c_x2 * abs(x2) + self.c_0

    def k_b(self, x2: float, x4: float) -> float:
        """Backlash-mode gain [rad/s^2] at motor and load speeds (paper rule)."""
        return self.b_x2 * abs(x2) + self.N * (self.b_x4 * abs(x4) + self.b_0)

    def rigorous_gain_c(self, x2: float, u_cn: float) -> float:
        """k_c including |Delta b u_c|: (k_c + rho |u_cn|) / (1 - rho)."""
        return (self.k_c(x2) + self.rho_c * abs(u_cn)) / (1.0 - self.rho_c)

    def rigorous_gain_b(self, x2: float, x4: float, u_bn: float) -> float:
        """k_b including |Delta b u_B|: (k_b + rho |u_Bn|) / (1 - rho)."""
        return (self.k_b(x2, x4) + self.rho_b * abs(u_bn)) / (1.0 - self.rho_b)

    def describe(self, digits: int = 4) -> str:
        """The gains in the paper's notation, e.g. ``k_c = 0.0403*|x2| + 0.00412``."""
        g = lambda v: f"{v:.{digits}g}"  # noqa: E731
        return (
            f"k_c = {g(self.c_x2)}*|x2| + {g(self.c_0)}; "
            f"k_b = {g(self.b_x2)}*|x2| + N*({g(self.b_x4)}*|x4| + {g(self.b_0)})"
        )


def design_gains(nominal: PlantParams, bounds: CoefficientBounds) -> SwitchingGains:
    """State-dependent gains of eqs 27 and 38 from the nominal model and bounds.

    Parameters
    ----------
    nominal : PlantParams
        The controller's model (its b_c = 1/J and b_b = 1/J_m are used for
        the relative input-gain bounds).
    bounds : CoefficientBounds
        Absolute coefficient and disturbance bounds (Table 4 style).

    Returns
    -------
    SwitchingGains

    Notes
    -----
    With :func:`gearplay.model.params.paper_table4_bounds` this returns exactly
    section 5's k_c = 0.0403|x2| + 0.00412 and
    k_b = 0.05|x2| + N(0.02121|x4| + 0.00303).
    """
    rho_c = bounds.db_c / nominal.b_c
    rho_b = bounds.db_b / nominal.b_b
    return SwitchingGains(
        c_x2=bounds.da_c,
        c_0=bounds.d_c,
        b_x2=bounds.da_1,
        b_x4=bounds.da_2,
        b_0=bounds.d_b,
        N=nominal.gear_ratio,
        rho_c=rho_c,
        rho_b=rho_b,
    )
