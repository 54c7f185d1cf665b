"""The pages' own verdicts and layout, read from the HTML (no browser): the Green Run's verdict is
V12's and its summary section is not a case; the sweep's is the octave claim and the worst
samples' cross-checks; every table cell carries its column's label for the stacked phone layout;
a finding's severity follows its physical size in V8's metric."""
from __future__ import annotations

import re

from matplotlib.figure import Figure

from masv.plots import captioned
from verification.checks import CaseResult, relative_check
from verification.greenrun_command import SUMMARY, page_of
from verification.report import render_html, results_to_json
from verification.sweep.report import headline


def _greenrun(passed: bool):
    case = CaseResult("ambient")
    case.checks.append(relative_check("V12", "apparent notch at 2e-4 A", "Hz", 7.43, "Exudyn", 7.43 if passed else 7.9,
                                      "MASV DF", 0.02))
    summary = CaseResult(SUMMARY, "term by term")
    summary.tables["term by term"] = {"columns": ["term", "shift Hz"], "rows": [["bearing", -2.01]]}
    fig = Figure(figsize=(3, 2))
    fig.add_subplot().plot([1, 2], [7.4, 7.3])
    summary.add_figure("notch_vs_amplitude", captioned(fig, "the apparent notch against the amplitude"), "V12")
    return [case, summary]


def test_greenrun_verdict_is_v12s_and_the_summary_is_not_a_case():
    ok = page_of(_greenrun(True), "E1-pitch", (2e-4,))
    assert ok.verdict == ("pass", "GREEN RUN: EXUDYN AND MASV AGREE (1 V12 CHECKS PASSED)")
    assert ok.summaries == (SUMMARY,) and "1 of 1 V12 checks passed" in ok.summary_line
    bad = page_of(_greenrun(False), "E1-pitch", (2e-4,))
    assert bad.verdict == ("fail", "GREEN RUN: 1 OF 1 V12 CHECKS FAILED")
    reports = _greenrun(True)
    html = render_html(reports, results_to_json(reports, command="t", settings={}), page=ok)
    assert "<h1>MASV Green Run report</h1>" in html
    assert "1 cases passed" in html and "2 cases passed" not in html
    assert re.search(r'<section class="summary-section" id="case-1">', html)
    assert html.index('id="case-1"') < html.index('id="overview"')          # the summary comes first
    assert not re.search(r'class="vhead">.*\b0 checks', html)
    assert '<span class="vid">V12</span> figure</h3>' in html
    assert "<figcaption><span class=\"vid\">V12</span> the apparent notch against the amplitude</figcaption>" in html


def test_every_table_cell_carries_its_column_label():
    reports = _greenrun(True)
    html = render_html(reports, results_to_json(reports, command="t", settings={}))
    for table in re.findall(r'<table class="(?:checks|data) stack">.*?</table>', html, flags=re.S):
        heads = re.findall(r"<th>(.*?)</th>", table)
        for row in re.findall(r"<tr[^>]*>(.*?)</tr>", table.split("</thead>")[1], flags=re.S):
            labels = re.findall(r'<td[^>]*data-label="([^"]*)"', row)
            assert labels and len(labels) == len(re.findall(r"<td", row))
            assert set(labels) <= set(heads)


def _verdict(**kw):
    v = {"band_hz": [6.0, 12.0], "band_sampled": True, "holds_strict": False, "holds": False}
    v.update(kw)
    return v


def test_sweep_headline_is_the_octave_claim_and_the_cross_checks():
    assert headline(_verdict(holds_strict=True, holds=True), {}) == ("pass", "OCTAVE CLAIM HOLDS OVER 6-12 Hz")
    assert headline(_verdict(holds=True), {}) == ("pass", "OCTAVE CLAIM HOLDS OVER ABOUT 6-12 Hz")
    assert headline(_verdict(), {}) == ("fail", "OCTAVE CLAIM DOES NOT HOLD ON THIS SWEEP")
    assert headline(_verdict(band_sampled=False), {})[0] == "error"
    cls, text = headline(_verdict(holds_strict=True, holds=True), {3: {"passed": False}, 4: {"passed": True}})
    assert cls == "fail" and text.endswith("CROSS-CHECK FAILED ON 1 WORST SAMPLE")


def test_preload_finding_is_judged_in_v8s_metric_of_each_path():
    from verification import tolerances as tol
    from verification.suite.condensation import _preload_finding

    direct = [["x_a[A]/i_c[A]", 0.01, 0.02, 1e-3]]
    small_cross = [["x_a[B]/i_c[A]", 2.97, 18.8, 0.5 * tol.V8_CROSS_OF_DIRECT]]
    res = CaseResult("c")
    _preload_finding(direct, small_cross, res)              # 3 dB on a coupling far below the direct path
    assert res.findings[-1].severity == "info" and "within V8's tolerance" in res.findings[-1].text
    _preload_finding(direct, [["x_a[B]/i_c[A]", 2.97, 18.8, 2 * tol.V8_CROSS_OF_DIRECT]], res)
    assert res.findings[-1].severity == "warning"
    _preload_finding([["x_a[A]/i_c[A]", 3.0, 19.0, 0.3]], small_cross, res)   # 3 dB on a direct stroke
    assert res.findings[-1].severity == "warning" and "larger than V8's tolerance" in res.findings[-1].text
