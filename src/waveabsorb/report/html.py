"""The report as one self-contained HTML file: inline SVG figures, no script, no link out.

Tables round every number to what it means (frequencies to 4 digits, damping ratios and
gains to 3, decibels to 0.1); the full-precision numbers are in the appendix (the same
document as ``report.json``, as UTF-8 text), so that nothing the command line prints is
missing here. The appendix is collapsed (a ``<details>`` element, no script): a reader opens
it, and a printout leaves it out (the report prints in a handful of pages, not dozens).
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape
from typing import TYPE_CHECKING

from waveabsorb.report.serialize import dumps
from waveabsorb.report.serialize_report import report_document

if TYPE_CHECKING:
    from waveabsorb.report.full_report import Report

STYLE = """
body { font-family: Georgia, serif; max-width: 60em; margin: 2em auto; color: #222;
       line-height: 1.4; padding: 0 1em; }
h1, h2, h3 { font-family: Helvetica, Arial, sans-serif; }
h2 { border-bottom: 1px solid #999; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 2px 8px; text-align: right; }
th { background: #eee; }
td.text, th.text { text-align: left; }
.unstable { color: #c62828; font-weight: bold; }
.stable { color: #2e7d32; font-weight: bold; }
figure { margin: 1em 0; page-break-inside: avoid; }
figure svg { max-width: 100%; height: auto; }
figcaption { font-size: 0.9em; color: #444; }
pre { font-size: 0.75em; background: #f6f6f6; padding: 0.5em; white-space: pre-wrap; }
summary { cursor: pointer; }
@media print { h2 { page-break-before: auto; } }
"""


def rounded(value, digits: int = 3) -> str:
    """A table cell's number at ``digits`` significant digits; ``—`` for None or NaN (an
    undefined quantity), ``∞``; a bool as yes or no."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    value = float(value)
    if value != value:  # NaN: an undefined quantity (e.g. the amplitude of an unstable loop)
        return "—"
    if value in (float("inf"), float("-inf")):
        return "∞" if value > 0 else "−∞"
    return f"{value:.{digits}g}"


def table(header: list[str], rows: list[list], text_columns: int = 1) -> str:
    """An HTML table: the ``header`` escaped, the cells of ``rows`` as given (HTML already:
    a caller escapes its text); the first ``text_columns`` columns left-aligned, the rest
    right-aligned numbers."""
    head = "".join(
        f'<th class="text">{escape(h)}</th>' if i < text_columns else f"<th>{escape(h)}</th>"
        for i, h in enumerate(header)
    )
    body = ""
    for row in rows:
        cells = "".join(
            f'<td class="text">{c}</td>' if i < text_columns else f"<td>{c}</td>"
            for i, c in enumerate(row)
        )
        body += f"<tr>{cells}</tr>\n"
    return f"<table><thead><tr>{head}</tr></thead><tbody>\n{body}</tbody></table>\n"


def figure(svg: str, caption: str) -> str:
    """An inline SVG figure with its ``caption`` (escaped)."""
    return f"<figure>{svg}<figcaption>{escape(caption)}</figcaption></figure>\n"


def verdict(stable: bool, unstable: Sequence[str] = ()) -> str:
    """The word *stable* in green, or *UNSTABLE* in red naming the ``unstable`` poles."""
    if stable:
        return '<span class="stable">stable</span>'
    named = f": {escape(', '.join(unstable))}" if unstable else ""
    return f'<span class="unstable">UNSTABLE{named}</span>'


def _verdict(analysis) -> str:
    return verdict(analysis.stable, analysis.unstable)


def appendix(document, heading: str) -> str:
    """The full-precision ``document`` as JSON (UTF-8 text: "§", not "\\u00a7") under
    ``heading``, collapsed in a ``<details>`` element (no script; left out of a printout)."""
    text = dumps(document, ensure_ascii=False)
    return (
        f"<h2>{escape(heading)}</h2>\n"
        f"<details><summary>JSON, {len(text.encode()) // 1024} kB: open to read</summary>"
        f"<pre>{escape(text, quote=False)}</pre></details>\n"
    )


def page(title: str, body: str) -> str:
    """A self-contained HTML page: ``title`` as its title and first heading, :data:`STYLE`,
    then ``body``."""
    return (
        '<!doctype html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{escape(title)}</title><style>{STYLE}</style></head><body>\n"
        f"<h1>{escape(title)}</h1>\n{body}</body></html>\n"
    )


def _beam(report: Report) -> str:
    t = report.truncation
    job = report.job
    head = (
        "<h2>1. The beam and its modes</h2>\n"
        f"<p>{job.frequencies_hz.size} modes retained; at T = {job.dt:g} s, "
        f"{job.modes_above_nyquist} of them lie above the Nyquist frequency "
        f"{0.5 / job.dt:g} Hz and fold back in the sampled loop.</p>\n"
    )
    if t is None:
        rows = [[str(k + 1), rounded(f, 5)] for k, f in enumerate(job.frequencies_hz)]
        return (
            head
            + table(["mode", "FE (Hz)"], rows)
            + (
                "<p>The exact (dynamic-stiffness) model does not cover this beam's end "
                "conditions: no exact comparison.</p>\n"
            )
        )
    rows = [
        [str(k + 1), rounded(fe, 5), rounded(ex, 5), rounded(err, 2)]
        for k, (fe, ex, err) in enumerate(
            zip(t.fe_frequencies_hz, t.frequencies_hz, t.relative_error, strict=True)
        )
    ]
    return (
        head
        + table(["mode", "FE (Hz)", "exact (Hz)", "FE/exact − 1"], rows)
        + figure(report.figures["fe_exact"], "FE natural frequencies against the exact "
                 "(dynamic-stiffness) beam; the mesh's error grows with the mode number.")
    )  # fmt: skip


def _design(report: Report) -> str:
    d = report.job.design
    rows = [
        ["H∞ gain κ (N·m·s^½/rad)", rounded(d.kappa_hinf, 4)],
        ["loop gain X at the design (eq. 2.57)", rounded(d.x_opt, 3)],
        ["σ̄ of the closed-loop scattering", rounded(d.sigma_min, 3)],
        ["worst absorbed fraction at κ", rounded(d.absorbed_fraction_hinf, 3)],
        ["power-optimal gain (N·m·s^½/rad)", rounded(d.kappa_power, 4)],
        ["worst absorbed fraction at it", rounded(d.absorbed_fraction_power, 3)],
    ]
    if d.kh_beam_m is not None:  # BEAM.M's kh belongs to the FSS beam alone
        rows += [
            ["BEAM.M's kh (N·m·s^½/rad)", rounded(d.kh_beam_m, 6)],
            ["(κ − kh)/kh", f"{100 * d.kh_relative_difference:.2f} %"],
        ]
    return (
        "<h2>2. The wave design</h2>\n"
        f"<p>Root junction <b>{escape(d.junction)}</b>, {escape(d.method)} design over "
        f"{d.frequency_min_hz:g}–{d.frequency_max_hz:g} Hz ({d.points} points).</p>\n"
        + table(["quantity", "value"], rows)
        + figure(report.figures["absorbed_power"], "Fraction of the incident propagating "
                 "wave's power absorbed at the root against frequency (ideal κ s^α; flat "
                 "for a uniform beam, whose wave impedance scales with frequency as √s does).")
    )  # fmt: skip


def _approximation(report: Report) -> str:
    rows = [
        [escape(r.name), str(r.order), rounded(r.error.max_magnitude_error_db, 2),
         rounded(r.error.max_phase_error_deg, 2)]
        for r in report.approximations
    ]  # fmt: skip
    low, high = report.loop.settings.band_rad_s
    return (
        "<h2>3. The √s approximation</h2>\n"
        f"<p>Worst error against √(jω) over the band {low:g}–{high:g} rad/s.</p>\n"
        + table(["approximation", "order", "magnitude (dB)", "phase (deg)"], rows)
        + figure(report.figures["approximation_error"], "Magnitude and phase error of each "
                 "rational approximation of √s.")
        + figure(report.job.figures["approximation"], "Rational estimates of √s "
                 "(thesis Fig. 4): magnitude (dB) and phase (deg) against ω (rad/s).")
    )  # fmt: skip


def _loop(report: Report) -> str:
    update = report.loop
    s, analysis, margin = update.settings, update.analysis, update.margins
    rows = []
    for m in analysis.modes:
        bad = f"mode {m.mode}" in analysis.unstable
        zeta = rounded(m.damping_ratio)
        rows.append([
            str(m.mode), rounded(m.open_loop_frequency_hz, 4), rounded(m.frequency_hz, 4),
            rounded(m.open_loop_damping_ratio),
            f'<span class="unstable">{zeta}</span>' if bad else zeta,
            "yes" if m.mode in update.folded_modes else "",
        ])  # fmt: skip
    forced = update.forced
    reduction = (
        rounded(forced.reduction_db, 3) if forced.stable else "— (unstable: no steady state)"
    )
    sweep = update.sweep
    limit = ("≥ " if sweep.all_stable else "") + rounded(sweep.max_stable_gain)
    return (
        "<h2>4. The closed loop</h2>\n"
        f"<p>Law <b>{escape(s.law)}</b>, gain factor {s.gain:g} (1 = κ√s), cutoff "
        f"{s.cutoff_rad_s:g} rad/s, {len(analysis.modes)} modes, T = {s.dt:g} s, "
        f"{escape(s.approximation)} order {s.order}, plant by {escape(s.plant_discretization)}"
        f": {_verdict(analysis)}. Gain margin {rounded(margin.gain_margin_db)} dB, phase margin "
        f"{rounded(margin.phase_margin_deg)} deg; largest stable gain {limit}; spectral radius "
        f"{analysis.spectral_radius:.6f}.</p>\n"
        + table(["mode", "f open (Hz)", "f closed (Hz)", "ζ open", "ζ closed",
                 "above Nyquist"], rows)
        + figure(report.figures["pole_map"], "Closed-loop poles in the z-plane with the unit "
                 "circle; crosses: open-loop poles; circled: modes above Nyquist, whose "
                 "sampled poles fold back inside the circle.")
        + figure(report.figures["damping"], "Damping ratio per mode, open and closed loop.")
        + _shown(report, "loop_bode", "Sensor angle per actuator moment, open and "
                 "closed loop, up to Nyquist (dashed grey line).")
        + "<h2>5. The forced response</h2>\n"
        f"<p>0.05 N·m at {forced.frequency_hz:g} Hz: steady amplitude "
        f"{rounded(forced.amplitude_open_rad)} rad open, "
        f"{rounded(forced.amplitude_closed_rad)} rad closed; reduction {reduction} dB; peak "
        f"moment {rounded(forced.peak_moment_nm)} N·m.</p>\n"
        + _shown(report, "loop_forced", "Sensor angle θ (rad) against time (s).")
        + "<h2>6. The gain trade-off</h2>\n"
        + _shown(report, "loop_trade_off", "Mode-1 damping ratio against the gain "
                 "factor; hollow markers: unstable gains.")
    )  # fmt: skip


def _shown(report: Report, name: str, caption: str) -> str:
    """A figure of the user's loop, or where it stands when the loop is a main-job law."""
    if report.loop_is_job_law is None:
        return figure(report.figures[name], caption)
    return (f"<p>This loop is the main job's {escape(report.loop_is_job_law)} law: its "
            "figure is in section 7.</p>\n")  # fmt: skip


def _laws(report: Report) -> str:
    rows = []
    for law in report.job.laws:
        a = law.analysis
        k = a.first_elastic_mode - 1
        rows.append([
            escape(law.law), _verdict(a), rounded(a.modes[k].open_loop_damping_ratio),
            rounded(a.modes[k].damping_ratio), rounded(a.modes[k + 1].damping_ratio),
            rounded(law.forced.reduction_db) if law.forced.stable else "—",
            ("≥ " if law.sweep.all_stable else "") + rounded(law.sweep.max_stable_gain),
            rounded(law.sweep.max_stable_mode1_damping),
        ])  # fmt: skip
    svg = report.job.figures
    return (
        "<h2>7. The two laws of the thesis (the main job)</h2>\n"
        f"<p>Gain 1 (the wave-absorbing design), cutoff {report.job.cutoff_rad_s:g} rad/s, "
        f"T = {report.job.dt:g} s.</p>\n"
        + table(["law", "verdict", "ζ1 open", "ζ1 closed", "ζ2 closed", "1-Hz reduction (dB)",
                 "max stable gain", "best stable ζ1"], rows, text_columns=2)
        + figure(svg["bode"], "θ/M open and closed loop (thesis Fig. 9).")
        + figure(svg["forced_response"], "Response to BEAM.M's 1-Hz disturbance "
                 "(thesis Fig. 10); an unstable loop is drawn red.")
        + figure(svg["gain_sweep"], "Mode-1 damping against the gain factor.")
    )  # fmt: skip


FIGURE_NOTES = [
    ["Fig. 4 (√s estimates)", "Oustaloup order 6 and eq. 2.67 (section 3)",
     "eq. 2.67 is not scaled: its magnitude is far below √s; BEAM.M's gain factor absorbs "
     "that. The project scales its approximation to √ω at the band centre."],
    ["Fig. 9 (Bode, 100 Hz)", "section 7",
     "the project samples the plant by zero-order hold (exact for a sampled loop) and "
     "scales √s; BEAM.M uses Tustin, which warps frequencies towards Nyquist, and eq. 2.67 "
     "unscaled ('waveabsorb loop --convention thesis' reproduces its choices)."],
    ["Fig. 10 (1-Hz response)", "section 7",
     "same record (20/f s); the derivative loop is unstable through mode 2 at gain 1 in this "
     "model, which the thesis reports only as mode-2 excitation in the lab."],
]  # fmt: skip


def _thesis(report: Report) -> str:
    if report.experiment is None:
        if not report.builtin:
            return ""
        return ("<h2>8. Beside the thesis (built-in FSS beam)</h2>\n<p>The emulated lab "
                "experiment (Tables 3–5) is not part of <code>waveabsorb run</code>; "
                "<code>waveabsorb report</code> and <code>waveabsorb experiment</code> "
                "run it.</p>\n")  # fmt: skip
    e = report.experiment
    p = e.published
    free = [[f"mode {row.mode}", rounded(row.frequency_hz, 4), rounded(pub.frequency_hz, 3),
             rounded(row.damping_ratio), rounded(pub.damping_ratio)]
            for row, pub in zip(e.free_decay.rows, p.free_decay, strict=False)]  # fmt: skip
    emulated = {row.law: row for row in e.initial_condition.rows}
    initial = [[escape(pub.law), rounded(emulated[pub.law].frequency_hz, 4),
                rounded(pub.frequency_hz, 3), rounded(emulated[pub.law].damping_ratio),
                rounded(pub.damping_ratio)]
               for pub in p.initial_condition if pub.law in emulated]  # fmt: skip
    measured = {row.law: row for row in e.forced.rows}
    ratios = {a.law: a for a in e.forced.amplitudes}
    forced = [[escape(pub.law),
               rounded(ratios[pub.law].amplitude_ratio) if pub.law in ratios else "—",
               rounded(pub.amplitude_ratio), rounded(measured[pub.law].reduction_db),
               rounded(pub.reduction_db)]
              for pub in p.forced if pub.law in measured]  # fmt: skip
    f1 = e.forced.frequency_hz
    return (
        "<h2>8. Beside the thesis (built-in FSS beam)</h2>\n"
        + table(["thesis", "here", "why they differ"], FIGURE_NOTES, text_columns=3)
        + f"<h3>Table 3: free decay</h3><p>{escape(p.sources.free_decay)}.</p>\n"
        + table(["mode", "f here (Hz)", "f thesis (Hz)", "ζ here", "ζ thesis"], free)
        + f"<h3>Table 4: initial condition</h3><p>{escape(p.sources.initial_condition)}; "
        f"gain {e.initial_condition.gain:.3g} for both laws.</p>\n"
        + table(["law", "f here (Hz)", "f thesis (Hz)", "ζ here", "ζ thesis"], initial)
        + f"<h3>Table 5: forced response</h3><p>{escape(p.sources.forced)}; emulated at the "
        f"model's mode 1, {f1:.4g} Hz.</p>\n"
        + table(["law", "ratio here", "ratio thesis", "dB here", "dB thesis"], forced)
        + "<p>Why they differ: (1) the FE model is stiffer than the lab beam (mode 1 at "
        f"{e.free_decay.rows[0].frequency_hz:.4g} Hz against 0.95 Hz), which moves a literal "
        "1-Hz disturbance off the model's resonance; (2) with the published transducer "
        "constants the κ√s loop can be made only 5–7 times more damped before mode 2 goes "
        "unstable in this model, so the thesis' 'order of magnitude' is not reached at any "
        "stable gain; (3) noise, A/D resolution, hub and wheel are assumptions. The model was "
        "not tuned to match any number (docs/experiment.md).</p>\n"
    )  # fmt: skip


def _cards(report: Report) -> str:
    """Section 9: the robustness cards on the emulated rig (with the experiment only)."""
    if report.cards is None:
        return ""

    from waveabsorb.robust.card import end_text

    def end(value: float, bounded: bool) -> str:
        return end_text(value, bounded, rounded(value, 4))

    rows = [[escape(label), escape(a.name), end(a.low, a.bounded_low), end(a.high, a.bounded_high)]
            for label, card in report.cards.items() for a in card.limits]  # fmt: skip
    return (
        "<h2>9. Robustness card (emulated rig)</h2>\n<p>Along each axis, the interval around "
        "nominal on which every loop of the design set (E × [0.85, 1.05] × tip mass × "
        "[0.9, 1.1], its corners and the nominal) stays stable: the sampling clock keeps the "
        "controller's coefficients and samples the plant at T′; the computation delay is "
        "exact at any fraction of a period (waveabsorb card; docs/design.md).</p>\n"
        + table(["controller", "axis", "stable from", "stable to"], rows, text_columns=2)
        + figure(report.figures["card"], "Stable intervals of each controller along each "
                 "axis, side by side (an arrow: stable to the search edge).")
    )  # fmt: skip


def report_html(report: Report) -> str:
    """The report as HTML text (UTF-8, self-contained)."""
    return page(
        f"waveabsorb report: {report.beam_name}",
        "<p>Wave-absorbing control after Strong (1994). Every figure carries its units; the "
        "tables are rounded, the appendix holds every number in full precision.</p>\n"
        + _beam(report) + _design(report) + _approximation(report) + _loop(report)
        + _laws(report) + _thesis(report) + _cards(report)
        + appendix(report_document(report), "Appendix: every number (report.json)"),
    )  # fmt: skip
