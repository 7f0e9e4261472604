"""The report of ``gearplay paper`` (report.md / report.html) built from a :class:`~gearplay.apps.paper.runs.Study`.

:func:`build_report` returns a :class:`~gearplay.apps.paper.report.Document`
assembled section by section (summary, set-up, criteria, claims tables,
comparison, corners, chattering, sampled control, figures, files).
"""

from __future__ import annotations

import os

import numpy as np

from gearplay.apps.paper.claims import CLAIMS
from gearplay.apps.paper.criteria import LAYER, NOT_MEASURABLE, NOT_REPRODUCED, REPRODUCED
from gearplay.apps.paper.diagnosis import WHY_SUMMARY
from gearplay.apps.paper.metrics_json import sampled_rows
from gearplay.apps.paper.report import Document
from gearplay.apps.paper.runs import CORNER_METRICS, Study, count_verdicts, worst_corners
from gearplay.apps.paper.scenarios import CORNER_REL, PAPER_DURATION, TESTS, VARIANTS, corner_coefficients
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.textio import fmt_num

__all__ = ["build_report"]


def _summary(doc: Document, st: Study) -> None:
    """The summary table (verdict counts per variant and test) and what the runs show."""
    doc.heading("Summary", 2)
    rows = []
    for v in VARIANTS:
        for test in TESTS:
            c = count_verdicts(st.claims, controller="paper-smc", variant=v, test=test)
            rows.append([v, test, c[REPRODUCED], c[NOT_REPRODUCED], c[NOT_MEASURABLE]])
    for test, kinds in (st.comparison or {}).items():
        for k in kinds:
            c = count_verdicts(st.claims, controller=k, test=test)
            rows.append([f"{k} (rigid)", test, c[REPRODUCED], c[NOT_REPRODUCED], c[NOT_MEASURABLE]])
    doc.table(["variant", "test", REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE], rows)
    doc.paragraph("What the runs show, per variant (measured in these runs):")
    items = []
    for v in VARIANTS:
        for test in TESTS:
            d = st.diag[test, v]
            whys = [w for w in (fn(d) for fn in WHY_SUMMARY) if w]
            fc = d["first"]
            head = (f"**{test} / {v}**: first contact "
                    + (f"at t = {fc['first_contact']:.4g} s" if fc["first_contact"] is not None else "never")
                    + f", {d['n_impacts']} impact(s) up to {d['max_impact']:.3g} rad/s, {100 * (d['backlash_fraction'] or 0):.0f} % of the run in BM")
            items.append(head + (": " + "; ".join(whys) if whys else ""))
    doc.bullets(items)


def _setup(doc: Document) -> None:
    """Plant, controller, readings, tests and checks."""
    doc.heading("Set-up", 2)
    p = paper_table2()
    b = paper_table4_bounds()
    doc.bullets([
        f"Plant (Table 2): β = {p.backlash:g} rad, N = {p.gear_ratio:g}, J_m = {p.motor_inertia:g} kg m², J_l = {p.load_inertia:g} kg m², "
        f"B_m = {p.motor_damping:g}, B_l = {p.load_damping:g} N m s/rad, plastic impacts (e = 0); contact model `paper` "
        "(section 3.3 read as the plant's rule, the coupling may pull, E4b) or `rigid` (teeth cannot pull).",
        "Controller (Table 3): λ_cm = λ_bm = 25, γ = 100, atan smoothing (eq 39), gains as printed in section 5 (`gains = \"paper\"`, E8) with "
        f"the Table 4 bounds |Δa_c| < {b.da_c:g}, |Δb_c| < {b.db_c:g}, |d| < {b.d_c:g}; |Δa_1| < {b.da_1:g}, |Δa_2| < {b.da_2:g}, "
        f"|Δb_b| < {b.db_b:g}, |d| < {b.d_b:g} (E9, E10). Continuous-time control (`sample_rate = 0`, the paper's MATLAB setting).",
        "Readings: `literal` = Table 4's positive a's (E1), the supervisor with θ_m > 0 (E4), x1d with sign(ẋ3d) / sign(x3d) (E5, E6), "
        "eq 33 with −λ_bm e_bm (E7); `corrected` = signed a's, θ̇_m > 0, sign of the motion direction, −λ_bm ė_bm.",
        "Test 1: x3d = 2 sin(2πt/50); Test 2: x3d = 1, −2, 0.5, −1.5, −0.75 rad switching at 15, 35, 55, 75 s. "
        "T_L = 0.00035 sin(2πt/50) N m; zero initial state; output every 1 ms; DOPRI5 rtol 1e-9, atol 1e-11, mode events located exactly.",
        "Checks: the same runs with the controller sampled at 10 kHz (zero-order hold); atan vs sign(·) at 10 kHz; the true plant at the 16 corners "
        f"J_m, J_l, B_m, B_l × (1 ± {CORNER_REL:g}) with the controller's model at Table 2.",
    ])


def _criteria(doc: Document, st: Study) -> None:
    """The claim catalogue with its criteria, and the two claims tables."""
    doc.heading("Criteria", 2)
    doc.paragraph("Every quantitative or checkable statement of section 5 (and the section 4 design aim of a soft landing), with the "
                  "numeric criterion used here. Values the paper quotes are compared at ±10 %, bounds as bounds. A reversal is a zero "
                  "of ẋ3d (Test 1) or a step that reverses the direction of motion (Test 2, all four steps). A *flank change* is the "
                  "plant leaving one flank and coming into contact on the other, read from the run's events wherever it happens: "
                  "the paper's x1d changes flank at each reversal (eq 6), another controller may change flank earlier, where its gear "
                  "torque changes sign; T1-4…T1-7, T2-4 and T2-5 are measured on the flank changes, so they judge every controller alike. "
                  "A *lift-off* leaves a flank and comes back to the same one.")
    doc.table(["ID", "source", "claim", "criterion"], [[c.id, c.source, c.text, c.criterion] for c in CLAIMS])

    for test, title in (("test1", "Claims table: Test 1 (sine)"), ("test2", "Claims table: Test 2 (steps)")):
        doc.heading(title, 2)
        doc.table(["ID", "claim", "controller", "variant", "measured", "verdict", "explanation"],
                  [[r["id"], f"{r['claim']} ({r['source']})", r["controller"], r["variant"], r["measured"], r["verdict"], r["explanation"]]
                   for r in st.claims if r["test"] == test])


def _controllers(doc: Document, st: Study) -> None:
    """Where the hybrid-smc / pid rows come from."""
    doc.heading("Controllers for the physical plant (gearplay.studies.comparison)", 2)
    if st.comparison is None:
        doc.paragraph(f"`hybrid-smc` / `pid` rows: {st.comparison_note}.")
    else:
        doc.paragraph(f"The `hybrid-smc` and `pid` rows of the claims tables come from `gearplay.studies.comparison` ({st.comparison_note}). "
                      "Claims about the paper's SMC internals (sliding variables, law switching, smoothing, corners) are not evaluated for them. "
                      "The re-follow, traversal, re-contact and landing claims are measured on each controller's own flank changes; the "
                      "explanation column says when a claim is met only because the load never lost tracking.")


def _corners(doc: Document, st: Study) -> None:
    """The 16 corners: the coefficient box against Table 4 and the worst corner per metric."""
    doc.heading("Robustness: 16 corners", 2)
    if not st.corners:
        doc.paragraph("Skipped (--quick).")
    else:
        doc.paragraph(f"±{100 * CORNER_REL:g} % on J_m, J_l, B_m, B_l is the largest equal box whose model coefficients stay inside Table 4's "
                      "bounds (b = 1/J within [0.83, 1.25] b_n, a = B/J within [0.67, 1.5] a_n). Largest deviation over the corners, "
                      "relative to the Table 4 bound (the disturbance rows: the T_L amplitude mapped through each corner's inertias):")
        cc = corner_coefficients()
        doc.table(["coefficient", "nominal", "max deviation", "Table 4 bound", "ratio"],
                  [[c["coefficient"], c["nominal"], c["max_dev"], c["bound"], f"{c['ratio']:.5f}"] for c in cc])
        edge = [c["coefficient"] for c in cc if c["ratio"] > 0.999]
        if edge:
            doc.paragraph(f"{', '.join(edge)} reach the bound at the corners (B/J = 1.2/0.8 = 1.5 × nominal); a ratio slightly "
                          "above 1 comes from Table 4's rounding of 50 % of the nominal value (e.g. 0.5 × 0.0424242 printed as 0.02121).")
        rows = []
        for (test, v), cs in st.corners.items():
            w = worst_corners(cs)
            n_ok = sum(c["track_ok"] for c in cs)
            cells = [f"{fmt_num(w[k]['value'], 3)} ({w[k]['label']})" if k in w else "n/a"
                     for k, _ in CORNER_METRICS if not (test == "test1" and k == "unsettled_levels")]
            if test == "test1":
                cells.insert(1, "–")
            rows.append([test, v, f"{n_ok}/{len(cs)}"] + cells)
        doc.paragraph("Worst corner per metric (value and corner; + = ×1.2, − = ×0.8). All variants are run, including those "
                      "that do not track at the nominal plant, so that the table shows how far each one is from the criterion.")
        doc.table(["test", "variant", "tracking met"] + [lab for _, lab in CORNER_METRICS], rows)


def _chattering(doc: Document, st: Study) -> None:
    """atan vs sign(.) at 10 kHz: the torque's total variation."""
    doc.heading("Chattering: atan vs sign (10 kHz)", 2)
    if not st.sign:
        doc.paragraph("Skipped (--quick).")
    else:
        doc.paragraph("The same run with sign(·) in place of 2/π·atan(γs), both sampled at 10 kHz (the discontinuous law has no "
                      "classical solution in continuous time). Chattering index: the torque's total variation Σ|ΔT_m| over the 1 ms samples.")
        rows = []
        for (test, v), (rs, ms, _) in st.sign.items():
            ra, ma, _ = st.sampled[test, v]
            tv_a, tv_s = ma["motor_torque"]["total_variation"], ms["motor_torque"]["total_variation"]
            inside = float(np.mean(np.abs(ra.scenario.controller.gamma * ra.sliding) < LAYER))
            rows.append([test, v, tv_a, tv_s, tv_a / tv_s if tv_s else None, f"{100 * inside:.2f} %"])
        doc.table(["test", "variant", "TV atan [N m]", "TV sign [N m]", "ratio", f"samples with |γs| < {LAYER:g}"], rows)


def _sampled(doc: Document, st: Study) -> None:
    """Continuous vs 10 kHz sampled control."""
    doc.heading("Continuous vs sampled control (10 kHz)", 2)
    if not st.sampled:
        doc.paragraph("Skipped (--quick).")
    else:
        doc.paragraph("Every variant rerun with the controller sampled at 10 kHz (zero-order hold). Differences on the common 1 ms output grid.")
        doc.table(["test", "variant", "max |Δθ_l| [rad]", "max |Δθ_m| [rad]", "max err t≥5 s cont / 10 kHz [rad]",
                   "peak |T_m| cont / 10 kHz [N m]", "impacts cont / 10 kHz", "max impact speed cont / 10 kHz [rad/s]"],
                  [[r["test"], r["variant"], r["max_dtheta_l"], r["max_dtheta_m"],
                    f"{fmt_num(r['max_err_cont'], 3)} / {fmt_num(r['max_err_sampled'], 3)}", f"{fmt_num(r['peak_cont'], 3)} / {fmt_num(r['peak_sampled'], 3)}",
                    f"{r['impacts_cont']} / {r['impacts_sampled']}", f"{fmt_num(r['vmax_cont'], 3)} / {fmt_num(r['vmax_sampled'], 3)}"]
                   for r in sampled_rows(st)])


def _figures(doc: Document, figures: dict, root: str) -> None:
    """The figures of every run (``figures``: (test, variant) -> [(file, caption)])."""
    doc.heading("Figures", 2)
    doc.paragraph("The paper's Figures 2–8 (Test 1) and 9–14 (Test 2), same quantities and axes, one set per variant; the zoom "
                  "insets show the first reversal (Test 1: t = 12.4–13.2 s; Test 2: the step at 15 s) where the run is long enough, "
                  "else the start. Fig. 4/10 add the flank N θ_l + β·sgn the motor must reach (dotted).")
    for (test, v), figs in figures.items():
        doc.group(f"{test} / {v}")
        for name, cap in figs:
            doc.figure(os.path.join(root, test, v, name), f"{test}/{v}/{name}", cap)
        doc.end_group()


def _files(doc: Document) -> None:
    """The list of output files."""
    doc.heading("Files", 2)
    doc.code("\n".join([
        "report.md, report.html   this report (the HTML embeds the figures)",
        "metrics.json             settings, runs[test][variant] = gearplay.metrics, checks (sampled_10kHz, sign_10kHz, corners, comparison), claims",
        "test1/<variant>/         trajectory.csv, events.csv, metrics.json, fig02_load_angle.png … fig08_torque.png",
        "test2/<variant>/         trajectory.csv, events.csv, metrics.json, fig09_load_angle.png … fig14_torque.png",
        f"variants: {', '.join(VARIANTS)}",
    ]))


def _realistic(doc: Document, st: Study) -> None:
    """And on a real drive? The realistic built-ins against their targets (docs/realism.md)."""
    from gearplay.apps.paper.realistic import target_rows

    doc.heading("And on a real drive? (realistic-test1 / realistic-test2)", 2)
    if st.realistic is None:
        doc.paragraph("Skipped (--quick).")
        return
    doc.paragraph("The paper's tests on the Table 2 drive with an elastic mesh (5000 N m/rad, damping ratio 0.05) and "
                  "Coulomb / static friction, seen through 2^16 / 2^18-count encoders with one sample of delay and a 0.2 ms "
                  "current loop, 10 kHz, |T_m| <= 0.4 N m: the controllers see only encoder angles (docs/realism.md). "
                  "Targets are for hybrid-smc. The pid of realistic-test1 is the built-in realistic-test1-pid: the pid "
                  "`gearplay tune` finds for the worst rms over the box at impact <= 0.1 rad/s, with its own choice of "
                  "encoder (benchmarks/tune_baseline.py, docs/tuning.md); no pid found meets that limit, and the one found pays "
                  "for slower impacts with a much larger rms, so the report also compares with realistic-test1-pid-free, the "
                  "pid tuned for the worst rms with no impact limit (benchmarks/tune_pareto.py, docs/robustness.md), which "
                  "may win on rms. The other cases' pid is its default tuning.")
    doc.table(["case", "target", "bound", "hybrid-smc", "pid", "hybrid-smc verdict"], target_rows(st.realistic))


def build_report(st: Study, figures: dict, root: str) -> Document:
    """The report :class:`~gearplay.apps.paper.report.Document`; ``figures``: (test, variant) -> [(file, caption)]."""
    from gearplay import __version__

    doc = Document("gearplay paper: reproduction of section 5 of Mohammed, Al-Samarraie & Jaber (2022)")
    doc.paragraph(f"Generated by `gearplay paper` (gearplay {__version__}) in {st.seconds:.1f} s: Tests 1 and 2 over "
                  f"{st.duration:g} s" + (" (shortened with --duration; the paper runs 100 s)" if st.duration != PAPER_DURATION else "")
                  + (", **--quick**: no 10 kHz, sign or corner runs" if st.quick else "") + ". "
                  "Paper: A. M. Mohammed, S. A. Al-Samarraie, A. A. Jaber, \"Design of a Robust Controller for a Gearbox "
                  "Connected Two-Mass System Based on a Hybrid Model\", FME Transactions 50 (2022), doi 10.5937/fme2201079M. "
                  "Erratum IDs (E1…E21) refer to `docs/errata.md`.")
    _summary(doc, st)
    _setup(doc)
    _criteria(doc, st)
    _controllers(doc, st)
    _corners(doc, st)
    _chattering(doc, st)
    _sampled(doc, st)
    _realistic(doc, st)
    _figures(doc, figures, root)
    _files(doc)
    return doc
