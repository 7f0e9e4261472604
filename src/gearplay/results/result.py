"""Simulation results: time series at the output rate plus the event list."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from gearplay.layout import (
    EV_NAMES,
    FAIL_T,
    FAIL_X,
    OUT_NAMES,
    OUT_THM,
    STATUS_EVENT_BUDGET,
    STATUS_STEP_BUDGET,
    X_SIZE,
)
from gearplay.model.config import Scenario

COLUMNS = OUT_NAMES  # the output columns (gearplay.layout: OUT_*)
UNITS = {
    "t": "s",
    "theta_m": "rad",
    "omega_m": "rad/s",
    "theta_l": "rad",
    "omega_l": "rad/s",
    "torque": "N m (sampled control: the torque applied over the interval that ends at this row's time)",
    "plant_mode": "0 backlash, +1/-1 contact on +beta/-beta flank",
    "controller_mode": "0 contact-mode law, 1 backlash-mode law",
    "sliding": "rad/s (active sliding variable)",
    "x1d": "rad",
    "x3d": "rad",
    "T_L": "N m",
    "torque_zoh": "N m (the command applied from this row's time on: the zero-order-hold reading)",
}
EVENT_COLUMNS = EV_NAMES  # the event columns (gearplay.layout: EV_*)


class SimulationError(RuntimeError):
    """A run that could not finish (event budget, non-finite state)."""

    @classmethod
    def from_status(cls, status: int, fail, max_events: int) -> "SimulationError":
        t = fail[FAIL_T]
        x = ", ".join(f"{v:.6g}" for v in fail[FAIL_X:FAIL_X + X_SIZE])
        if status == STATUS_EVENT_BUDGET:
            why = f"event budget of {max_events} exceeded"
        elif status == STATUS_STEP_BUDGET:
            why = "step budget exceeded (step size collapsed)"
        else:
            why = "state became non-finite"
        return cls(f"simulation stopped at t = {t:.9g} s: {why}; state (theta_m, omega_m, theta_l, omega_l) = ({x})")


@dataclass(frozen=True)
class Result:
    """Output of :func:`gearplay.simulate`.

    Attributes are arrays of equal length sampled at the output rate (see
    ``COLUMNS`` and ``UNITS``); ``events`` is a structured array with fields
    ``time, type, side, relative_velocity, energy_lost, bounced``, one row
    per impact or mode change (type names in :data:`gearplay.model.plant.EVENT_NAMES`).
    """

    scenario: Scenario
    data: np.ndarray  # (n, 12)
    events_raw: np.ndarray = field(repr=False)  # (m, 6)

    @classmethod
    def from_arrays(cls, scenario: Scenario, out: np.ndarray, ev: np.ndarray) -> "Result":
        return cls(scenario, np.ascontiguousarray(out), np.ascontiguousarray(ev))

    def __getattr__(self, name):
        if name in COLUMNS:
            return self.data[:, COLUMNS.index(name)]
        raise AttributeError(name)

    @property
    def x(self) -> np.ndarray:
        """States (n, 4): theta_m, omega_m, theta_l, omega_l."""
        return self.data[:, OUT_THM:OUT_THM + X_SIZE]

    @property
    def gap(self) -> np.ndarray:
        """delta = theta_m - N theta_l [rad]."""
        return self.theta_m - self.scenario.plant.gear_ratio * self.theta_l

    @property
    def events(self) -> list[dict]:
        from gearplay.layout import EV_BOUNCED, EV_ELOSS, EV_SIDE, EV_T, EV_TYPE, EV_VREL, EVENT_NAMES

        return [
            {
                "time": float(r[EV_T]),
                "type": EVENT_NAMES[int(r[EV_TYPE])],
                "side": int(r[EV_SIDE]),
                "relative_velocity": float(r[EV_VREL]),
                "energy_lost": float(r[EV_ELOSS]),
                "bounced": bool(r[EV_BOUNCED]),
            }
            for r in self.events_raw
        ]

    def event_times(self, kind: str | None = None) -> np.ndarray:
        """Times [s] of the events of type ``kind`` (impact, contact, separation, flank-change); None: all."""
        from gearplay.layout import EV_T, EV_TYPE, EVENT_NAMES

        if kind is None:
            return self.events_raw[:, EV_T]
        code = [k for k, v in EVENT_NAMES.items() if v == kind][0]
        return self.events_raw[self.events_raw[:, EV_TYPE] == code, EV_T]

    # -- export ---------------------------------------------------------------
    def to_csv(self, path) -> None:
        _atomic_savetxt(path, self.data, ",".join(COLUMNS))

    def events_to_csv(self, path) -> None:
        import csv
        import io

        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(EVENT_COLUMNS)
        for e in self.events:
            w.writerow([repr(e["time"]), e["type"], e["side"], repr(e["relative_velocity"]), repr(e["energy_lost"]), int(e["bounced"])])
        _atomic_write_text(path, buf.getvalue())

    def to_npz(self, path) -> None:
        tmp = str(path) + ".tmp.npz"
        np.savez_compressed(tmp, data=self.data, events=self.events_raw, columns=np.array(COLUMNS))
        os.replace(tmp, path)

    def to_dataframe(self):
        """A pandas DataFrame of the time series (pandas is optional)."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe needs pandas: pip install pandas") from exc
        return pd.DataFrame(self.data, columns=list(COLUMNS))

    def plot(self, path=None, title: str | None = None):
        """Summary figure (load tracking, gap, torque, modes); saved if ``path``."""
        from gearplay.results.plot import summary_figure

        return summary_figure(self, path=path, title=title)


def _atomic_write_text(path, text: str) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def _atomic_savetxt(path, data, header) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    np.savetxt(tmp, data, delimiter=",", header=header, comments="", fmt="%.10g")
    os.replace(tmp, path)
