"""The ``paper`` contact model: the mode rule of the paper's section 3.3 -- contact on flank sigma lasts while
sigma omega_m > 0 (theta_m read as its derivative, docs/errata.md); at zero motor speed the wall holds
if the free motion would push through it. The mode table is :mod:`gearplay.model.contact.pair` with
``paper = True``."""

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
    return _active_events(P, mode, dm, dl, aux, kinds, sigmas, _bool(True))


@njit
def reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    return _reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, _bool(True), EV, n_ev)


@njit
def initial(P, D, t, x, u):
    return _initial(P, D, t, x, u, _bool(True))


@njit
def sample_start(P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    return _sample_start(P, D, t, x, u, mode, dm, dl, aux, _bool(True), EV, n_ev)


@njit
def no_event(K, mode, dm, dl, aux, tau, x, u, TL):
    return _no_event(K, mode, dm, dl, aux, tau, x, u, TL, _bool(True))
