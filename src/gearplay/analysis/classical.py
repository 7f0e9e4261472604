"""The classical single-nonlinearity loops of the pid drive, for the harmonic balance.

Each formulation isolates one nonlinearity and lumps everything else into the linear part G
(negative feedback, G from the nonlinearity's output to its input), with the pid
u = -(K_y y + K_m theta_m) of :meth:`gearplay.analysis.loop.PidLoop.gains` (y = N theta_l, motor
units), P_m = 1 / (J_m s^2 + B_m s), P_l = 1 / (J_l s^2 + B_l s):

* **dead zone** (``contact = "elastic"``): input the load-side deflection x = theta_m / N - theta_l,
  output the mesh torque T_e = N_mesh(A, omega) x (:func:`gearplay.analysis.describing.mesh_df`);
  the two free bodies and the pid::

      theta_l = P_l T_e,   theta_m = -P_m (N K_y P_l + 1/N) T_e / (1 + P_m K_m)
      G = -x / T_e = P_l + P_m (N K_y P_l + 1/N) / (N (1 + P_m K_m))

  and Delta = 1 + N_dz(A) (k + j omega c) G;
* **rigid backlash** (``rigid`` / ``paper``; Tustin's hysteresis): input theta_m, output
  y = N theta_l = N_bl(A) theta_m, the load riding on the motor while driven (the rigid pair's
  J, B of eq 5): G = K_y / (J s^2 + B s + K_m);
* **Coulomb friction** on the motor (level F_m, input the motor speed) or on the load (F_l, input
  the load speed), in rigid contact (y = theta_m): with G_f = s / (J s^2 + B s + K_m + K_y) (a
  motor-side torque to the motor speed), G = G_f for the motor and G = G_f / N^2 for the load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gearplay.analysis.balance import solve_balance
from gearplay.analysis.describing import backlash_df, coulomb_df, dead_zone_df


@dataclass(frozen=True)
class Balance:
    """One formulation and its crossings (for the table, the json and the Nyquist figure).

    Attributes
    ----------
    name : str
        ``"dead zone"``, ``"backlash (Tustin)"``, ``"Coulomb (motor)"``, ``"Coulomb (load)"``.
    G : callable
        omega [rad/s] -> the linear part's frequency response.
    N : callable
        A -> N(A) (real or complex; for the mesh the k + j omega c factor is in G).
    a_min : float
        N = 0 below this amplitude.
    a_grid, w_grid : arrays
        The search grids.
    crossings : list of Crossing
    input : str
        The nonlinearity's input (what A is).
    amplitudes : callable
        (omega, A) -> dict of the predicted amplitudes of theta_m and theta_l [rad].
    """

    name: str
    G: object
    N: object
    a_min: float
    a_grid: np.ndarray
    w_grid: np.ndarray
    crossings: list
    input: str
    amplitudes: object = field(default=None)


def _w_grid(h: float, n: int = 3000):
    return np.logspace(-2, math.log10(0.999 * math.pi / h), n)


def _motor_load(p):
    jm, jl, bm, bl = p.motor_inertia, p.load_inertia, p.motor_damping, p.load_damping

    def Pm(s):
        return 1.0 / (jm * s * s + bm * s)

    def Pl(s):
        return 1.0 / (jl * s * s + bl * s)

    return Pm, Pl


def dead_zone_balance(sc, loop) -> Balance:
    """The elastic mesh's dead zone in the pid loop (module docstring)."""
    p = sc.plant
    n, k, c = p.gear_ratio, p.mesh_stiffness, p.mesh_damping
    delta = p.backlash / n
    Pm, Pl = _motor_load(p)

    def parts(w):
        s = 1j * np.asarray(w, dtype=float)
        Ky, Km = loop.gains(w)
        pm, pl = Pm(s), Pl(s)
        th_m = -pm * (n * Ky * pl + 1.0 / n) / (1.0 + pm * Km)  # per unit T_e
        return s, pl, th_m, pl - th_m / n  # G = -x / T_e = theta_l - theta_m / N per unit T_e

    def G(w):
        s, _, _, g = parts(w)
        return (k + c * s) * g

    def N(A):
        return dead_zone_df(A, delta)

    def amplitudes(w, A):
        _, pl, th_m, g = parts(np.array([w]))
        te = A / abs(g[0])  # |T_e| from |x| = |G| |T_e|
        return {"theta_m": float(abs(th_m[0]) * te), "theta_l": float(abs(pl[0]) * te), "T_e": float(te)}

    wg = _w_grid(loop.h)
    ag = delta * (1.0 + np.logspace(-9, 3, 1500))
    cr = solve_balance(G, N, wg, ag, delta, "theta_m/N - theta_l [rad]")
    return Balance("dead zone", G, N, delta, ag, wg, cr, "theta_m/N - theta_l [rad]", amplitudes)


def backlash_balance(sc, loop) -> Balance:
    """Tustin's rigid backlash between theta_m and N theta_l in the pid loop (module docstring)."""
    p = sc.plant
    b = p.backlash

    def G(w):
        s = 1j * np.asarray(w, dtype=float)
        Ky, Km = loop.gains(w)
        return Ky / (p.J * s * s + p.B * s + Km)

    def N(A):
        return backlash_df(A, b)

    def amplitudes(w, A):
        return {"theta_m": float(A), "theta_l": float(abs(N(A)) * A / p.gear_ratio)}

    wg = _w_grid(loop.h)
    ag = b * (1.0 + np.logspace(-9, 3, 1500))
    cr = solve_balance(G, N, wg, ag, b, "theta_m [rad]")
    return Balance("backlash (Tustin)", G, N, b, ag, wg, cr, "theta_m [rad]", amplitudes)


def coulomb_balances(sc, loop) -> list:
    """Coulomb friction of the motor and of the load, each alone, in the rigid-contact pid loop (module docstring)."""
    p = sc.plant
    n = p.gear_ratio
    out = []

    def Gf(w):
        s = 1j * np.asarray(w, dtype=float)
        Ky, Km = loop.gains(w)
        return s / (p.J * s * s + p.B * s + Km + Ky)

    for side, level, fac, unit in (("motor", p.motor_coulomb, 1.0, "omega_m"), ("load", p.load_coulomb, 1.0 / n**2, "omega_l")):
        if not level > 0:
            continue

        def G(w, fac=fac):
            return fac * Gf(w)

        def N(V, level=level):
            return coulomb_df(V, level)

        def amplitudes(w, V, side=side):
            vm = V if side == "motor" else V * n
            return {"theta_m": float(vm / w), "theta_l": float(vm / w / n)}

        wg = _w_grid(loop.h)
        vg = np.logspace(-8, 3, 1500)
        cr = solve_balance(G, N, wg, vg, 0.0, f"{unit} [rad/s]")
        out.append(Balance(f"Coulomb ({side})", G, N, 0.0, vg, wg, cr, f"{unit} [rad/s]", amplitudes))
    return out


def classical_balances(sc, loop) -> list:
    """The scenario's classical formulations: its gear's (dead zone or Tustin) and its friction's."""
    gear = dead_zone_balance(sc, loop) if sc.plant.contact == "elastic" else backlash_balance(sc, loop)
    return [gear, *coulomb_balances(sc, loop)]
