"""``analyze(scenario)``: the whole frequency-domain analysis of a drive, and its JSON form.

The pieces (each usable alone, :mod:`gearplay.analysis`):

1. the plant per mode (:mod:`~gearplay.analysis.plant`): named python-control systems and the
   contact mode's resonance table;
2. the measured frequency response (:mod:`~gearplay.analysis.frf`) at an amplitude that keeps the
   teeth in contact and at ten times it (crossing the gap; capped by the torque limit), against the
   linear models;
3. the loop of a linear controller (:mod:`~gearplay.analysis.loop`): margins, bandwidth, Ms;
4. limit cycles (:mod:`~gearplay.analysis.limitcycles`): the describing functions' predictions
   and the simulation check.

The loop part needs a controller with a linear form: ``controller`` (or the scenario's kind when
it has one; a scenario whose kind has none, e.g. hybrid-smc, is analysed with pid, and the result
says so). An explicit kind without a linear form is a ValueError naming ``--controller``;
``controller = "none"`` analyses the plant only.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

#: json format version of analysis.json
FORMAT = 1


def _loop_kind(sc, controller):
    from gearplay.analysis.loop import LINEAR_KINDS, check_linear_kind

    if controller is None:
        if sc.controller.kind in LINEAR_KINDS:
            return sc.controller.kind, None
        why = "is open loop" if sc.controller.kind == "none" else "has no linear form"
        return "pid", (f"the scenario's controller.kind = {sc.controller.kind} {why}: "
                       f"the loop and the limit cycles are those of pid (its default design)")
    if controller == "none":
        return None, "controller none: the plant only (no loop, no limit cycles)"
    try:
        check_linear_kind(controller)
    except ValueError as exc:
        raise ValueError(f"--controller {controller}: {str(exc).split(': ', 1)[1]}") from None
    return controller, None


def with_kind(sc, kind: str):
    """``sc`` with ``controller.kind = kind`` (the same sample rate, limit, nominal model and design keys)."""
    return sc.replace(controller=dataclasses.replace(sc.controller, kind=kind))


def analyze(sc, controller: str | None = None, band=None, harmonics: int = 6, check: bool = True) -> dict:
    """Run every piece of the analysis on ``sc`` (module docstring).

    Parameters
    ----------
    sc : Scenario
        Sampled control (``controller.sample_rate > 0``).
    controller : str, optional
        The loop's controller kind (see the module docstring).
    band : (float, float), optional
        The FRF's band [Hz] (default :func:`gearplay.analysis.frf.default_band`); outside
        (0, sample_rate / 2) is a ValueError naming ``--band``.
    harmonics : int
        The largest number of harmonics of the load-side balance.
    check : bool
        Run the limit-cycle simulations.

    Returns
    -------
    dict
        ``scenario``, ``kind``, ``notes``, ``models``, ``modal``, ``frf`` (list of FRF),
        ``band``, ``loop`` (PidLoop or None), ``margins``, ``cycles`` (the limit-cycle study or
        None), ``timing`` [s].
    """
    from gearplay.analysis.frf import check_band, default_band, frf_pair
    from gearplay.analysis.plant import modal_table, mode_models

    if not sc.controller.sample_rate > 0:
        raise ValueError("controller.sample_rate: the analysis needs sampled control (sample_rate > 0)")
    kind, note = _loop_kind(sc, controller)
    timing = {}
    t0 = time.perf_counter()
    out = {"scenario": sc, "kind": kind, "notes": [note] if note else [], "models": mode_models(sc),
           "modal": modal_table(sc.plant), "loop": None, "margins": None, "cycles": None}
    loop_sc = with_kind(sc, kind) if kind else None
    if kind:
        from gearplay.analysis.loop import loop_margins, pid_loop

        out["loop"] = pid_loop(loop_sc)
        out["margins"] = loop_margins(out["loop"])
    timing["models_and_loop"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    if band is not None:
        band = check_band(band, sc.controller.sample_rate)
    else:
        band = default_band(sc, (out["margins"] or {}).get("bandwidth_hz"))
    out["band"] = band
    child = _prewarm(kind) if kind and check else None  # the controller's loop compiles beside the FRF's
    try:
        out["frf"] = frf_pair(sc, band)
        timing["frf"] = time.perf_counter() - t1
        if kind:
            from gearplay.analysis.limitcycles import limit_cycles

            t2 = time.perf_counter()
            if child is not None:
                child.wait()
            out["cycles"] = limit_cycles(loop_sc, out["loop"], harmonics=harmonics, check=check)
            timing["limit_cycles"] = time.perf_counter() - t2
    finally:
        if child is not None and child.poll() is None:
            child.kill()
            child.wait()
    timing["total"] = time.perf_counter() - t0
    out["timing"] = timing
    return out


def warm_loop(kind: str) -> None:
    """Run a 1 ms simulation of ``kind`` with a torque input: compiles (or loads) its loop of the realistic engine."""
    import gearplay
    from gearplay.sim.run import n_control_samples

    sc = gearplay.load_scenario("physical-test1", {"controller.kind": kind, "simulation.duration": 1e-3})
    gearplay.simulate(sc, torque_input=np.zeros(n_control_samples(sc)))


def _prewarm(kind: str):
    """A child process running :func:`warm_loop` (numba compiles the limit-cycle runs' loop on the other core
    while this process runs the FRF on the ``none`` loop); None where it cannot start."""
    import os
    import subprocess
    import sys

    if os.environ.get("GEARPLAY_NOJIT"):
        return None
    code = f"from gearplay.analysis.report import warm_loop; warm_loop({kind!r})"
    try:
        return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return None


def _ss_dict(sys) -> dict:
    return {"inputs": list(sys.input_labels), "outputs": list(sys.output_labels), "states": list(sys.state_labels),
            "A": np.asarray(sys.A).tolist(), "B": np.asarray(sys.B).tolist(), "C": np.asarray(sys.C).tolist(),
            "D": np.asarray(sys.D).tolist()}


def _cplx(z) -> dict:
    z = np.asarray(z)
    with np.errstate(divide="ignore"):
        return {"magnitude_db": (20 * np.log10(np.abs(z))).tolist(), "phase_deg": np.degrees(np.angle(z)).tolist()}


def _frf_dict(f) -> dict:
    return {"amplitude": f.amplitude, "operating_point": f.op, "contact_fraction": f.contact_fraction,
            "freqs_hz": f.freqs.tolist(),
            "outputs": {nm: {"measured": _cplx(f.H[nm]), "coherence": f.coherence[nm].tolist(),
                             "contact_model": _cplx(f.predicted[nm]), "gap_model": _cplx(f.gap[nm]),
                             "errors_where_coherence_gt_0.95": f.errors(nm)} for nm in f.H}}


def _cycles_dict(cy) -> dict:
    if cy is None:
        return None
    cl = [{"name": b.name, "input": b.input, "crossings": [
        {**c.as_dict(), **b.amplitudes(c.omega, c.amplitude)} for c in b.crossings]} for b in cy["classical"]]
    ls = cy["loadside"]
    multi = [None if m is None else {k: v for k, v in m.items() if k not in ("M", "omega")} | {
        "M_abs": np.abs(m["M"]).tolist()} for m in cy["multi"]]
    return {"classical": cl, "loadside": {"crossings": [c.as_dict() for c in ls["crossings"]], "removed": ls["removed"]},
            "multi_harmonic": multi, "kick": cy["kick"], "started": cy["started"], "observed": cy.get("observed"),
            "table": cy["rows"]}


def analysis_json(an: dict) -> dict:
    """The analysis as a JSON-able dict (``analysis.json``; NaN and infinity become null via ``textio.json_dumps``)."""
    sc = an["scenario"]
    loop = an["loop"]
    return {
        "format": FORMAT,
        "scenario": sc.name,
        "controller": an["kind"],
        "notes": an["notes"],
        "band_hz": list(an["band"]),
        "models": {k: _ss_dict(v) for k, v in an["models"].items()},
        "modal": an["modal"].as_dict(),
        "frf": [_frf_dict(f) for f in an["frf"]],
        "loop": None if loop is None else {
            "gains": {"K_p": loop.K_p, "K_v": loop.K_v, "K_i": loop.K_i, "sample_period": loop.h, "delay": loop.delay,
                      "speed_filter_a": loop.filter_a, "load_encoder": loop.load_encoder, "lag": loop.lag},
            "margins": an["margins"]},
        "limit_cycles": _cycles_dict(an["cycles"]),
        "timing_s": an["timing"],
    }


def summary_lines(an: dict) -> list:
    """A few lines for the terminal."""
    from gearplay.textio import fmt_num

    sc, mt = an["scenario"], an["modal"]
    lines = [f"gearplay analyze: {sc.name} ({sc.plant.contact} contact, loop: {an['kind'] or 'none'})"]
    lines += [f"  note: {n}" for n in an["notes"]]
    if mt.resonance_hz:
        lines.append(f"  contact resonance {fmt_num(mt.resonance_hz, 5)} Hz (closed form {fmt_num(mt.resonance_closed_hz, 5)}), "
                     f"anti-resonance {fmt_num(mt.antiresonance_hz, 5)} Hz, inertia ratio {fmt_num(mt.inertia_ratio, 4)}")
    else:
        lines.append(f"  rigid contact, inertia ratio {fmt_num(mt.inertia_ratio, 4)}")
    for f in an["frf"]:
        e = f.errors("omega_m")
        lines.append(f"  FRF at {fmt_num(f.amplitude, 3)} N m: in contact {100 * f.contact_fraction:.1f} % of the time, "
                     f"omega_m vs the contact model max {fmt_num(e['max_db'], 3)} dB / {fmt_num(e['max_deg'], 3)} deg "
                     f"over {e['lines']} lines with coherence > 0.95")
    m = an["margins"]
    if m:
        lines.append(f"  loop: phase margin {fmt_num(m['phase_margin_deg'], 3)} deg at {fmt_num(m['gain_crossover_hz'], 3)} Hz, "
                     f"gain margin {fmt_num(m['gain_margin_db'], 3)} dB, Ms {fmt_num(m['Ms'], 4)}, "
                     f"bandwidth {fmt_num(m['bandwidth_hz'], 3)} Hz")
    cy = an["cycles"]
    if cy:
        for r in cy["rows"]:
            p, s = r["predicted"], r["simulated"]
            pt = "none" if p is None else f"{fmt_num(p['frequency_hz'], 3)} Hz, theta_l {fmt_num(p['theta_l'], 3)} rad"
            st = "none" if not (s and s.get("cycle")) else f"{fmt_num(s['frequency_hz'], 3)} Hz, theta_l {fmt_num(s['theta_l'], 3)} rad"
            lines.append(f"  limit cycle, {r['method']}: predicted {pt}; simulated {st}: {r['verdict']}")
    lines.append(f"  {fmt_num(an['timing']['total'], 3)} s")
    return lines

