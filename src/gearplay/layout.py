"""The one place that names the slots of every packed array and every code of the engines.

The compiled engines exchange flat ``float64`` arrays; this module gives
every slot a name, and no other module indexes these arrays with a literal
number (``tests/test_architecture.py`` checks src and tests):

=========  ==================================================================
array      contents
=========  ==================================================================
``x``      plant state: theta_m [rad], omega_m [rad/s], theta_l [rad], omega_l [rad/s]
``P``      plant parameters (:func:`gearplay.model.plant.pack_plant`)
``D``      load torque T_L(t) = offset + amplitude sin(W t + phase)
``R``      reference (:func:`gearplay.model.reference.pack`); ``RT``/``RV``: level times/values
``C``      controller parameters: the shared header ``K_*`` (every kind), shared blocks
           (``PR_*``: the step-profile generator), then each controller kind's own block,
           declared by its module with :meth:`ArrayLayout.block`
``CS``     controller discrete state, one block per kind (from slot 0)
``OUT``    output rows (columns ``OUT_*``, names :data:`OUT_NAMES` = ``Result.columns``)
``EV``     events (columns ``EV_*``, names :data:`EV_NAMES`); type codes ``EVT_*``
``fail``   the time and state at which a run stopped (``FAIL_T``, ``FAIL_X``)
=========  ==================================================================

Blocks are checked when they are declared: a kind's block may not overlap
the header or a shared block it uses and must fit in the array; two kinds'
blocks may overlap (a C array holds one kind). A slot is a plain ``int``
module constant, so numba compiles ``C[K_LIMIT]`` to a constant offset.

Import-light: no numpy, no numba.
"""

from __future__ import annotations

__all__ = ["ArrayLayout", "LayoutError"]


class LayoutError(ValueError):
    """Two blocks of one array overlap, or a block does not fit."""


class ArrayLayout:
    """Named slots of one packed array.

    Parameters
    ----------
    name : str
        The array's name (``"C"``, ``"P"`` ...), for messages.
    size : int
        Number of slots the array is allocated with.
    """

    def __init__(self, name: str, size: int):
        self.name = name
        self.size = int(size)
        self._header_end = 0
        self._shared: dict[str, tuple[int, int]] = {}
        self._blocks: dict[str, tuple[int, int, tuple]] = {}
        self.names: dict[str, dict[str, int]] = {}

    # -- declaration ----------------------------------------------------------------
    def _claim(self, owner: str, names, start: int) -> tuple:
        names = tuple(names.split()) if isinstance(names, str) else tuple(names)
        end = start + len(names)
        if end > self.size:
            raise LayoutError(f"{self.name}: block {owner!r} needs slots {start}..{end - 1}, the array has {self.size}")
        self.names[owner] = {n: start + i for i, n in enumerate(names)}
        return tuple(range(start, end))

    def header(self, names) -> tuple:
        """Slots every user of the array shares, from slot 0 (declared once)."""
        if self._header_end:
            raise LayoutError(f"{self.name}: header declared twice")
        slots = self._claim("header", names, 0)
        self._header_end = len(slots)
        return slots

    def shared(self, owner: str, names, start: int) -> tuple:
        """A block several kinds use, at a fixed ``start`` after the header."""
        if start < self._header_end:
            raise LayoutError(f"{self.name}: shared block {owner!r} at {start} overlaps the header (0..{self._header_end - 1})")
        for o, (a, b) in self._shared.items():
            if start < b and a < start + len(tuple(names.split() if isinstance(names, str) else names)):
                raise LayoutError(f"{self.name}: shared block {owner!r} overlaps {o!r} ({a}..{b - 1})")
        slots = self._claim(owner, names, start)
        self._shared[owner] = (slots[0], slots[-1] + 1) if slots else (start, start)
        return slots

    def block(self, owner: str, names, uses=()) -> tuple:
        """The own block of ``owner`` (a controller kind): after the header and the shared blocks it uses."""
        if owner in self._blocks:
            raise LayoutError(f"{self.name}: block {owner!r} declared twice")
        start = self._header_end
        for u in uses:
            if u not in self._shared:
                raise LayoutError(f"{self.name}: block {owner!r} uses unknown shared block {u!r}")
            start = max(start, self._shared[u][1])
        slots = self._claim(owner, names, start)
        self._blocks[owner] = (start, start + len(slots), tuple(uses))
        return slots

    def end_of(self, owner: str) -> int:
        """One past the last slot of ``owner``'s block (the kind's share of the array)."""
        return self._blocks[owner][1]


# ----------------------------------------------------------------------------------
# state x
# ----------------------------------------------------------------------------------
X = ArrayLayout("x", 4)
X_THM, X_WM, X_THL, X_WL = X.header("theta_m omega_m theta_l omega_l")
X_SIZE = X.size

# ----------------------------------------------------------------------------------
# P: plant parameters
# ----------------------------------------------------------------------------------
PL = ArrayLayout("P", 17)
(P_JM,  # motor inertia J_m [kg m^2]
 P_JL,  # load inertia J_l [kg m^2]
 P_BM,  # motor damping B_m [N m s/rad]
 P_BL,  # load damping B_l [N m s/rad]
 P_N,  # gear ratio N
 P_BETA,  # half play beta [rad, motor side]
 P_E,  # coefficient of restitution
 P_CONTACT,  # contact model code (CONTACT_*)
 P_VSTICK,  # relative speed below which an impact sticks [rad/s]
 P_KMESH,  # mesh stiffness k [N m/rad, load side] (elastic contact)
 P_CMESH,  # mesh damping c [N m s/rad, load side] (elastic contact)
 P_FCM,  # motor Coulomb friction [N m]
 P_FCL,  # load Coulomb friction [N m]
 P_FSM,  # motor breakaway (static) friction [N m]
 P_FSL,  # load breakaway (static) friction [N m]
 P_VSTR,  # Stribeck velocity [rad/s] (0 = none)
 P_LAG,  # actuator (current-loop) time constant [s] (0 = an instant actuator; [actuator] lag)
 ) = PL.header("JM JL BM BL N BETA E CONTACT VSTICK KMESH CMESH FCM FCL FSM FSL VSTR LAG")
P_SIZE = PL.size
CONTACT_RIGID, CONTACT_PAPER, CONTACT_ELASTIC = 0, 1, 2

# ----------------------------------------------------------------------------------
# D: load torque
# ----------------------------------------------------------------------------------
DL = ArrayLayout("D", 4)
D_OFFSET, D_AMP, D_W, D_PHASE = DL.header("offset amplitude omega phase")  # [N m], [N m], [rad/s], [rad]
D_SIZE = DL.size

# ----------------------------------------------------------------------------------
# R: reference
# ----------------------------------------------------------------------------------
RL = ArrayLayout("R", 11)
(R_KIND,  # reference kind code (model.reference.SINE / STEPS / P2P)
 R_AMP,  # sine amplitude [rad]
 R_W,  # sine angular frequency [rad/s]
 R_PHASE,  # sine phase [rad]
 R_OFFSET,  # sine offset [rad]
 R_TRANSITION,  # point-to-point transition time [s]
 R_NLEVELS,  # number of levels in RT / RV
 R_X3D0,  # load angle before the first level [rad]
 R_TMEMO,  # memo of one sine evaluation: its time (NaN = empty),
 R_SMEMO,  # sin(W t_memo + phase),
 R_CMEMO,  # cos(W t_memo + phase)
 ) = RL.header("kind amplitude omega phase offset transition n_levels x3d_initial t_memo s_memo c_memo")
R_SIZE = RL.size

# ----------------------------------------------------------------------------------
# C: controller parameters (header shared by every kind)
# ----------------------------------------------------------------------------------
CL = ArrayLayout("C", 64)
# the header: what every controller needs
(K_KIND,  # registry code of the controller kind (-1: a spec passed directly)
 K_LIMIT,  # actuator limit |T_m| [N m] (inf = none)
 K_N,  # the nominal gear ratio N
 K_BETA,  # the nominal half play beta [rad, motor side]
 K_H,  # sample period [s] (0 = continuous-time control)
 ) = CL.header("kind limit N beta h")
# the nominal model and the uncertainty bounds (control.packing.pack_nominal; paper-smc, hybrid-smc)
(K_JM, K_JL, K_BM, K_BLD,  # the nominal inertias and dampings
 K_DAC, K_DBC, K_DC, K_DA1, K_DA2, K_DBB, K_DB,  # coefficient bounds (Table 4)
 K_GAPTOL,  # "on the flank" tolerance [rad]
 K_KMESH, K_CMESH,  # the nominal mesh stiffness and damping [N m/rad, N m s/rad, load side]; 0: rigid teeth
 ) = CL.shared("nominal", "Jm Jl Bm Bl da_c db_c d_c da_1 da_2 db_b d_b gap_tolerance k_mesh c_mesh", start=5)
# the step-profile generator (control.profile.shaped_reference), used by hybrid-smc and pid
(PR_AREF,  # profile acceleration [rad/s^2, load side]
 PR_TC,  # coast time [s]
 PR_H,  # sample period [s]
 PR_PROFILE,  # 1: shape step references
 PR_CDAMP,  # B_l / J_l of the nominal load [1/s] (coast phase)
 PR_CFRIC,  # F_c,l / J_l of the nominal load [rad/s^2] (coast phase: its Coulomb friction)
 PR_SUV0,  # start-up catch-up (control.profile.catch_up): the reference's initial speed V [rad/s]; 0: none
 PR_SUX0,  # the reference's initial angle [rad]
 PR_SUA,  # the catch-up's acceleration [rad/s^2, load side, > 0]
 PR_SUD,  # its deceleration [rad/s^2, load side, > 0]
 PR_SUTMAX,  # latest start [s] (the reference is x0 + V t to within 1e-4 rad until then)
 PR_D0,  # start delay of the first level's profile [s]: hybrid-smc's planned crossing to its driving flank (0: none)
 PR_CPUSH,  # the coast's extra deceleration [rad/s^2, load side]: hybrid-smc's push on the braking flank (0: none)
 ) = CL.shared("profile", "a_ref coast_time sample_period profile coast_damping coast_friction "
               "su_v0 su_x0 su_a su_d su_t_max start_delay coast_push", start=19)

# LOG: the record of signals a controller's law writes (``law(..., LOG) -> u``); the engines put the first
# two into the output columns ``sliding`` and ``x1d``, a spec's ``signals`` name the rest (Result.signals)
LOGL = ArrayLayout("LOG", 8)
(LOG_S,  # the active sliding (or error) variable [rad/s]
 LOG_X1D,  # the motor reference [rad]
 ) = LOGL.header("sliding x1d")
LOG_SIZE = LOGL.size
LOG_EXTRA = 2  # the first slot of a spec's own signals
C_SIZE = CL.size

# ----------------------------------------------------------------------------------
# SN: the measurement and actuation chain ([sensors], [actuator]; gearplay.sim.chain)
# ----------------------------------------------------------------------------------
SNL = ArrayLayout("SN", 16)
(SN_ON,  # 1: the controller sees measurements ([sensors] given)
 SN_QM,  # motor encoder quantum 2 pi / counts [rad] (0 = exact angle)
 SN_QL,  # load encoder quantum [rad] (0 = exact angle)
 SN_LOADENC,  # 1: a load encoder exists
 SN_NM,  # motor angle noise standard deviation [rad]
 SN_NL,  # load angle noise standard deviation [rad]
 SN_DELAY,  # measurement delay [samples]
 SN_RATE,  # rate limit of the command per sample [N m] (inf = none)
 SN_LAG,  # the actuator lag [s] as the estimators model it (0 = none)
 SN_H,  # sample period [s]
 ) = SNL.header("on q_m q_l load_encoder noise_m noise_l delay rate lag h")
SN_SIZE = SNL.size

# XH: what an estimator gives the controller's kernels in place of x (a [sensors] run)
XHL = ArrayLayout("XH", 7)
(XH_THM, XH_WM, XH_THL, XH_WL,  # estimated state, as x
 XH_MODE,  # the estimator's contact flank +1 / -1, 0 in the gap (NaN: the estimator has no mode)
 XH_TL,  # load-side lumped disturbance estimate [N m] (T_L + load model errors)
 XH_DM,  # motor-side disturbance estimate [N m] (the torque the free motor needs beyond its model)
 ) = XHL.header("theta_m omega_m theta_l omega_l mode T_L d_m")
XH_SIZE = XHL.size

# ES: an estimator's parameters and state (one block per estimator, from slot 0)
ESL = ArrayLayout("ES", 96)
ES_SIZE = ESL.size

#: Extra output columns of a run with a measurement / actuation chain (Result.sensing; docs/metrics.md)
SENSE_NAMES = ("theta_m_meas", "theta_l_meas", "theta_m_est", "omega_m_est", "theta_l_est", "omega_l_est", "mode_est",
               "motor_torque")
(SO_YM, SO_YL, SO_THM, SO_WM, SO_THL, SO_WL, SO_MODE, SO_TM) = range(len(SENSE_NAMES))
SENSE_COLS = len(SENSE_NAMES)

# CS: controller discrete state, each kind's block from slot 0
CSL = ArrayLayout("CS", 32)
CS_SIZE = CSL.size

# ----------------------------------------------------------------------------------
# OUT: output rows, EV: events, fail: where a run stopped
# ----------------------------------------------------------------------------------
OUT_NAMES = ("t", "theta_m", "omega_m", "theta_l", "omega_l", "torque", "plant_mode", "controller_mode",
             "sliding", "x1d", "x3d", "T_L", "torque_zoh")
# torque: the torque applied over the interval that ends at the row's time (sampled: the command of the
# sample before, held); torque_zoh: the command applied from the row's time on (docs/metrics.md)
(OUT_T, OUT_THM, OUT_WM, OUT_THL, OUT_WL, OUT_TORQUE, OUT_PMODE, OUT_CMODE, OUT_S, OUT_X1D, OUT_X3D, OUT_TL,
 OUT_TZOH) = range(len(OUT_NAMES))
OUT_COLS = len(OUT_NAMES)

EV_NAMES = ("time", "type", "side", "relative_velocity", "energy_lost", "bounced")
EV_T, EV_TYPE, EV_SIDE, EV_VREL, EV_ELOSS, EV_BOUNCED = range(len(EV_NAMES))
EV_COLS = len(EV_NAMES)
# event type codes (column EV_TYPE)
# (elastic mesh: "impact" = engagement, relative speed at first touch, energy_lost 0; stick / slip: a body
# (side +1 motor, -1 load, 2 the coupled pair) comes to rest / breaks away, relative_velocity = its torque)
EVT_IMPACT, EVT_CONTACT, EVT_SEPARATION, EVT_FLIP, EVT_STICK, EVT_SLIP = 1, 2, 3, 4, 5, 6
EVENT_NAMES = {EVT_IMPACT: "impact", EVT_CONTACT: "contact", EVT_SEPARATION: "separation", EVT_FLIP: "flank-change",
               EVT_STICK: "stick", EVT_SLIP: "slip"}

# ----------------------------------------------------------------------------------
# the plant's mode state and its one event vocabulary (gearplay.model.modes, gearplay.model.contact)
# ----------------------------------------------------------------------------------
# A mode state is four ints (mode, dm, dl, aux): mode FREE (in the gap) or +1 / -1 (in contact with, or
# engaged on, that flank); dm, dl the motor's / load's friction direction (+1 / -1 slipping, 0 stuck; a
# rigid pair's direction in both); aux a contact model's own flag (paper rule: 1 = leaves on speed).
# Event functions g (an event is g crossing from <= 0 to > 0), by kind:
(EK_CLOSE,  # the gap closes on flank sigma (rigid / paper: an impact)
 EK_ENGAGE,  # elastic: the mesh engages on flank sigma
 EK_RELEASE,  # elastic: the engaged mesh releases
 EK_RIGID_EXIT,  # a pair's gear torque turns against its flank (teeth cannot pull)
 EK_PAPER_EXIT,  # paper rule: the pair's motor speed turns against its flank (section 3.3)
 EK_STOP_M,  # a slipping motor's speed crosses zero
 EK_STOP_L,  # a slipping load's speed crosses zero
 EK_STOP_PAIR,  # a slipping pair's speed crosses zero
 EK_BREAK_M,  # a stuck motor: |T_app| - F_s crosses zero
 EK_BREAK_L,  # a stuck load
 EK_BREAK_PAIR,  # a stuck pair: no admissible gear torque any more
 ) = range(11)
N_EK = 11
N_ACTIVE = 4  # at most this many event functions are watched at once
# how a linear mode is propagated (gearplay.sim.propagator): two free axes, the slaved pair, coupled (expm)
LK_AXES, LK_PAIR, LK_COUPLED = 0, 1, 2

# ST: what a run did (Result.stats)
ST_NAMES = ("samples", "fast_samples", "steps", "rejected_steps", "events", "bisections", "rhs_evaluations")
(ST_SAMPLES, ST_FAST, ST_STEPS, ST_REJECTED, ST_EVENTS, ST_BISECTIONS, ST_RHS) = range(len(ST_NAMES))
ST_SIZE = len(ST_NAMES)

FAIL_T = 0  # fail[FAIL_T]: time [s]; fail[FAIL_X + i]: state component i
FAIL_X = 1
FAIL_SIZE = 1 + X_SIZE

# status codes returned by the engines
STATUS_OK, STATUS_EVENT_BUDGET, STATUS_NONFINITE, STATUS_STEP_BUDGET, STATUS_STALLED, STATUS_ESTIMATE = 0, 1, 2, 3, 4, 5
#: resets (handled events, recorded or not) within one control sample before a run is stopped as stalled
RESETS_PER_SAMPLE = 1000

# plant modes (OUT_PMODE) and controller modes (OUT_CMODE)
FREE = 0  # backlash; +1 / -1: contact on the +beta / -beta flank
CM, BM = 0, 1  # contact-mode law, backlash-mode law
