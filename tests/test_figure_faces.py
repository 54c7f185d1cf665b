"""The figures say what their checks judge: each curve in the check's metric, against the check's
tolerance, marked where the physics says, with a caption.  Expected values are written by hand or
from closed forms, never read back from the plotting code."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from masv import plots
from masv.margins import loop_margins
from verification import figures
from verification.paper_figures import ABOVE_FIRST_ELASTIC, fig5_dynamic_cutoff_hz
from verification.report.formatting import SEVERITY_WORDS
from verification.report.text_report import format_table


def _line(ax, label):
    return next(ln for ln in ax.get_lines() if ln.get_label() == label)


def test_v8_cross_path_is_drawn_as_a_fraction_of_the_direct_level_against_its_own_tolerance():
    f = np.geomspace(1.0, 100.0, 50)
    direct = 1e-2 / (1 + 1j * f / 10.0)                      # peak |direct| = 1e-2 m/A at low frequency
    cross_ref = 1e-4 * np.ones_like(f, dtype=complex)
    cross = cross_ref + 3e-6                                 # |difference| 3e-6 m/A: 3e-4 of the direct level
    fig = figures.response_errors(f, {"direct": (direct, direct * 10 ** (0.05 / 20))}, 0.2, 1.0, 40.0,
                                  cross={"cross": (cross_ref, cross, 1e-2)}, tol_cross=1e-3)
    ax_m, ax_p, ax_c = fig.axes
    # the cross path is not on the dB/deg panels, whose tolerance lines are +-0.2 dB and +-1 deg
    assert "cross" not in [ln.get_label() for ln in ax_m.get_lines() + ax_p.get_lines()]
    np.testing.assert_allclose(_line(ax_m, "direct").get_ydata(), 0.05, rtol=1e-9)
    assert sorted(ln.get_ydata()[0] for ln in ax_m.get_lines() if ln.get_linestyle() == "--") == [-0.2, 0.2]
    assert sorted(ln.get_ydata()[0] for ln in ax_p.get_lines() if ln.get_linestyle() == "--") == [-1.0, 1.0]
    # the cross panel: |H - H_ref| / direct level = 3e-4 everywhere, one tolerance line at 1e-3
    np.testing.assert_allclose(_line(ax_c, "cross").get_ydata(), 3e-4, rtol=1e-9)
    assert [ln.get_ydata()[0] for ln in ax_c.get_lines() if ln.get_linestyle() == "--"] == [1e-3]
    lo, hi = ax_c.get_ylim()
    assert lo < 3e-4 < 1e-3 < hi and ax_c.get_yscale() == "log"
    cap = plots.caption_of(fig)
    assert "direct stroke response" in cap and "1e-3" in cap.replace("0.001", "1e-3")


def test_nichols_margin_points_sit_where_the_closed_form_puts_them():
    """L(s) = K / (s (s + 1)(s + 2)), K = 2: the phase crosses -180 deg at w = sqrt(2) rad/s, where
    |L| = K / 6, so the gain-margin point is at (-180 deg, 20 log10(1/3) dB)."""
    K = 2.0
    f = np.geomspace(0.01, 10.0, 4000)

    def L(fh):
        s = 2j * np.pi * np.asarray(fh)
        return K / (s * (s + 1) * (s + 2))

    mg = loop_margins(L, f)
    assert mg.phase_crossover_hz == pytest.approx(np.sqrt(2) / (2 * np.pi), rel=1e-6)
    fig = plots.nichols({"L": L(f)}, "test", {"L": mg}, f)
    ax = fig.axes[0]
    square = next(ln for ln in ax.get_lines() if ln.get_marker() == "s")
    assert square.get_xdata()[0] == pytest.approx(-180.0, abs=0.05)
    assert square.get_ydata()[0] == pytest.approx(20 * np.log10(K / 6), abs=0.01)
    diamond = next(ln for ln in ax.get_lines() if ln.get_marker() == "D")
    assert diamond.get_ydata()[0] == 0.0
    assert diamond.get_xdata()[0] == pytest.approx(-180.0 + mg.phase_margin_deg, abs=0.05)
    # frequency marks: the 1-2-5 frequencies inside 0.01-10 Hz, labelled
    labels = {t.get_text() for t in ax.texts}
    assert {"0.01 Hz", "0.1 Hz", "1 Hz", "10 Hz", "5 Hz"} <= labels
    assert "gain margin" in plots.caption_of(fig) and "phase margin" in plots.caption_of(fig)


def _conv(m):
    from masv.partition import LoadStiffnessConvergence

    fc = np.geomspace(10.0, 1000.0, 20)
    K = np.outer(1.0 + (fc / 100.0) ** 2, np.arange(1, m + 1) * 1e8)
    return LoadStiffnessConvergence(fc, 2 * K, K, np.arange(1, m + 1) * 1e8, tuple(f"A{j}" for j in range(m)), K / 2)


def test_fig6_is_small_multiples_with_one_legend_and_a_caption_defining_each_curve():
    fig = plots.ks_convergence(_conv(8))
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"A{j}" for j in range(8)]
    assert all(len(ax.get_lines()) == 4 for ax in panels)          # three curves and the limit, per actuator
    assert len(fig.legends) == 1 and len(fig.legends[0].get_texts()) == 4
    assert all(ax.get_legend() is None for ax in panels)
    cap = plots.caption_of(fig)
    for curve in plots.KS_CURVES:
        assert curve in cap
    # tick labels of one panel do not overlap (rendered extents)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(fig).draw()
    r = fig.canvas.get_renderer()
    for ax in panels:
        boxes = [t.get_window_extent(r) for t in ax.get_yticklabels() if t.get_text() and t.get_visible()]
        boxes += [t.get_window_extent(r) for t in ax.get_xticklabels() if t.get_text() and t.get_visible()]
        for i, a in enumerate(boxes):
            assert not any(a.overlaps(b) for b in boxes[i + 1:])


def test_fig5_dynamic_cutoff_lets_elastic_modes_be_dynamic():
    """The case's cutoff when it is above the first elastic mode; otherwise just above that mode:
    never a cutoff under which "dynamic modes" equals the static approximation."""
    modal = SimpleNamespace(frequencies_hz=np.array([0.0, 0.5, 41.0, 80.0]), n_rigid=2)
    assert fig5_dynamic_cutoff_hz(SimpleNamespace(modal=modal, settings=SimpleNamespace(cutoff_hz=250.0))) == 250.0
    got = fig5_dynamic_cutoff_hz(SimpleNamespace(modal=modal, settings=SimpleNamespace(cutoff_hz=25.0)))
    assert got == pytest.approx(ABOVE_FIRST_ELASTIC * 41.0) and got > 41.0


def test_the_terminal_and_the_page_use_the_same_word_for_each_severity():
    from verification.checks import CaseResult

    case = CaseResult("c")
    for sev in ("info", "warning", "critical"):
        case.add_finding(f"a {sev} statement", sev)
    text = format_table([case])
    for sev, word in SEVERITY_WORDS.items():
        assert f"{word}: a {sev} statement" in text


def test_bode_draws_a_second_curve_on_the_first_curves_phase_branch():
    """Zeros at s = -a +- j w0 against s = +a +- j w0 (mirror images): the same magnitude, and a
    phase that np.unwrap sends a whole turn apart above the notch; drawn, the two differ by their
    true phase difference, which is below 180 deg everywhere."""
    f = np.geomspace(0.1, 10.0, 2000)
    s = 2j * np.pi * f
    w0, a = 2 * np.pi * 1.0, 0.05
    lhp = (s ** 2 + 2 * a * s + w0 ** 2 + a ** 2) / (s + 1) ** 3
    rhp = (s ** 2 - 2 * a * s + w0 ** 2 + a ** 2) / (s + 1) ** 3
    raw = np.degrees(np.unwrap(np.angle(rhp)) - np.unwrap(np.angle(lhp)))
    assert np.abs(raw).max() > 300                                  # what plain unwrapping would show
    fig = plots.bode(f, {"left-half-plane zeros": lhp, "right-half-plane zeros": rhp})
    ax_p = fig.axes[1]
    y0, y1 = (ln.get_ydata() for ln in ax_p.get_lines()[:2])
    true = np.degrees(np.angle(rhp / lhp))
    np.testing.assert_allclose(y1 - y0, true, atol=1e-6)
    assert np.abs(y1 - y0).max() <= 180.0
