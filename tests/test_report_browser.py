"""The HTML pages in a real browser (Debian's chromium driven by playwright).

Opens a report built from a real run (rs25-simplex through the runner) and a synthetic case with a
failing check and a critical finding, at a desktop and at a phone-sized viewport, and fails on
console errors, broken images, requests for anything outside the file, a hidden verdict, failing
check, critical finding or figure, or a page wider than the screen.  Then every kind of page the
command line writes, each generated once by its command on a small real run (verify: single-engine
--quick; greenrun: single-engine --quick, one amplitude, a short dwell; sweep: rs25-simplex, 24
samples), at 1400 and 400 px: the verdict above the fold, every image decoded, every link
resolving, a caption under every figure, no table cut and no sideways scrolling.  Screenshots go
to tmp_path.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pytest
from matplotlib.figure import Figure

from verification.checks import CaseResult, bound_check, flag_check, relative_check
from verification.report import write_report

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
VIEWPORTS = {"desktop": {"width": 1400, "height": 900}, "narrow": {"width": 400, "height": 844}}


def _need_browser():
    """Chromium and playwright, or a failure in CI (``CI`` set) / a skip with the reason elsewhere."""
    why = None
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        why = "playwright is not installed (pip install '.[test]')"
    if why is None and not (CHROMIUM.exists() or shutil.which("chromium")):
        why = f"{CHROMIUM} is missing (apt-get install -y chromium; .ci/run installs it)"
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"browser test cannot run in CI: {why}")
        pytest.skip(why)
    return str(CHROMIUM if CHROMIUM.exists() else shutil.which("chromium"))


@pytest.fixture(scope="module")
def browser():
    exe = _need_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=ARGS)
        yield b
        b.close()


def _figure(title):
    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.add_subplot()
    ax.semilogx([1, 10, 100], [0, -3, -20], label="MASV")
    ax.semilogx([1, 10, 100], [0, -3.2, -19], "--", label="Exudyn")
    ax.set_title(title)
    ax.legend()
    return fig


def _synthetic():
    case = CaseResult("synthetic faulty model", "a failing check, a critical and a warning finding")
    case.checks += [
        relative_check("V6", "pendulum mode 1 frequency", "Hz", 9.50, "full FEM", 9.41, "MASV", 0.005,
                       note="paired by MAC"),
        relative_check("V6", "load resonance", "Hz", 9.50123, "full FEM", 9.50150, "Exudyn", 0.005),
        bound_check("V8", "Bode magnitude x_a[E1-pitch]/i_c[E1-pitch], 0.1-100 Hz", "dB", 1.7, "dB", 0.5,
                    "MASV", "Exudyn linearised", signals=("x_a[E1-pitch]", "i_c[E1-pitch]"),
                    note="largest difference at 86.3 Hz, a very long note that has to wrap on a narrow "
                         "screen without making the page wider than the screen"),
        flag_check("V10", "monotone convergence", True, "with residual", "without residual"),
    ]
    case.add_finding("UNSTABLE: MASV has 1 eigenvalue(s) with positive real part, e.g. 0.31+541j rad/s "
                     "(86.1 Hz, zeta -5.7e-04)", "critical", "V8")
    case.add_finding("thrust direction of E1 points into the structure", "warning")
    case.findings.append("a plain note")
    case.add_figure("bode E1-pitch", _figure("x_a / i_c"), "V8")
    case.add_figure("V6 mode pairing", _figure("MAC"), "V6")
    case.figures["overview"] = _figure("general")
    case.provenance = {"config_sha256": "ab" * 32, "mesh_sha256": "cd" * 32}
    return case


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    from verification.cases import load_case
    from verification.runner import run_case

    real = run_case(load_case("rs25-simplex"))
    assert real.figures, "the simplex case draws figures"
    root = tmp_path_factory.mktemp("reports")
    faulty = write_report([real, _synthetic()], root / "faulty", command="masv verify (test)",
                          settings={"quick": False})
    # every check passes, but a finding is critical: the verdict must not read "ALL PASSED"
    crit = CaseResult("passing but unstable", checks=[relative_check("V2", "f_p", "Hz", 1.0, "Eq. 9", 1.0, "MASV",
                                                                     0.001)])
    crit.findings.append("UNSTABLE: MASV has 2 eigenvalue(s) with positive real part")
    unstable = write_report([crit], root / "unstable", command="masv verify (test)", settings={})
    return {"faulty": (faulty, [real, _synthetic()]), "unstable": (unstable, [crit])}


def _open(browser, path: Path, viewport):
    return _open_page(browser, path / "report.html", viewport)


def _open_page(browser, html: Path, viewport):
    page = browser.new_page(viewport=viewport)
    problems = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type in ("error", "warning")
            else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
    external = []
    page.on("request", lambda r: external.append(r.url)
            if not (r.url.startswith("file://") or r.url.startswith("data:")) else None)
    page.goto(html.as_uri())
    page.wait_for_load_state("load")
    return page, problems, external


@pytest.mark.slow
@pytest.mark.parametrize("view", list(VIEWPORTS))
def test_report_in_browser(browser, reports, view, tmp_path):
    out, results = reports["faulty"]
    vp = VIEWPORTS[view]
    page, problems, external = _open(browser, out, vp)
    try:
        # verdict first, visible without scrolling
        verdict = page.locator("#verdict .verdict-text")
        assert verdict.is_visible()
        assert verdict.inner_text().startswith("NOT ALL PASSED")
        assert verdict.bounding_box()["y"] < vp["height"]
        # the critical finding sits in the verdict block, above every case section
        crit = page.locator("#critical-findings li")
        assert crit.count() == 1 and crit.first.is_visible()
        assert "UNSTABLE" in crit.first.inner_text()
        first_case = page.locator("section.case").first.bounding_box()["y"]
        assert crit.first.bounding_box()["y"] < first_case
        # every failing check is listed (and highlighted) before the cases
        n_fail = sum(not c.passed for r in results for c in r.checks)
        assert n_fail == 2
        rows = page.locator("#failing-checks tr.failrow")
        assert rows.count() == n_fail
        for i in range(n_fail):
            assert rows.nth(i).is_visible()
            assert rows.nth(i).bounding_box()["y"] < first_case
            res = rows.nth(i).locator("td.res")           # the verdict of the row is on screen, no scrolling
            assert res.inner_text() == "FAIL"
            box = res.bounding_box()
            assert box["x"] >= 0 and box["x"] + box["width"] <= vp["width"]
        assert "pendulum mode 1 frequency" in page.locator("#failing-checks").inner_text()
        # images: all decoded, none broken, every figure visible and no wider than the screen
        broken = page.evaluate("Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                               ".map(i => i.alt)")
        assert broken == []
        names = [n for r in results for n in r.figures]
        figs = page.locator("figure.fig")
        assert figs.count() == len(names) == 7
        for name in names:
            img = page.locator(f'figure[data-figure="{name}"] img')
            img.scroll_into_view_if_needed()
            assert img.is_visible(), name
            box = img.bounding_box()
            assert box["width"] > 100 and box["x"] >= 0 and box["x"] + box["width"] <= vp["width"] + 1, name
        # a figure tied to a V-id is shown in that V-id's group, beside its checks
        grp = page.locator('figure[data-figure="bode E1-pitch"]').locator("xpath=ancestor::div[contains(@class,"
                                                                         "'vgroup')]")
        assert grp.locator(".vhead .vid").inner_text() == "V8"
        assert "Bode magnitude" in grp.locator("table.checks").inner_text()
        # folded details: settings and provenance are there but closed
        assert page.locator("details.folded").count() >= 3
        assert not page.locator("details.folded").first.evaluate("d => d.open")
        # the page never scrolls sideways (wide tables scroll inside their own box)
        assert page.evaluate("document.documentElement.scrollWidth") <= vp["width"]
        shot = tmp_path / f"report-{view}.png"
        page.screenshot(path=str(shot), full_page=True)
        print(f"screenshot: {shot}")
        assert shot.stat().st_size > 10_000
        assert problems == [] and external == []
    finally:
        page.close()


@pytest.mark.slow
def test_unstable_finding_is_never_under_an_all_passed_banner(browser, reports, tmp_path):
    out, _ = reports["unstable"]
    page, problems, external = _open(browser, out, VIEWPORTS["narrow"])
    try:
        text = page.locator("#verdict").inner_text()
        assert "ALL PASSED" not in text
        assert page.locator("#verdict .verdict-text").inner_text() == "ALL CHECKS PASSED, 1 CRITICAL FINDING"
        box = page.locator("#critical-findings")
        assert box.is_visible() and "UNSTABLE" in box.inner_text()
        assert box.bounding_box()["y"] < page.locator("section.case").first.bounding_box()["y"]
        assert "critical" in page.locator("#verdict").get_attribute("class")
        shot = tmp_path / "report-unstable-narrow.png"
        page.screenshot(path=str(shot), full_page=False)
        print(f"screenshot: {shot}")
        assert problems == [] and external == []
    finally:
        page.close()


# --------------------------------------------------------------------------- every page kind

@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """``{kind: path of its HTML page}``, each written once by its own command."""
    from verification.cli import main

    root = tmp_path_factory.mktemp("pages")
    spec = root / "sweep.toml"
    spec.write_text("[sweep]\nsamples = 24\nseed = 5\nverify_worst = 1\n[[parameter]]\nname = 'load_stiffness_scale'\n"
                    "distribution = 'uniform'\nlow = 0.05\nhigh = 3.0\n")
    runs = {"verify": (["verify", "--case", "single-engine", "--quick", "--out", str(root / "verify")],
                       root / "verify" / "report.html"),
            "greenrun": (["greenrun", "--case", "single-engine", "--quick", "--amplitudes", "2e-4",
                          "--dwell", "5,0.2,1,2,1,20", "--out", str(root / "greenrun")],
                         root / "greenrun" / "report.html"),
            "sweep": (["sweep", "--case", "rs25-simplex", "--spec", str(spec), "--workers", "1",
                       "--out", str(root / "sweep")], root / "sweep" / "sweep.html"),
            "correlate": (["correlate", "--case", "rs25-simplex", "--measured", str(_simplex_measurement(root)),
                           "--fit", "K_L", "--out", str(root / "correlate")], root / "correlate" / "report.html")}
    out = {}
    for kind, (argv, page) in runs.items():
        assert main(argv) in (0, 1), kind             # 1: a failing check is a result, still a page
        assert page.exists(), kind
        out[kind] = page
    return out


def _simplex_measurement(root: Path) -> Path:
    """``x_a/i_c`` of the simplex model (SPEC 3) with 1 % seeded noise, as a CSV with stated units."""
    from verification import correlate
    from verification.cases import load_case

    f = np.geomspace(1.0, 30.0, 120)
    H = correlate.simplex_target(*load_case("rs25-simplex").simplex).response(f, {})
    rng = np.random.default_rng(3)
    H = H * (1 + 0.01 * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)))
    path = root / "measured.csv"
    path.write_text("frequency [Hz],magnitude [m/A],phase [deg]\n"
                    + "".join(f"{a:.6g},{abs(h):.8g},{np.degrees(np.angle(h)):.6g}\n" for a, h in zip(f, H)))
    return path


#: Per page kind, how its verdict starts.
VERDICTS = {"verify": ("ALL PASSED", "NOT ALL PASSED", "ALL CHECKS PASSED"), "greenrun": ("GREEN RUN",),
            "sweep": ("OCTAVE CLAIM",), "correlate": ("FIT WITHIN THE NOISE",)}


@pytest.mark.slow
@pytest.mark.parametrize("view", list(VIEWPORTS))
@pytest.mark.parametrize("kind", list(VERDICTS))
def test_every_page_kind_reads_at_desktop_and_phone_width(browser, pages, kind, view, tmp_path):
    vp = VIEWPORTS[view]
    page, problems, external = _open_page(browser, pages[kind], vp)
    try:
        verdict = page.locator("#verdict .verdict-text")
        assert verdict.is_visible() and verdict.inner_text().startswith(VERDICTS[kind])
        box = verdict.bounding_box()
        assert box["y"] + box["height"] <= vp["height"], "the verdict is above the fold"
        assert page.locator("#verdict .summary-line").inner_text().strip()
        # every image decoded; every figure has a caption that says more than its file name
        broken = page.evaluate("Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                               ".map(i => i.alt)")
        assert broken == []
        figs = page.evaluate("Array.from(document.querySelectorAll('figure')).map(f => [f.dataset.figure || '', "
                             "(f.querySelector('figcaption') || {textContent: ''}).textContent.trim()])")
        assert figs, "the page has figures"
        for name, caption in figs:
            assert len(caption) > 40 and caption != name, (name, caption)
        # every link resolves: in-page anchors to an element of the page, nothing outside it
        hrefs = page.evaluate("Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'))")
        for h in hrefs:
            assert h.startswith("#"), h
            assert page.evaluate("id => !!document.getElementById(id)", h[1:]), h
        # nothing sideways: the page, and no table wider than its box (no column cut)
        assert page.evaluate("document.documentElement.scrollWidth") <= vp["width"]
        cut = page.evaluate("Array.from(document.querySelectorAll('.scroll')).filter(d => d.scrollWidth > "
                            "d.clientWidth + 1).map(d => d.innerText.slice(0, 60))")
        assert cut == []
        # the error and tolerance of a check are on screen at either width
        for label in ("error", "tolerance"):
            cells = page.locator(f'table.checks td[data-label="{label}"]')
            if cells.count():
                cells.first.scroll_into_view_if_needed()
                b = cells.first.bounding_box()
                assert b["x"] >= 0 and b["x"] + b["width"] <= vp["width"] + 1, label
        shot = tmp_path / f"{kind}-{view}.png"
        page.screenshot(path=str(shot), full_page=False)
        print(f"screenshot: {shot}")
        assert problems == [] and external == []
    finally:
        page.close()


@pytest.mark.slow
def test_greenrun_page_counts_only_cases_and_has_no_empty_check_box(browser, pages):
    page, _, _ = _open_page(browser, pages["greenrun"], VIEWPORTS["desktop"])
    try:
        counts = page.locator("#verdict .counts").inner_text()
        assert "1 cases passed" in counts                   # single-engine; the summary section is not a case
        assert page.locator("#overview tbody tr").count() == 1
        heads = page.locator(".vhead").all_inner_texts()
        assert not [h for h in heads if "0 checks" in h]
        assert page.locator("section.summary-section .vhead").first.inner_text().strip() == "V12 figure"
    finally:
        page.close()


# --------------------------------------------------------------------------- the docs site

#: Pages of the documentation site read in the browser: the home page, a guide page with tables,
#: the checks, and the generated CLI reference (the widest tables and code).
DOC_PAGES = ("index.html", "guide/choices/index.html", "guide/checks/index.html", "reference/cli/index.html")


@pytest.fixture(scope="module")
def docs_site(tmp_path_factory):
    pytest.importorskip("mkdocs")
    out = tmp_path_factory.mktemp("site")
    root = Path(__file__).resolve().parent.parent
    subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(out)],
                   cwd=root, check=True)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("view", list(VIEWPORTS))
@pytest.mark.parametrize("rel", DOC_PAGES)
def test_docs_pages_read_at_desktop_and_phone_width(browser, docs_site, rel, view):
    """No sideways scrolling of the page, every image decoded, every link inside the site resolving
    to a file of it, nothing loaded from elsewhere."""
    vp = VIEWPORTS[view]
    page, _, external = _open_page(browser, docs_site / rel, vp)
    try:
        assert page.evaluate("document.documentElement.scrollWidth") <= vp["width"], rel
        broken = page.evaluate("Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                               ".map(i => i.src)")
        assert broken == []
        urls = page.evaluate("Array.from(document.querySelectorAll('a[href]')).map(a => a.href)")
        for u in urls:
            parsed = urlparse(u)
            if parsed.scheme != "file":
                continue
            target = Path(unquote(parsed.path))
            assert target.exists() or (target / "index.html").exists(), (rel, u)
        assert external == []
    finally:
        page.close()
