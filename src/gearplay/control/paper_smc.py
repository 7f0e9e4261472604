"""The paper's hybrid sliding-mode controller (section 4), as compiled kernels.

Contact mode (eqs 18-23)::

    e_cm = x1 - x1d,  s_cm = de_cm + lambda_cm e_cm                (18, 19)
    u_cn = -a_cn x2 + xddot_1d - lambda_cm de_cm                     (22)
    u_cs = -k_c phi(s_cm)                                            (23)
    u_c  = (u_cn + u_cs) / b_cn                                      (21)

Backlash mode (eqs 30-34)::

    e_bm = x1 - N x3 - beta sgn,  de_bm = x2 - N x4                  (31)
    s_bm = de_bm + lambda_bm e_bm                                    (30)
    u_Bn = -a_1n x2 + N a_2n x4 - lambda_bm de_bm   (corrected)      (33)
    u_Bn = -a_1n x2 + N a_2n x4 - lambda_bm e_bm    (literal)        (33)
    u_Bs = -k_b phi(s_bm)                                            (34)
    u_B  = (u_Bn + u_Bs) / b_bn                                      (32)

Gains (eqs 27, 38; section 5 prints them for Table 2/4)::

    k_c = |Da_c| |x2| + d_c                                  ("paper")
    k_b = |Da_1| |x2| + N (|Da_2| |x4| + d_b)                ("paper")

"rigorous" adds the Delta b u term that the paper leaves out: with
rho = |Db|/b_n < 1, |Db u| <= rho (|u_n| + k), so

    k = (paper bound + rho |u_n|) / (1 - rho).

phi is the smoothing of eq 39: (2/pi) atan(gamma s) (default), sign(s),
sat(s/boundary_layer) or tanh(gamma s).

Supervisor (section 3.3): the contact-mode law runs when the measured gap
delta = x1 - N x3 sits on a flank and the motor moves towards it::

    corrected:  (delta = +beta and x2 > 0) or (delta = -beta and x2 < 0)
    literal:    (delta = +beta and x1 > 0) or (delta = -beta and x2 < 0)

("on a flank" = within ``gap_tolerance``). Otherwise the backlash-mode law.
"""

from __future__ import annotations

import math

from dataclasses import dataclass

from gearplay._jit import njit
from gearplay.model.reference import motor_reference

# C: the header (K_N, K_BETA), the shared nominal block (K_JM ... the bounds, K_GAPTOL; control.packing.pack_nominal)
# and this kind's own block; the layouts: gearplay.layout
from gearplay.layout import (
    BM,
    CL,
    CM,
    K_BETA,
    K_BLD,
    K_BM,
    K_DA1,
    K_DA2,
    K_DAC,
    K_DB,
    K_DBB,
    K_DBC,
    K_DC,
    K_GAPTOL,
    K_JL,
    K_JM,
    K_N,
    LOG_S,
    LOG_X1D,
)

(PS_SMOOTH,  # smoothing of the sign function (eq 39: SMOOTH_*)
 PS_GAMMA,  # slope of the atan / tanh smoothing [s/rad]
 PS_BL,  # sat boundary layer [rad/s]
 PS_LCM,  # lambda_cm [1/s]
 PS_LBM,  # lambda_bm [1/s]
 PS_READING,  # 1 literal, 0 corrected (docs/errata.md)
 PS_GAINS,  # 1 rigorous, 0 paper
 PS_ACN, PS_JN, PS_A1N, PS_A2N, PS_JMN,  # nominal coefficients a_cn, 1/b_cn, a_1n, a_2n, 1/b_bn (sign per reading)
 ) = CL.block("paper-smc", "smoothing gamma boundary_layer lambda_cm lambda_bm reading gains a_cn J_n a_1n a_2n J_mn",
              uses=("nominal",))

SMOOTH_ATAN, SMOOTH_SIGN, SMOOTH_SAT, SMOOTH_TANH = 0, 1, 2, 3


@njit
def smooth_sign(kind, s, gamma, width):
    """phi(s): the smoothed sign function of eq 39 and its alternatives."""
    if kind == SMOOTH_ATAN:
        return 2.0 / math.pi * math.atan(gamma * s)
    if kind == SMOOTH_TANH:
        return math.tanh(gamma * s)
    if kind == SMOOTH_SAT:
        v = s / width
        if v > 1.0:
            return 1.0
        if v < -1.0:
            return -1.0
        return v
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


SMOOTH_CODE = {"atan": SMOOTH_ATAN, "sign": SMOOTH_SIGN, "sat": SMOOTH_SAT, "tanh": SMOOTH_TANH}


@dataclass(frozen=True)
class PaperSMCSettings:
    """paper-smc's settings: the top-level [controller] keys only it reads (section 4, Table 3)."""

    smoothing: str  # eq 39: atan | sign | sat | tanh
    gamma: float  # slope of atan / tanh [s/rad]
    boundary_layer: float  # width of sat [rad/s]
    lambda_cm: float  # [1/s]
    lambda_bm: float  # [1/s]
    reading: str  # literal | corrected (docs/errata.md)
    gains: str  # paper | rigorous

    @classmethod
    def of(cls, sc) -> "PaperSMCSettings":
        c = sc.controller
        return cls(c.smoothing, c.gamma, c.boundary_layer, c.lambda_cm, c.lambda_bm, c.reading, c.gains)


def nominal_coefficients(C):
    """(a_cn, b_cn, a_1n, a_2n, b_bn) of the nominal model, sign per reading (plain Python).

    :func:`pack` stores them (with 1/b_cn and 1/b_bn) in the kind's block for the kernels.
    """
    Jm = C[K_JM]
    Jl = C[K_JL]
    N = C[K_N]
    J = Jm + Jl / (N * N)
    B = C[K_BM] + C[K_BLD] / (N * N)
    sgn = 1.0 if C[PS_READING] == 1.0 else -1.0  # literal: Table 4's positive values
    return sgn * B / J, 1.0 / J, sgn * C[K_BM] / Jm, sgn * C[K_BLD] / Jl, 1.0 / Jm


def store_nominal(C):
    """Fill the derived coefficients ``C[PS_ACN] ... C[PS_JMN]`` from the nominal plant in C."""
    a_cn, _, a_1n, a_2n, _ = nominal_coefficients(C)
    C[PS_ACN] = a_cn
    C[PS_JN] = C[K_JM] + C[K_JL] / (C[K_N] * C[K_N])
    C[PS_A1N] = a_1n
    C[PS_A2N] = a_2n
    C[PS_JMN] = C[K_JM]


@njit
def paper_supervise(C, t, x):
    """CM or BM from the measured state (section 3.3)."""
    N = C[K_N]
    beta = C[K_BETA]
    tol = C[K_GAPTOL]
    delta = x[0] - N * x[2]
    on_pos = abs(delta - beta) <= tol
    on_neg = abs(delta + beta) <= tol
    if C[PS_READING] == 1.0:
        if (on_pos and x[0] > 0.0) or (on_neg and x[1] < 0.0):
            return CM
        return BM
    if (on_pos and x[1] > 0.0) or (on_neg and x[1] < 0.0):
        return CM
    return BM


@njit
def paper_gain_c(C, x2, u_n):
    k = C[K_DAC] * abs(x2) + C[K_DC]
    if C[PS_GAINS] == 1.0:
        rho = C[K_DBC] * C[PS_JN]
        k = (k + rho * abs(u_n)) / (1.0 - rho)
    return k


@njit
def paper_gain_b(C, x2, x4, u_n):
    k = C[K_DA1] * abs(x2) + C[K_N] * (C[K_DA2] * abs(x4) + C[K_DB])
    if C[PS_GAINS] == 1.0:
        rho = C[K_DBB] * C[PS_JMN]
        k = (k + rho * abs(u_n)) / (1.0 - rho)
    return k


@njit
def paper_law(C, t, x, cmode, R, RT, RV):
    """Torque of the paper's SMC in mode ``cmode``; returns (u [N m], s, x1d, x3d)."""
    N = C[K_N]
    beta = C[K_BETA]
    literal = C[PS_READING] == 1.0
    x1d, v1d, a1d, x3d, v3d, side = motor_reference(R, RT, RV, t, N, beta, literal)
    smooth = int(C[PS_SMOOTH])
    gamma = C[PS_GAMMA]
    width = C[PS_BL]
    if cmode == CM:
        lam = C[PS_LCM]
        e = x[0] - x1d
        de = x[1] - v1d
        s = de + lam * e
        u_n = -C[PS_ACN] * x[1] + a1d - lam * de
        k = paper_gain_c(C, x[1], u_n)
        u = (u_n - k * smooth_sign(smooth, s, gamma, width)) * C[PS_JN]
        return u, s, x1d, x3d
    lam = C[PS_LBM]
    e = x[0] - N * x[2] - beta * side
    de = x[1] - N * x[3]
    s = de + lam * e
    if literal:
        u_n = -C[PS_A1N] * x[1] + N * C[PS_A2N] * x[3] - lam * e
    else:
        u_n = -C[PS_A1N] * x[1] + N * C[PS_A2N] * x[3] - lam * de
    k = paper_gain_b(C, x[1], x[3], u_n)
    u = (u_n - k * smooth_sign(smooth, s, gamma, width)) * C[PS_JMN]
    return u, s, x1d, x3d


# ----------------------------------------------------------------------------
# the spec's parts (gearplay.control.registry): the common kernel signature
# ----------------------------------------------------------------------------
@njit
def supervise(C, CS, t, y):
    """:func:`paper_supervise` (the paper's supervisor has no discrete state)."""
    return paper_supervise(C, t, y)


@njit
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    """:func:`paper_law` (eqs 21 and 32); logs the sliding variable and x1d."""
    u, s, x1d, _ = paper_law(C, t, y, cmode, R, RT, RV)
    LOG[LOG_S] = s
    LOG[LOG_X1D] = x1d
    return u


@njit
def post_sample(C, CS, t, y, u, cmode):
    """No discrete state."""
    return None


def pack(sc, C, CS) -> None:
    """The settings (:class:`PaperSMCSettings`) and the nominal coefficients into the kind's block.

    ``gains = "rigorous"`` needs |Delta b| / b_n < 1 in both modes (eqs 27, 38 with the Delta b u term).
    """
    from gearplay.control.gains import design_gains
    from gearplay.model.config import resolved_bounds

    st = PaperSMCSettings.of(sc)
    C[PS_SMOOTH] = SMOOTH_CODE[st.smoothing]
    C[PS_GAMMA] = st.gamma
    C[PS_BL] = st.boundary_layer
    C[PS_LCM] = st.lambda_cm
    C[PS_LBM] = st.lambda_bm
    C[PS_READING] = 1.0 if st.reading == "literal" else 0.0
    C[PS_GAINS] = 1.0 if st.gains == "rigorous" else 0.0
    store_nominal(C)
    if st.gains == "rigorous":
        g = design_gains(sc.nominal, resolved_bounds(sc))
        if g.rho_c >= 1 or g.rho_b >= 1:
            raise ValueError("controller.gains: 'rigorous' needs |Delta b|/b_n < 1 in both modes "
                             f"(got {g.rho_c:.3g}, {g.rho_b:.3g})")


def describe(sc) -> list:
    """The design choices in one line (``gearplay compare``)."""
    c = sc.controller
    return [f"lambda_cm = {c.lambda_cm:g}, lambda_bm = {c.lambda_bm:g}, {c.smoothing} smoothing (gamma = {c.gamma:g}), "
            f"gains '{c.gains}', reading '{c.reading}'"]
