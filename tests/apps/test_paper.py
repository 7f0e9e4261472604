"""gearplay paper: the claim measurements on crafted results, the report writer, and one end-to-end run."""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from gearplay.apps.paper import build, claims, cli, criteria, diagnosis, measure, runs, scenarios
from gearplay.apps.paper.criteria import NOT_MEASURABLE, NOT_REPRODUCED, REPRODUCED, VERDICTS
from gearplay.layout import EVT_CONTACT, EVT_IMPACT, EVT_SEPARATION, OUT_T
from gearplay.apps.paper.report import Document, md_escape_cell
from gearplay.results.measures import metrics
from gearplay.results.result import COLUMNS, Result

FS = 1000.0
BETA = 0.1


def crafted(test="test1", variant="rigid-corrected", duration=20.0, events=(), **cols):
    """A Result of the paper scenario from hand-made columns (functions of t or arrays)."""
    sc = scenarios.scenario(test, variant, duration)
    t = np.arange(int(round(duration * FS)) + 1) / FS
    out = np.zeros((t.size, len(COLUMNS)))
    out[:, OUT_T] = t
    for name, v in cols.items():
        out[:, COLUMNS.index(name)] = v(t) if callable(v) else v
    return Result.from_arrays(sc, out, np.array(events, dtype=float).reshape(-1, 6))


def _ev(time, typ, side, vrel=0.0):
    return (time, typ, side, vrel, 0.0, 0.0)


def reversal_run(t_arrive=12.75, v_impact=-0.8, held=True, contact_before=True, duration=20.0):
    """Contact on +beta from 0.3 s; separation at the reversal 12.5 s; the gap closes linearly onto -beta."""
    t_r = 12.5

    def gap(t):
        g = np.where(t < 0.3, BETA * t / 0.3, BETA)
        ramp = BETA - 2 * BETA * (t - t_r) / (t_arrive - t_r)
        g = np.where((t >= t_r) & (t < t_arrive), ramp, g)
        return np.where(t >= t_arrive, -BETA, g)

    def mode(t):
        m = np.where(t < 0.3, 0.0, 1.0)
        if not contact_before:
            m = np.where(t >= 5.0, 0.0, m)
        m = np.where(t >= t_r, 0.0, m)
        return np.where((t >= t_arrive) & held, -1.0, m)

    ev = [_ev(0.3, EVT_IMPACT, 1, 0.01), _ev(0.3, EVT_CONTACT, 1)]
    ev.append(_ev(5.0 if not contact_before else t_r, EVT_SEPARATION, 1))
    ev.append(_ev(t_arrive, EVT_IMPACT, -1, v_impact))
    if held:
        ev.append(_ev(t_arrive, EVT_CONTACT, -1))
    return crafted(duration=duration, events=ev, theta_m=gap, plant_mode=mode,
                   x1d=lambda t: np.where(t < t_r, BETA, -BETA))


# ----------------------------------------------------------------------------
# reversals, flank changes, first closure
# ----------------------------------------------------------------------------
def test_motion_reversals_sine_and_steps():
    r = crafted(duration=40.0)
    assert measure.motion_reversals(r) == pytest.approx([12.5, 37.5])
    r2 = crafted("test2", duration=100.0)
    assert measure.motion_reversals(r2) == pytest.approx([15.0, 35.0, 55.0, 75.0])  # every step of Test 2 reverses
    assert measure.motion_reversals(crafted("test2", duration=30.0)) == pytest.approx([15.0])


def test_flank_changes_measure_duration_speed_and_final_approach():
    fc = measure.flank_changes(reversal_run())
    assert len(fc["changes"]) == 1 and fc["open"] is None and fc["lift_offs"] == 0
    c = fc["changes"][0]
    assert (c["old_side"], c["new_side"]) == (1, -1)
    assert c["departure"] == pytest.approx(12.5) and c["arrival"] == pytest.approx(12.75)
    assert c["duration"] == pytest.approx(0.25) and c["impact_speed"] == pytest.approx(0.8) and c["unheld_impacts"] == 0
    # the gap moves at 0.2/0.25 = 0.8 rad/s: the last 1 % of 2 beta (0.002 rad) takes 0.0025 s
    assert c["approach_time"] == pytest.approx(0.0025, abs=1e-6)


def test_flank_changes_unheld_early_late_lift_off_and_zero_backlash():
    fc = measure.flank_changes(reversal_run(held=False))  # the impact on -beta is not held: still in BM at the end
    assert fc["changes"] == [] and fc["open"] == {"old_side": 1, "departure": pytest.approx(12.5)}
    c = measure.flank_changes(reversal_run(contact_before=False))["changes"][0]  # left +beta at 5 s
    assert c["departure"] == pytest.approx(5.0) and c["duration"] == pytest.approx(7.75)
    # separation from +beta, an unheld impact on -beta, back onto +beta: a lift-off, not a flank change
    ev = [_ev(0.3, EVT_IMPACT, 1, 0.01), _ev(0.3, EVT_CONTACT, 1), _ev(4.0, EVT_SEPARATION, 1), _ev(4.2, EVT_IMPACT, -1, -0.3),
          _ev(4.5, EVT_IMPACT, 1, 0.2), _ev(4.5, EVT_CONTACT, 1)]
    fc = measure.flank_changes(crafted(events=ev))
    assert fc["changes"] == [] and fc["lift_offs"] == 1 and fc["open"] is None
    # separation, unheld impact on -beta, later held there: one flank change with the worst impact of the episode
    ev = [_ev(0.3, EVT_CONTACT, 1), _ev(4.0, EVT_SEPARATION, 1), _ev(4.2, EVT_IMPACT, -1, -0.3),
          _ev(4.9, EVT_IMPACT, -1, -0.001), _ev(4.9, EVT_CONTACT, -1)]
    c = measure.flank_changes(crafted(events=ev))["changes"][0]
    assert c["duration"] == pytest.approx(0.9) and c["impact_speed"] == pytest.approx(0.3) and c["unheld_impacts"] == 1
    # beta = 0: the contact jumps flank (one flank-change event, zero duration)
    from gearplay.layout import EVT_FLIP

    c = measure.flank_changes(crafted(events=[_ev(0.3, EVT_CONTACT, 1), _ev(6.0, EVT_FLIP, -1)]))["changes"][0]
    assert (c["old_side"], c["new_side"], c["departure"], c["duration"]) == (1, -1, 6.0, 0.0)


def planned_run(test="test1", t_dep=7.0, bm=0.27, v_impact=-2e-4, duration=20.0, theta_l=0.0):
    """A controller that changes flank where its gear torque changes sign, before the reversal (like hybrid-smc).

    Contact on +beta from 0.3 s, leaves at ``t_dep``, held on -beta ``bm`` s later; the load error is
    ``theta_l`` - x3d (x3d = 0 in the crafted columns)."""
    t_arr = t_dep + bm

    def gap(t):
        g = np.where(t < 0.3, BETA * t / 0.3, BETA)
        g = np.where((t >= t_dep) & (t < t_arr), BETA - 2 * BETA * (t - t_dep) / bm, g)
        return np.where(t >= t_arr, -BETA, g)

    mode = lambda t: np.where(t < 0.3, 0.0, np.where(t < t_dep, 1.0, np.where(t < t_arr, 0.0, -1.0)))  # noqa: E731
    ev = [_ev(0.3, EVT_IMPACT, 1, 0.001), _ev(0.3, EVT_CONTACT, 1), _ev(t_dep, EVT_SEPARATION, 1),
          _ev(t_arr, EVT_IMPACT, -1, v_impact), _ev(t_arr, EVT_CONTACT, -1)]
    return crafted(test, duration=duration, events=ev, theta_m=gap, plant_mode=mode, theta_l=theta_l,
                   x1d=lambda t: np.where(t < t_dep, BETA, -BETA))


def test_claims_measure_flank_changes_made_before_the_reversal():
    # the old, reversal-anchored criteria found no arrival after the reversal at 12.5 s ("n/a", "gaps never closed")
    r = planned_run()
    revs = measure.motion_reversals(r)
    assert revs == pytest.approx([12.5])
    f = claims.claim_refollow(r, revs)
    assert f.verdict == REPRODUCED and f.value == pytest.approx(0.27) and "n/a" not in f.measured
    assert f.detail == {"never_lost_tracking": 1, "flank_changes": 1}
    assert "never lost tracking" in diagnosis.explain("T1-4", f, None)
    assert claims.claim_traverses(r, revs).verdict == REPRODUCED
    f = claims.claim_gap_duration(r, revs, 0.242)
    assert f.value == pytest.approx(0.27) and f.verdict == NOT_REPRODUCED and "0.27 s" in f.measured  # 0.27 > 0.266
    assert claims.claim_gap_duration(r, revs, 0.25).verdict == REPRODUCED
    f = claims.claim_soft_landing(r, revs)
    assert f.verdict == REPRODUCED and f.value == pytest.approx(2e-4) and "never closed" not in f.measured
    # the load leaves the band while the plant changes flank and is back 0.4 s after the departure
    lost = planned_run(theta_l=lambda t: np.where((t > 7.0) & (t < 7.4), 0.3, 0.0))
    f = claims.claim_refollow(lost, revs)
    assert f.verdict == REPRODUCED and f.value == pytest.approx(0.4, abs=2e-3) and f.detail["never_lost_tracking"] == 0
    assert diagnosis.explain("T1-4", f, None) == ""
    # Test 2: a flank change planned before the reversing step at 15 s is measured, not "already in backlash"
    r2 = planned_run("test2", t_dep=14.0, bm=0.086, duration=30.0)
    f = claims.claim_gap_duration(r2, measure.motion_reversals(r2), 0.086)
    assert f.verdict == REPRODUCED and f.value == pytest.approx(0.086) and "already in backlash" not in f.measured


def test_flank_change_claims_need_one_change_per_reversal():
    r = planned_run(duration=40.0)  # two reversals (12.5, 37.5 s), one flank change
    revs = measure.motion_reversals(r)
    for fn in (claims.claim_refollow, claims.claim_traverses, claims.claim_soft_landing):
        f = fn(r, revs)
        assert f.verdict == NOT_REPRODUCED and "1 flank change(s) for 2 reversal(s)" in f.measured, f.measured
    f = claims.claim_gap_duration(r, revs, 0.27)
    assert f.verdict == NOT_REPRODUCED and "none within 5 s of t = 12.5 s" in f.measured and "37.5 s" in f.measured
    never = crafted(duration=20.0)  # no contact at all
    f = claims.claim_traverses(never, [12.5])
    assert f.verdict == NOT_REPRODUCED and "no flank change for 1 reversal(s) of x3d (no contact in the run)" in f.measured


def test_gap_duration_and_soft_landing_claims():
    r = reversal_run()
    revs = measure.motion_reversals(r)
    assert claims.claim_gap_duration(r, revs, 0.25).verdict == REPRODUCED
    assert claims.claim_gap_duration(r, revs, 0.242).verdict == REPRODUCED  # within +/-10 %
    assert claims.claim_gap_duration(r, revs, 0.2).verdict == NOT_REPRODUCED
    assert claims.claim_gap_duration(reversal_run(held=False), revs, 0.25).verdict == NOT_REPRODUCED
    assert claims.claim_soft_landing(r, revs).verdict == NOT_REPRODUCED
    assert claims.claim_soft_landing(reversal_run(v_impact=-0.005), revs).verdict == REPRODUCED
    assert claims.claim_traverses(r, revs).verdict == REPRODUCED
    assert claims.claim_traverses(reversal_run(contact_before=False), revs).verdict == NOT_REPRODUCED
    assert claims.claim_traverses(crafted(duration=10.0), []).verdict == NOT_MEASURABLE  # no reversal, no flank change
    assert claims.claim_traverses(reversal_run(t_arrive=18.0), revs).verdict == NOT_REPRODUCED  # 5.5 s in BM > 5 s


def test_first_gap_claim():
    def run(t_contact):
        ev = [] if t_contact is None else [_ev(t_contact, EVT_IMPACT, 1, 0.3), _ev(t_contact, EVT_CONTACT, 1)]
        mode = (lambda t: np.where(t >= t_contact, 1.0, 0.0)) if t_contact is not None else 0.0
        return crafted("test2", duration=10.0, events=ev, plant_mode=mode, x1d=4 + BETA, x3d=1.0)

    assert claims.claim_first_gap(run(0.04), 0.042).verdict == REPRODUCED
    assert claims.claim_first_gap(run(0.05), 0.042).verdict == NOT_REPRODUCED
    f = claims.claim_first_gap(run(None), 0.042)
    assert f.verdict == NOT_REPRODUCED and "never closes" in f.measured
    in_contact = crafted("test2", duration=10.0, plant_mode=1.0, x1d=4 + BETA, x3d=1.0, theta_m=BETA)
    assert claims.claim_first_gap(in_contact, 0.042).verdict == NOT_MEASURABLE
    fc = measure.first_closure(run(0.04))
    assert fc["gap"] == pytest.approx(BETA) and fc["arrival_speed"] == pytest.approx(0.3)


def test_start_claim_describes_the_real_initial_gap():
    # a controller whose x1d has no flank offset (x1d = N x3d, like pid): the reference names no flank,
    # the plant starts at delta = 0 (beta to either flank) and closes +beta first
    ev = [_ev(0.116, EVT_IMPACT, 1, 1.25), _ev(0.116, EVT_CONTACT, 1)]
    pid_like = crafted(events=ev, plant_mode=lambda t: np.where(t >= 0.116, 1.0, 0.0),
                       theta_m=lambda t: np.where(t >= 0.116, BETA, 0.0))
    f = claims.claim_start_in_backlash(pid_like)
    assert f.verdict == REPRODUCED, f.measured
    assert f.detail["gap"] == pytest.approx(BETA) and f.detail["side"] == 1
    assert "0.1 rad to the +β flank, 0.1 rad to the −β flank" in f.measured and "on the +β flank" in f.measured
    assert "0 rad from the flank" not in f.measured
    # a start off-centre: delta(0) = 0.03 rad, the plant closes -beta first, 0.13 rad away: not the paper's beta
    ev = [_ev(0.2, EVT_IMPACT, -1, -0.5), _ev(0.2, EVT_CONTACT, -1)]
    off = crafted(events=ev, plant_mode=lambda t: np.where(t >= 0.2, -1.0, 0.0),
                  theta_m=lambda t: np.where(t >= 0.2, -BETA, 0.03))
    f = claims.claim_start_in_backlash(off)
    assert f.verdict == NOT_REPRODUCED and f.detail["gap"] == pytest.approx(0.13)
    assert "δ(0) = 0.03 rad: 0.07 rad to the +β flank, 0.13 rad to the −β flank" in f.measured


def test_start_claim_on_a_real_pid_run():
    from gearplay.model.config import ControllerConfig
    from gearplay.model.params import paper_table4_bounds
    from gearplay.sim.run import simulate

    sc = scenarios.scenario("test1", "rigid-corrected", 1.0)
    sc = sc.replace(controller=ControllerConfig(kind="pid", sample_rate=scenarios.SAMPLED_RATE, torque_limit=0.4,
                                                bounds=paper_table4_bounds()))
    r = simulate(sc)
    assert r.x1d[0] == pytest.approx(0.0) and r.gap[0] == pytest.approx(0.0)  # no flank offset in pid's x1d
    f = claims.claim_start_in_backlash(r)
    assert f.verdict == REPRODUCED, f.measured
    assert f.detail["gap"] == pytest.approx(BETA) and "0.1 rad to the +β flank, 0.1 rad to the −β flank" in f.measured


# ----------------------------------------------------------------------------
# tracking, torque, sliding, modes, chattering, robustness
# ----------------------------------------------------------------------------
def _sine(t):
    return 2 * np.sin(2 * np.pi * t / 50)


def test_load_tracking_claim_threshold_is_5_percent_of_amplitude():
    for err, verdict in ((0.09, REPRODUCED), (0.11, NOT_REPRODUCED)):
        r = crafted(x3d=_sine, theta_l=lambda t, e=err: _sine(t) + e * np.cos(t))
        f = claims.claim_load_tracks_sine(r, metrics(r))
        assert f.verdict == verdict and f.value == pytest.approx(err, rel=1e-3)
    short = crafted(duration=4.0, x3d=_sine, theta_l=_sine)
    assert claims.claim_load_tracks_sine(short, metrics(short)).verdict == NOT_MEASURABLE


def test_motor_tracking_leaves_out_the_second_after_each_reversal():
    big_after_reversal = lambda t: 4 * _sine(t) + np.where((t > 12.6) & (t < 13.4), 1.0, 0.0)  # noqa: E731
    r = crafted(x1d=lambda t: 4 * _sine(t), theta_m=big_after_reversal)
    assert claims.claim_motor_tracks_sine(r, [12.5]).verdict == REPRODUCED
    assert claims.claim_motor_tracks_sine(r, []).verdict == NOT_REPRODUCED


def test_peak_torque_claim():
    assert claims.claim_peak_torque({"motor_torque": {"peak_abs": 0.39}}).verdict == REPRODUCED
    assert claims.claim_peak_torque({"motor_torque": {"peak_abs": 0.41}}).verdict == NOT_REPRODUCED


def test_refollow_claim():
    r = reversal_run(t_arrive=12.8)
    f = claims.claim_refollow(r, measure.motion_reversals(r))
    assert f.verdict == REPRODUCED and f.value == pytest.approx(0.3)
    slow = reversal_run(t_arrive=13.2)
    assert claims.claim_refollow(slow, measure.motion_reversals(slow)).verdict == NOT_REPRODUCED
    drift = crafted(events=r.events_raw, theta_m=r.theta_m, plant_mode=r.plant_mode, x1d=r.x1d,
                    theta_l=lambda t: np.where(t > 14.0, 0.2, 0.0))  # leaves the band after re-contact
    assert claims.claim_refollow(drift, [12.5]).verdict == NOT_REPRODUCED


def test_sliding_claim():
    def run(s_end_bm):
        cm = lambda t: np.where((t >= 12.5) & (t < 12.75), 1.0, 0.0)  # noqa: E731
        s = lambda t: np.where(cm(t) == 1, s_end_bm, 0.01 * np.exp(-t))  # noqa: E731
        return crafted(controller_mode=cm, sliding=s)

    good = claims.claim_sliding_zero(run(0.01))
    assert good.verdict == REPRODUCED and good.value == pytest.approx(1.0)
    assert claims.claim_sliding_zero(run(0.5)).verdict == NOT_REPRODUCED
    never_cm = crafted(controller_mode=1.0, sliding=0.0)
    f = claims.claim_sliding_zero(never_cm)
    assert f.verdict == NOT_REPRODUCED and "not active" in f.measured
    c = measure.sliding_check(run(0.5))
    assert c["bm_episodes"] == 1 and c["bm_end"] == [pytest.approx(0.5)]


def test_modes_claim():
    r = reversal_run()
    law = np.where(r.plant_mode == 0, 1.0, 0.0)
    matched = crafted(events=r.events_raw, plant_mode=r.plant_mode, controller_mode=law, theta_m=r.theta_m, x1d=r.x1d)
    m = metrics(matched)
    assert claims.claim_modes(matched, m, [12.5]).verdict == REPRODUCED
    assert claims.claim_modes(matched, m, [12.5, 37.5]).verdict == NOT_REPRODUCED  # a reversal without a BM interval
    wrong = crafted(events=r.events_raw, plant_mode=r.plant_mode, controller_mode=np.where(r.t > 10, 1.0, law),
                    theta_m=r.theta_m, x1d=r.x1d)
    f = claims.claim_modes(wrong, metrics(wrong), [12.5])
    assert f.verdict == NOT_REPRODUCED and f.value > 0.3


def test_chattering_claim():
    inside = crafted(sliding=lambda t: 0.01 * np.sin(t))
    outside = crafted(sliding=2.5)
    tv = lambda x: {"motor_torque": {"total_variation": x}}  # noqa: E731
    assert claims.claim_chattering(tv(1.0), tv(10.0), inside).verdict == REPRODUCED
    assert claims.claim_chattering(tv(8.0), tv(10.0), inside).verdict == NOT_REPRODUCED
    f = claims.claim_chattering(tv(1.0), tv(1.0), outside)
    assert f.verdict == NOT_MEASURABLE and f.detail["min_abs_s"] == pytest.approx(2.5)
    barely = crafted(sliding=lambda t: np.where(t < 0.1, 0.0, 2.5))  # 0.5 % of the samples in the layer
    assert claims.claim_chattering(tv(1.0), tv(10.0), barely).verdict == NOT_MEASURABLE


def test_steps_claims():
    ok = {"level": 0, "time": 0.0, "end": 15.0, "target": 1.0, "step_size": 1.0, "settling_time_2pct": 2.0, "steady_state_error": 0.001}
    bad = dict(ok, settling_time_2pct=None, steady_state_error=0.5)
    assert claims.claim_steps_settle({"steps": [ok, ok]}).verdict == REPRODUCED
    assert claims.claim_steps_settle({"steps": [ok, bad]}).verdict == NOT_REPRODUCED
    assert claims.claim_steps_settle({"steps": []}).verdict == NOT_MEASURABLE
    r = crafted("test2", duration=15.0, x1d=4.1, theta_m=lambda t: np.where(t > 14, 4.1 - 0.05, 0.0))
    assert claims.claim_motor_steps(r, {"steps": [ok]}).verdict == REPRODUCED  # 0.05 <= 2 % of N x 1
    r = crafted("test2", duration=15.0, x1d=4.1, theta_m=4.0)
    assert claims.claim_motor_steps(r, {"steps": [ok]}).verdict == NOT_REPRODUCED


def test_robust_claim():
    c = lambda ok, v: {"label": "x", "track_ok": ok, "track_value": v, "track_text": "t"}  # noqa: E731
    assert claims.claim_robust([c(True, 0.01)] * 16, True).verdict == REPRODUCED
    assert claims.claim_robust([c(True, 0.01)] * 15 + [c(False, 0.2)], True).verdict == NOT_REPRODUCED
    assert claims.claim_robust([c(True, 0.01)] * 16, False).verdict == NOT_REPRODUCED
    assert claims.claim_robust([], True).verdict == NOT_MEASURABLE
    w = runs.worst_corners([{"label": "a", "peak_torque": 0.1}, {"label": "b", "peak_torque": 0.3}])
    assert w["peak_torque"] == {"label": "b", "value": 0.3}


def test_corner_box_lies_inside_table4():
    rows = {r["coefficient"]: r for r in scenarios.corner_coefficients()}
    assert len(list(scenarios.corner_plants("rigid"))) == 16
    for r in rows.values():
        assert r["ratio"] <= 1.0 + 2e-4, r  # Table 4 prints 0.5 x 0.0424242 = 0.0212121 as 0.02121
    assert rows["a_1"]["ratio"] == pytest.approx(1.0)  # a = B/J reaches 1.5 a_n at the corners
    assert rows["b_c"]["ratio"] < 0.51 and rows["d (CM)"]["ratio"] < 0.9


def test_explanations_use_the_measured_numbers():
    d = {"bm_reach": {"s0": -2.5, "k": 0.0125, "t_est": 200.0}, "reading": "corrected", "first": {"first_contact": None},
         "backlash_fraction": 1.0, "gap_left": 0.1, "t_end": 100.0}
    txt = diagnosis._why_bm_stuck(d)
    assert "200 s" in txt and "E7" in txt and "0.1 rad" in txt
    assert diagnosis._why_bm_stuck(dict(d, reading="literal")) is None
    f = criteria.Finding(NOT_REPRODUCED, "x")
    assert diagnosis.explain("T1-2", f, dict(d, contact="corrected", early_separations=[], unheld_impacts=0)).startswith("BM reaching phase")
    with pytest.raises(ValueError):
        criteria.Finding("maybe", "x")


# ----------------------------------------------------------------------------
# report writer and installation
# ----------------------------------------------------------------------------
def test_document_markdown_and_self_contained_html(tmp_path):
    png = tmp_path / "f.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\nfake")
    doc = Document("T <1>")
    doc.heading("A | B", 2).paragraph("uses `a|b` and **bold** <script>").table(["x", "y"], [["|a|", 1.23456], [REPRODUCED, None]])
    doc.group("figs").figure(png, "sub/f.png", "cap").end_group()
    md = doc.to_markdown()
    assert "| \\|a\\| | 1.235 |" in md and "![cap](sub/f.png)" in md
    html = doc.to_html()
    assert "data:image/png;base64," in html and "<script>" not in html and "&lt;script&gt;" in html
    assert "<code>a|b</code>" in html and "<b>bold</b>" in html and 'class="ok"' in html
    assert not re.search(r'(src|href)="(?!data:)', html)
    assert md_escape_cell("a|b\nc") == "a\\|b c"
    with pytest.raises(ValueError):
        doc.table(["a"], [[1, 2]])


def test_install_replaces_outputs_and_keeps_other_files(tmp_path):
    out, tmp = tmp_path / "out", tmp_path / "out" / ".tmp"
    (out / "test1" / "old").mkdir(parents=True)
    (out / "mine.txt").write_text("keep")
    (out / "report.md").write_text("old")
    for name in build.OUTPUT_NAMES:
        if "." in name:
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / name).write_text("new")
        else:
            (tmp / name / "v").mkdir(parents=True)
    build.install(str(tmp), str(out))
    assert (out / "mine.txt").read_text() == "keep"
    assert (out / "report.md").read_text() == "new"
    assert (out / "test1" / "v").is_dir() and not (out / "test1" / "old").exists()


# ----------------------------------------------------------------------------
# end to end: gearplay paper --duration 15 --quick
# ----------------------------------------------------------------------------
FIGS = {
    "test1": ["fig02_load_angle", "fig03_motor_angle", "fig04_positions", "fig05_load_speed", "fig06_sliding", "fig07_modes", "fig08_torque"],
    "test2": ["fig09_load_angle", "fig10_positions", "fig11_motor_angle", "fig12_sliding", "fig13_modes", "fig14_torque"],
}


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    from gearplay.apps.cli import main

    out = tmp_path_factory.mktemp("paper")
    (out / "unrelated.txt").write_text("stays")
    assert main(["paper", "--out", str(out), "--duration", "15", "--quick"]) == 0
    return out


def test_paper_writes_every_output(paper_out):
    out = paper_out
    assert (out / "unrelated.txt").read_text() == "stays"
    assert not [p for p in os.listdir(out) if p.startswith(".paper-tmp")]
    for name in ("report.md", "report.html", "metrics.json"):
        assert (out / name).stat().st_size > 0
    for test, figs in FIGS.items():
        for v in scenarios.VARIANTS:
            d = out / test / v
            for f in ["trajectory.csv", "events.csv", "metrics.json"] + [f"{x}.png" for x in figs]:
                assert (d / f).stat().st_size > 0, d / f
            head = (d / "trajectory.csv").read_text().splitlines()[0]
            assert head == ",".join(COLUMNS)
            assert json.loads((d / "metrics.json").read_text())["duration"] == pytest.approx(15.0)


def test_paper_html_is_self_contained(paper_out):
    html = (paper_out / "report.html").read_text()
    assert 'src="http' not in html and "file:" not in html
    assert not re.search(r'(src|href)="(?!data:)', html)
    n_figs = sum(len(f) for f in FIGS.values()) * len(scenarios.VARIANTS)
    assert html.count('src="data:image/png;base64,') == n_figs


def test_paper_metrics_json_and_claims(paper_out):
    m = json.loads((paper_out / "metrics.json").read_text())
    assert m["settings"]["duration"] == 15.0 and m["settings"]["quick"] is True
    for test in ("test1", "test2"):
        assert set(m["runs"][test]) == set(scenarios.VARIANTS)
        for v, run in m["runs"][test].items():
            assert set(run["load_tracking"]) >= {"rms", "max_abs", "rms_after_5s", "max_abs_after_5s"}
            assert set(run["motor_torque"]) >= {"peak_abs", "rms", "total_variation"}
            for k in ("backlash_intervals", "impacts", "max_impact_velocity"):
                assert k in run
            assert ("steps" in run) == (test == "test2")
    rows = m["claims"]
    md = (paper_out / "report.md").read_text()
    for c in claims.CLAIMS:
        for v in scenarios.VARIANTS:
            got = [r for r in rows if r["id"] == c.id and r["variant"] == v and r["controller"] == "paper-smc"]
            assert len(got) == 1, (c.id, v)
            assert got[0]["verdict"] in VERDICTS and got[0]["measured"]
            assert re.search(rf"^\| {re.escape(c.id)} \|.*\| {re.escape(v)} \|.*\| {got[0]['verdict']} \|", md, re.M), (c.id, v)
    # quick mode skips the atan/sign and corner runs, and says so
    skipped = [r for r in rows if r["id"] in ("T1-11", "T1-12", "T2-8", "T2-9")]
    assert all(r["verdict"] == NOT_MEASURABLE and "--quick" in r["measured"] for r in skipped)
    # a 15 s run holds the first reversal of Test 1, so its re-contact is measured
    t1 = [r for r in rows if r["id"] == "T1-6" and r["controller"] == "paper-smc"]
    assert all(r["verdict"] != NOT_MEASURABLE for r in t1)


def test_paper_rejects_a_bad_duration(tmp_path, capsys):
    from types import SimpleNamespace

    assert cli.main(SimpleNamespace(out=str(tmp_path / "x"), duration=-1.0, quick=True)) == 2
    assert "duration" in capsys.readouterr().err


def test_comparison_rows_come_from_gearplay_compare_or_say_why_not(monkeypatch):
    import dataclasses
    import sys
    import types

    from gearplay.sim.run import simulate

    fake = types.ModuleType("gearplay.studies.comparison")

    def compare(sc, kinds):
        assert sc.plant.contact == "rigid" and sc.controller.torque_limit == 0.4 and sc.controller.sample_rate == 10000.0
        base = sc.replace(controller=dataclasses.replace(sc.controller, kind="paper-smc", sample_rate=0.0))
        return {k: simulate(base) for k in kinds}

    fake.compare = compare
    monkeypatch.setitem(sys.modules, "gearplay.studies.comparison", fake)
    done, note = runs.run_comparison(1.0)
    assert set(done) == {"test1", "test2"} and set(done["test1"]) == {"hybrid-smc", "pid"}
    r, m = done["test1"]["hybrid-smc"]
    found = claims.evaluate_claims("test1", r, m, smc=False)
    assert found["T1-9"].verdict == NOT_MEASURABLE and found["T1-8"].verdict in VERDICTS

    def broken(sc, kinds):
        raise RuntimeError("no such controller")

    fake.compare = broken
    done, note = runs.run_comparison(1.0)
    assert done is None and note.startswith("not available in this build") and "no such controller" in note


def test_realistic_section_rows_and_verdicts():
    """The report's realistic section: hybrid-smc and pid on each realistic case, a verdict per target."""
    from gearplay.apps.paper.realistic import CASES, TARGETS, run_realistic, target_rows
    from gearplay.scenario import load_scenario
    from gearplay.sim.run import simulate

    res = run_realistic(6.0)
    assert set(res) == set(CASES) and all(set(v) - {"pid-free"} == {"hybrid-smc", "pid"} for v in res.values())
    assert "pid-free" in res["realistic-test1"] and "pid-free" not in res["realistic-test2"]
    rows = target_rows(res)
    n = sum(len(t) for t in TARGETS.values()) + 3  # + the rows against the two tuned pids of realistic-test1
    assert len(rows) == n
    free = next(r for r in rows if "realistic-test1-pid-free" in r[1])
    hf, pf = (res["realistic-test1"][k]["load_tracking"]["rms_after_5s"] for k in ("hybrid-smc", "pid-free"))
    assert ("tuned pid is" in free[-1]) == (hf > pf)
    assert all(r[-1] in ("met", "not met") or r[-1].startswith(("met: ", "not met: ")) for r in rows)
    # the comparison is against the shipped tuned pid, and says who is lower
    cmp = [r for r in rows if "3x below realistic-test1-pid" in r[1] and "-free" not in r[1]]
    assert len(cmp) == 2 and not any("3x below pid" in r[1] for r in rows)
    tuned = load_scenario("realistic-test1-pid", {"simulation.duration": 6.0})
    assert res["realistic-test1"]["pid"] == metrics(simulate(tuned))
    h, p = (res["realistic-test1"][k]["load_tracking"]["rms_after_5s"] for k in ("hybrid-smc", "pid"))
    assert cmp[0][-1].startswith("met: ") == (3 * h <= p) and ("tuned pid is" in cmp[0][-1]) == (h > p)
    # a verdict is the comparison it names
    r0 = next(r for r in rows if r[0] == "realistic-test1" and r[1].startswith("rms after 5 s ["))
    v = res["realistic-test1"]["hybrid-smc"]["load_tracking"]["rms_after_5s"]
    assert v is not None and (r0[-1] == "met") == (v <= 2e-3)
