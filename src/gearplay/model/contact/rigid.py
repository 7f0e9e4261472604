"""The ``rigid`` contact model: the teeth cannot pull; contact on flank sigma lasts while the gear torque
presses it (sigma T_g >= 0). The mode table is :mod:`gearplay.model.contact.pair` with ``paper = False``."""

from __future__ import annotations

from gearplay._jit import _bool, njit
from gearplay.model.contact.pair import (  # noqa: F401 (the table: shared with the other rigid-teeth model)
    N_LM,
    accelerations,
    bound_consts,
    event_g,
    forcing,
    linear_mode,
    located_g,
    mode_matrix,
    project,
)
from gearplay.model.contact.pair import active_events as _active_events
from gearplay.model.contact.pair import initial as _initial
from gearplay.model.contact.pair import no_event as _no_event
from gearplay.model.contact.pair import reset as _reset
from gearplay.model.contact.pair import sample_start as _sample_start


@njit
def active_events(P, mode, dm, dl, aux, kinds, sigmas):
    return _active_events(P, mode, dm, dl, aux, kinds, sigmas, _bool(False))


@njit
def reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    return _reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, _bool(False), EV, n_ev)


@njit
def initial(P, D, t, x, u):
    return _initial(P, D, t, x, u, _bool(False))


@njit
def sample_start(P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    return _sample_start(P, D, t, x, u, mode, dm, dl, aux, _bool(False), EV, n_ev)


@njit
def no_event(K, mode, dm, dl, aux, tau, x, u, TL):
    return _no_event(K, mode, dm, dl, aux, tau, x, u, TL, _bool(False))
