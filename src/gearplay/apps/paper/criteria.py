"""The numeric criteria of the claims table, the paper's quoted numbers, and :class:`Finding`.

Criteria (quoted in the report)
-------------------------------
* tracking (sine): max |theta_l - x3d| for t >= 5 s <= ``TRACK_FRACTION`` x
  amplitude; motor: max |theta_m - x1d| <= ``TRACK_FRACTION`` x N x amplitude
  outside the ``MOTOR_SKIP`` s after each reversal;
* tracking (steps): every level settles into its 2 % band
  (``metrics.step_metrics``); motor error at the end of each level <= 2 %
  of N |step|;
* a value the paper quotes ("takes 0.242 s", "0.086 s") is reproduced
  within +/-``VALUE_TOL`` (relative); a bound ("less than 0.6 s",
  "< 0.042 s", "not exceeding 0.4 N m") as a bound;
* soft landing: relative speed at every re-contact <= ``SOFT_SPEED`` rad/s
  (motor side); the final approach time is the time the gap spends within
  ``APPROACH_FRACTION`` of the traversed gap from the flank before arrival;
* sliding variables "go to zero": |s_cm| <= ``S_TOL`` for at least
  ``S_FRACTION`` of the contact-law time after 5 s, and |s_bm| <= ``S_TOL``
  at the end of every backlash-law episode;
* chattering suppressed: torque total variation with atan <=
  ``CHATTER_RATIO`` x that with sign, both sampled at 10 kHz (the sign law
  has no classical solution in continuous time); not measurable when s
  spends less than ``LAYER_MIN`` of the samples in |gamma s| < ``LAYER``
  (there atan and sign give the same torque);
* robustness: the test's tracking criterion at all 16 corners, the
  controller's model kept at Table 2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["REPRODUCED", "NOT_REPRODUCED", "NOT_MEASURABLE", "VERDICTS", "Finding"]

TRACK_FRACTION = 0.05
MOTOR_SKIP = 1.0  # [s] left out after each reversal for the motor-tracking check
STEP_BAND = 0.02
VALUE_TOL = 0.10
SOFT_SPEED = 0.01  # [rad/s]
APPROACH_FRACTION = 0.01
REFOLLOW_LIMIT = 0.6  # [s]
TORQUE_LIMIT = 0.4  # [N m]
S_TOL = 0.05  # [rad/s]
S_FRACTION = 0.9
MODE_MISMATCH = 0.01
CHATTER_RATIO = 0.5
LAYER = 10.0  # |gamma s| below which atan(gamma s) 2/pi differs from sign(s) by > 6 %
LAYER_MIN = 0.01  # share of the samples inside the layer below which the atan/sign comparison is not measurable
PRE = 0.05  # [s] before a reversal: the flank the plant is on
WINDOW = 5.0  # [s] after a reversal: re-contact and re-follow are looked for up to here
TRANSIENT = 5.0  # [s] = gearplay.results.measures.TRANSIENT

# the paper's numbers
T1_RECONTACT = 0.242  # [s] section 5.1 (E17)
T1_APPROACH = 0.002  # [s]
T2_FIRST_GAP = 0.042  # [s] section 5.3 ("less than")
T2_GAP = 0.086  # [s]

REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE = "reproduced", "not reproduced", "not measurable"
VERDICTS = (REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE)


@dataclass(frozen=True)
class Finding:
    """One claim measured on one run.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    measured : str
        What was measured, in words and numbers (the report's "measured" cell).
    value : float or None
        The number the verdict rests on (units per claim), if there is one.
    detail : dict
        The measurement's intermediate quantities (used by the explanations).
    """

    verdict: str
    measured: str
    value: float | None = None
    detail: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")
