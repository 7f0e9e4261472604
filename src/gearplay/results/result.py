"""Simulation results: time series at the output rate plus the event list (:class:`Result`, :class:`SimulationError`)."""

from __future__ import annotations

import io
from dataclasses import dataclass, field

import numpy as np

from gearplay.layout import (
    EV_NAMES,
    FAIL_T,
    FAIL_X,
    OUT_NAMES,
    OUT_THM,
    SENSE_NAMES,
    RESETS_PER_SAMPLE,
    STATUS_ESTIMATE,
    STATUS_EVENT_BUDGET,
    STATUS_STALLED,
    STATUS_STEP_BUDGET,
    X_SIZE,
)
from gearplay.model.config import Scenario
from gearplay.textio import atomic_savetxt, atomic_write_bytes, atomic_write_text, csv_text

#: Names of the columns of :attr:`Result.data` and of ``trajectory.csv``, in order (units in :data:`UNITS`;
#: the slots are gearplay.layout's OUT_*).
COLUMNS = OUT_NAMES
#: Unit (or meaning, for the mode columns) of each name of :data:`COLUMNS` and :data:`SENSING_COLUMNS`.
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
#: Optional measured and estimated signals of a run with sensors (:attr:`Result.sensing`), in the order of
#: their extra columns in ``trajectory.csv`` (after :data:`COLUMNS`); units in :data:`UNITS`, docs/metrics.md.
SENSING_COLUMNS = SENSE_NAMES
UNITS.update({
    "theta_m_meas": "rad (motor encoder reading the controller used at this row's sample: quantised, noisy, delayed)",
    "theta_l_meas": "rad (load encoder reading as theta_m_meas; NaN without a load encoder)",
    "theta_m_est": "rad (the controller's estimate)",
    "omega_m_est": "rad/s (the controller's estimate)",
    "theta_l_est": "rad (the controller's estimate)",
    "omega_l_est": "rad/s (the controller's estimate)",
    "mode_est": "the estimator's contact flank +1/-1, 0 in the gap; NaN if the estimator has no mode",
    "motor_torque": "N m (the actual motor torque after the actuator at this row's time)",
})
#: Columns of ``events.csv`` (:meth:`Result.events_to_csv`), the keys of :attr:`Result.events` (gearplay.layout: EV_*).
EVENT_COLUMNS = EV_NAMES


class SimulationError(RuntimeError):
    """A simulation that could not finish.

    Raised by :func:`gearplay.simulate` (and reported per run by
    :func:`gearplay.simulate_batch` as a ``RunError`` of kind
    ``"SimulationError"``). The message names the time and the state at which
    the run stopped and why: the event budget ``simulation.max_events`` was
    exceeded (e.g. a controller chattering between the flanks), the step
    size of the continuous engine collapsed, or the state became non-finite
    (NaN or infinity). A scenario that is invalid before the run starts is a
    ``ValueError`` (``ScenarioError``), not this.
    """

    @classmethod
    def from_status(cls, status: int, fail, max_events: int) -> "SimulationError":
        """The error for an engine's status code.

        Parameters
        ----------
        status : int
            ``STATUS_EVENT_BUDGET``, ``STATUS_STEP_BUDGET``; anything else: non-finite
            state (:mod:`gearplay.layout`).
        fail : sequence of FAIL_SIZE floats
            (t [s], theta_m [rad], omega_m [rad/s], theta_l [rad],
            omega_l [rad/s]) where the run stopped.
        max_events : int
            The event budget, named in the message.

        Returns
        -------
        SimulationError
        """
        t = fail[FAIL_T]
        x = ", ".join(f"{v:.6g}" for v in fail[FAIL_X:FAIL_X + X_SIZE])
        if status == STATUS_EVENT_BUDGET:
            why = f"event budget of {max_events} exceeded"
        elif status == STATUS_STEP_BUDGET:
            why = "step budget exceeded (step size collapsed)"
        elif status == STATUS_ESTIMATE:
            why = ("the controller's estimate became non-finite (its estimator cannot follow this drive: "
                   "controller.kind, [sensors]); the plant's state is finite")
        elif status == STATUS_STALLED:
            why = (f"the mode rules made no progress (more than {RESETS_PER_SAMPLE} resets within one control "
                   "sample: a Zeno cycle)")
        else:
            why = "state became non-finite"
        return cls(f"simulation stopped at t = {t:.9g} s: {why}; state (theta_m, omega_m, theta_l, omega_l) = ({x})")


@dataclass(frozen=True)
class Result:
    """Output of :func:`gearplay.simulate`: the time series at the output rate and the event list.

    Every name of :data:`COLUMNS` is an attribute: a 1-D array over the
    output samples (``t`` uniformly spaced at ``simulation.output_rate``),
    in the units of :data:`UNITS`::

        t [s], theta_m [rad], omega_m [rad/s], theta_l [rad], omega_l [rad/s],
        torque = T_m [N m] (applied, after saturation), plant_mode
        (0 backlash, +1/-1 contact on the +beta/-beta flank), controller_mode
        (0 contact-mode law, 1 backlash-mode law), sliding [rad/s] (the active
        sliding variable), x1d [rad] (motor reference), x3d [rad] (load
        reference), T_L [N m] (load torque).

    Attributes
    ----------
    scenario : Scenario
        The scenario that was simulated.
    data : numpy.ndarray, shape (n, 13)
        The samples, one column per name of :data:`COLUMNS` in that order.
    events_raw : numpy.ndarray, shape (m, 6)
        One row per event: time [s], type code (names in
        :data:`gearplay.layout.EVENT_NAMES`), side (+1/-1 flank, 0),
        relative velocity v = omega_m - N omega_l [rad/s, motor side] just
        before it, kinetic energy lost [J], bounced (0/1).
    x : numpy.ndarray, shape (n, 4)
        The states theta_m, omega_m, theta_l, omega_l.
    gap : numpy.ndarray, shape (n,)
        delta = theta_m - N theta_l [rad, motor side]; |delta| < beta in the
        play, delta = +/-beta on a flank (contact: omega_l = omega_m / N,
        paper eq. 3).
    events : list of dict
        ``events_raw`` with names (see :attr:`events`).
    sensing : dict of str to numpy.ndarray, or None
        The measured and estimated signals of a run with sensors (None
        without): names from :data:`SENSING_COLUMNS` (a run records the ones
        it has), each a float array of shape (n,), one value per row;
        units in :data:`UNITS`. Every present name is an attribute too
        (``result.theta_l_est``).
    signals : dict of str to numpy.ndarray, or None
        The controller's own logged signals (its spec's ``signals``, e.g. an
        observer's estimate), one value per row: the values of the law call of
        the sample the row falls in (continuous time: at the row); None for a
        kind that logs none. Every name is an attribute too.
    engine : str
        What ran: ``"driver"`` (the compiled sampled-data driver), ``"dopri5"`` (the compiled
        continuous-time stepper), ``"scipy"`` / ``"scipy-realistic"`` (the reference engines).
    stats : dict
        What it did: ``wall_s`` and, for the compiled engines, the counters of
        :data:`gearplay.layout.ST_NAMES` (samples, fast_samples -- taken in one step of the cached
        Phi(h) --, steps, rejected_steps, events located, bisections, rhs_evaluations).

    Notes
    -----
    Frozen (the fields cannot be rebound), but the arrays themselves are
    ordinary writable numpy arrays: do not modify them in place if the
    result is shared.
    """

    scenario: Scenario
    data: np.ndarray  # (n, 13)
    events_raw: np.ndarray = field(repr=False)  # (m, 6)
    sensing: dict | None = field(default=None, repr=False)  # name -> (n,)
    engine: str = ""
    stats: dict = field(default_factory=dict, repr=False, compare=False)
    signals: dict | None = field(default=None, repr=False)  # name -> (n,)

    def __post_init__(self):
        self._check_signals()
        if self.sensing is None:
            return
        if not isinstance(self.sensing, dict):
            raise TypeError(f"Result.sensing: expected a dict of arrays or None, got {type(self.sensing).__name__}")
        n = self.data.shape[0]
        clean = {}
        for name, v in self.sensing.items():
            if name not in SENSING_COLUMNS:
                raise ValueError(f"Result.sensing: unknown column {name!r} (known: {', '.join(SENSING_COLUMNS)})")
            a = np.ascontiguousarray(v, dtype=float)
            if a.shape != (n,):
                raise ValueError(f"Result.sensing[{name!r}]: expected shape ({n},), one value per row, got {a.shape}")
            clean[name] = a
        # in SENSING_COLUMNS order, so files and frames list them the same way whatever the engine's order
        object.__setattr__(self, "sensing", {k: clean[k] for k in SENSING_COLUMNS if k in clean} or None)

    def _check_signals(self) -> None:
        if self.signals is None:
            return
        if not isinstance(self.signals, dict):
            raise TypeError(f"Result.signals: expected a dict of arrays or None, got {type(self.signals).__name__}")
        n = self.data.shape[0]
        clean = {}
        for name, v in self.signals.items():
            if not str(name).isidentifier() or name in COLUMNS or name in SENSING_COLUMNS:
                raise ValueError(f"Result.signals: {name!r} must be an identifier that is not a column name")
            a = np.ascontiguousarray(v, dtype=float)
            if a.shape != (n,):
                raise ValueError(f"Result.signals[{name!r}]: expected shape ({n},), one value per row, got {a.shape}")
            clean[name] = a
        object.__setattr__(self, "signals", clean or None)

    @classmethod
    def from_arrays(cls, scenario: Scenario, out: np.ndarray, ev: np.ndarray, sensing: dict | None = None,
                    engine: str = "", stats: dict | None = None, signals: dict | None = None) -> "Result":
        """A Result of an engine's output rows ``out`` (n, 13), events ``ev`` (m, 6) (made C-contiguous),
        optional sensing columns (``{name: (n,) array}``, names from :data:`SENSING_COLUMNS`), the
        engine's name, its statistics and the controller's own signals."""
        return cls(scenario, np.ascontiguousarray(out), np.ascontiguousarray(ev), sensing, engine, dict(stats or {}),
                   signals)

    def __getattr__(self, name):
        if name in COLUMNS:
            return self.data[:, COLUMNS.index(name)]
        signals = self.__dict__.get("signals")
        if signals and name in signals:
            return signals[name]
        if name in SENSING_COLUMNS:
            sensing = self.__dict__.get("sensing")
            if sensing and name in sensing:
                return sensing[name]
            raise AttributeError(f"{name}: this result has no such sensing column (recorded: "
                                 f"{', '.join(sensing) if sensing else 'none'})")
        raise AttributeError(name)

    @property
    def sensing_columns(self) -> tuple:
        """Names of the sensing columns this result carries, in :data:`SENSING_COLUMNS` order (() without)."""
        return tuple(self.sensing) if self.sensing else ()

    def _table(self) -> tuple[np.ndarray, tuple]:
        """(rows, names): :attr:`data` followed by the sensing columns and the controller's signals, if any (the
        data itself without)."""
        extra = {**(self.sensing or {}), **(self.signals or {})}
        if not extra:
            return self.data, COLUMNS
        return np.column_stack([self.data, *extra.values()]), COLUMNS + tuple(extra)

    @property
    def x(self) -> np.ndarray:
        """States (n, 4): theta_m [rad], omega_m [rad/s], theta_l [rad], omega_l [rad/s]."""
        return self.data[:, OUT_THM:OUT_THM + X_SIZE]

    @property
    def gap(self) -> np.ndarray:
        """delta = theta_m - N theta_l [rad, motor side]; the play is |delta| < beta."""
        return self.theta_m - self.scenario.plant.gear_ratio * self.theta_l

    @property
    def events(self) -> list[dict]:
        """The event list with names, in time order.

        Returns
        -------
        list of dict
            One dict per event with ``time`` [s] (located by the engine to
            ~1e-13 s), ``type`` (``"impact"``, ``"contact"``, ``"separation"``,
            ``"flank-change"``, ...: :data:`gearplay.layout.EVENT_NAMES`),
            ``side`` (+1/-1 the flank, 0 none), ``relative_velocity``
            v = omega_m - N omega_l [rad/s, motor side] just before the event,
            ``energy_lost`` [J] (1/2 mu (1 - e^2) v^2 for an impact, mu the
            reduced inertia, e the restitution; 0 otherwise) and ``bounced``
            (bool: the impact left the teeth apart).
        """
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
        """Write the time series as CSV, atomically.

        Parameters
        ----------
        path : str or os.PathLike
            The file; replaced as a whole (temporary sibling +
            :func:`os.replace`), never left half-written.

        Notes
        -----
        First line the column names (:data:`COLUMNS`, then the sensing
        columns the result carries, in :data:`SENSING_COLUMNS` order, then the
        controller's :attr:`signals`; none without sensors or signals, so such a
        file is unchanged), then one line per
        output sample, ``%.10g`` per value (10 significant digits; a missing
        value, e.g. ``theta_l_meas`` without a load encoder, is ``nan``).
        """
        rows, names = self._table()
        atomic_savetxt(path, rows, ",".join(names))

    def events_to_csv(self, path) -> None:
        """Write :attr:`events` as CSV (columns :data:`EVENT_COLUMNS`, floats in full precision), atomically."""
        rows = ([e["time"], e["type"], e["side"], e["relative_velocity"], e["energy_lost"], e["bounced"]]
                for e in self.events)
        atomic_write_text(path, csv_text(EVENT_COLUMNS, rows))

    def to_npz(self, path) -> None:
        """Write the result as a compressed numpy archive, atomically.

        Parameters
        ----------
        path : str or os.PathLike
            The file (``.npz`` by convention; the name is used as given).

        Notes
        -----
        Arrays ``data`` (n, 13), ``events`` (m, 6) and ``columns`` (the
        names of the data columns), and with sensing columns also
        ``sensing`` (n, k) and ``sensing_columns`` (their k names), with signals
        ``signals`` and ``signal_columns``; read back
        with :func:`numpy.load`. The archive is built in memory and written
        with :func:`gearplay.textio.atomic_write_bytes`.
        """
        buf = io.BytesIO()
        extra = {}
        if self.sensing:
            extra = {"sensing": np.column_stack(list(self.sensing.values())),
                     "sensing_columns": np.array(self.sensing_columns)}
        if self.signals:
            extra.update(signals=np.column_stack(list(self.signals.values())),
                         signal_columns=np.array(tuple(self.signals)))
        np.savez_compressed(buf, data=self.data, events=self.events_raw, columns=np.array(COLUMNS), **extra)
        atomic_write_bytes(path, buf.getvalue())

    def to_dataframe(self):
        """The time series as a pandas DataFrame (pandas is optional).

        Returns
        -------
        pandas.DataFrame
            One column per name of :data:`COLUMNS` (then the sensing
            columns the result carries), one row per output sample.

        Raises
        ------
        ImportError
            If pandas is not installed.
        """
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe needs pandas: pip install pandas") from exc
        rows, names = self._table()
        return pd.DataFrame(rows, columns=list(names))

    def plot(self, path=None, title: str | None = None, *, estimates: bool = False, window=None):
        """The summary figure (load tracking, gap, motor torque, modes), or estimate vs truth.

        Parameters
        ----------
        path : str or os.PathLike, optional
            Save as PNG there (atomically); nothing is written without it.
        title : str, optional
            Figure title; default the scenario's name.
        estimates : bool, optional
            Draw the measured and estimated signals against the true ones
            instead (:func:`gearplay.results.plot.estimate_figure`; needs
            :attr:`sensing`, ValueError without).
        window : (t0, t1), optional
            With ``estimates``: only the rows t0 <= t <= t1 [s] (e.g. a
            reversal zoom).

        Returns
        -------
        matplotlib.figure.Figure
            Rendered by the Agg canvas (no display needed); see
            :func:`gearplay.results.plot.summary_figure`.
        """
        from gearplay.results.plot import estimate_figure, summary_figure

        if estimates:
            return estimate_figure(self, path=path, window=window, title=title)
        if window is not None:
            raise ValueError("Result.plot: window is for estimates=True (the summary figure shows the whole run)")
        return summary_figure(self, path=path, title=title)
