"""The HTML report in a real browser: Debian's headless Chromium driven by Playwright.

Never downloads a browser: it uses ``/usr/bin/chromium`` (``scripts/setup.sh --test`` installs it)
and is skipped, with the reason, when that or the ``playwright`` package is absent.
Screenshots go to ``tests/output/report/``.

Also a script: ``python tests/test_report_browser.py RUN_DIR OUT_DIR [JOB_ID]`` writes
``OUT_DIR/overview.png`` and ``OUT_DIR/job.png`` of an existing run's report (how
``docs/screenshots/`` were made).
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
OUTPUT = Path(__file__).resolve().parent / "output" / "report"
VIEWPORT = {"width": 1400, "height": 900}


def _skip_reason() -> str | None:
    if not Path(CHROMIUM).is_file() and shutil.which("chromium") is None:
        return f"Debian's chromium not found at {CHROMIUM} (install: apt-get install -y chromium, or scripts/setup.sh --test)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright not installed (pip install -e '.[test]')"
    return None


def _launch(p):
    exe = CHROMIUM if Path(CHROMIUM).is_file() else shutil.which("chromium")
    return p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)


class _Page:
    """A page with its console errors, page errors, dialogs and failed requests recorded."""

    def __init__(self, browser, viewport=None):
        self.page = browser.new_page(viewport=viewport or VIEWPORT)
        self.console_errors, self.page_errors, self.dialogs, self.failed, self.external = [], [], [], [], []
        self.page.on("console", lambda m: self.console_errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.page_errors.append(str(e)))
        self.page.on("requestfailed", lambda r: self.failed.append(r.url))
        # the report must not touch the network: every request is a local file (or inline data)
        self.page.on("request", lambda r: None if r.url.startswith(("file:", "data:", "blob:"))
                     else self.external.append(r.url))

        def on_dialog(d):
            self.dialogs.append(d.message)
            d.dismiss()

        self.page.on("dialog", on_dialog)

    def open(self, path: Path):
        self.page.goto(path.resolve().as_uri(), wait_until="load")
        self.page.wait_for_function("Array.from(document.images).every(i => i.complete)")
        return self.page

    def broken_images(self) -> list[str]:
        return self.page.evaluate(
            "Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)")

    def assert_clean(self):
        assert self.console_errors == [], self.console_errors
        assert self.page_errors == [], self.page_errors
        assert self.dialogs == [], f"a dialog opened (injected script ran?): {self.dialogs}"
        assert self.failed == [], f"failed requests: {self.failed}"
        assert self.external == [], f"non-local requests: {self.external}"


@pytest.fixture(scope="module")
def browser_report(tmp_path_factory):
    reason = _skip_reason()
    if reason:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    from harness.report import write_report
    from test_report import make_run

    run = make_run(tmp_path_factory.mktemp("browser"))
    index = write_report(run)
    OUTPUT.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        browser = _launch(p)
        try:
            yield run, index, browser
        finally:
            browser.close()


def _column_values(page, key):
    return page.evaluate(
        """key => {
            const ths = Array.from(document.querySelectorAll('#overview-table thead th'));
            const i = ths.findIndex(th => th.dataset.key === key);
            return Array.from(document.querySelectorAll('#overview-table tbody tr'))
                .map(tr => tr.cells[i].getAttribute('data-sort'));
        }""", key)


def test_overview_loads_sorts_and_escapes(browser_report):
    from test_report import XSS_NAME, _jobs

    run, index, browser = browser_report
    pg = _Page(browser)
    page = pg.open(index)
    n_img = page.evaluate("document.images.length")
    assert n_img >= 4  # quality/time + 2 knob plots + 3 spp curves
    assert pg.broken_images() == []
    rows = page.locator("#overview-table tbody tr")
    assert rows.count() == len(_jobs())
    # the injected scene name is text in the DOM, and no dialog opened
    assert XSS_NAME in page.locator("#overview-table").inner_text()
    assert page.evaluate("document.querySelectorAll('tbody script').length") == 0

    before = page.evaluate("Array.from(document.querySelectorAll('#overview-table tbody tr')).map(r => r.dataset.job)")
    th = page.locator('#overview-table th[data-key="total.psnr"]')
    th.click()
    asc = [float(v) for v in _column_values(page, "total.psnr")]
    assert asc == sorted(asc) and asc[0] < asc[-1]
    assert th.get_attribute("aria-sort") == "ascending"
    after = page.evaluate("Array.from(document.querySelectorAll('#overview-table tbody tr')).map(r => r.dataset.job)")
    assert after != before and sorted(after) == sorted(before)
    th.click()
    desc = [float(v) for v in _column_values(page, "total.psnr")]
    assert desc == sorted(desc, reverse=True)
    # text column sorts too
    page.locator('#overview-table th[data-key="scene"]').click()
    scenes = _column_values(page, "scene")
    assert scenes == sorted(scenes, key=lambda s: s.lower()) or scenes == sorted(scenes)
    page.locator('#overview-table th[data-key="total.relmse"]').click()
    page.locator('#overview-table th[data-key="total.relmse"]').click()  # back to worst first
    page.screenshot(path=str(OUTPUT / "overview.png"), full_page=False)
    pg.assert_clean()
    page.close()


def test_job_page_flip_and_images(browser_report):
    from test_report import XSS_CFG

    run, index, browser = browser_report
    job_page = next((run / "report" / "jobs").glob("cornell-lrsm-*.html"))
    pg = _Page(browser)
    page = pg.open(job_page)
    assert pg.broken_images() == []
    assert page.evaluate("document.images.length") >= 3 + 2 + 3 + 2  # triple, flip+wipe, 3 maps, indirect pair
    img = page.locator(".flip-img")
    a = page.locator(".flip").get_attribute("data-a")
    b = page.locator(".flip").get_attribute("data-b")
    assert a != b
    assert img.get_attribute("src") == b and img.get_attribute("data-showing") == "b"
    page.locator(".flip-btn").click()
    assert img.get_attribute("src") == a and img.get_attribute("data-showing") == "a"
    assert page.locator(".flip-label").inner_text() == "reference (Mitsuba)"
    page.wait_for_function("document.querySelector('.flip-img').complete && "
                           "document.querySelector('.flip-img').naturalWidth > 0")
    page.locator(".flip-btn").click()
    assert img.get_attribute("src") == b
    img.hover()  # hovering shows the reference
    assert img.get_attribute("src") == a
    page.mouse.move(0, 0)
    assert img.get_attribute("src") == b
    # the wipe slider clips the reference overlay
    page.locator(".wipe-range").fill("20")
    assert "80%" in page.evaluate("document.querySelector('.wipe-over').style.clipPath")
    # injected config value is inert text
    assert XSS_CFG in page.locator("#config").inner_text()
    assert page.evaluate("document.querySelectorAll('#config img').length") == 0
    page.screenshot(path=str(OUTPUT / "job.png"), full_page=False)
    pg.assert_clean()
    page.close()


def test_missing_pieces_render_without_errors(browser_report):
    run, index, browser = browser_report
    pages = [p for p in (run / "report" / "jobs").glob("*.html")
             if "the job folder is missing" in p.read_text(encoding="utf-8")
             or "no artifact maps were written" in p.read_text(encoding="utf-8")]
    assert len(pages) == 2
    for path in pages:
        pg = _Page(browser)
        page = pg.open(path)
        assert pg.broken_images() == []
        assert page.locator(".notes").count() == 1
        pg.assert_clean()
        page.close()


#: Viewport of the documentation screenshots (taller than the tests': shows more of each page).
DOC_VIEWPORT = {"width": 1400, "height": 1400}


def take_screenshots(run_dir: Path, out_dir: Path, job_id: str | None = None) -> list[Path]:
    """Screenshot a run's overview and one job page (default: the best LRSM job) as PNG.

    Raises AssertionError if a page logs a console error or has an image that did not load.
    """
    from playwright.sync_api import sync_playwright

    run_dir, out_dir = Path(run_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = sorted((run_dir / "report" / "jobs").glob("*.html"))
    if job_id:
        job = next(p for p in jobs if p.stem == job_id)
    else:
        from harness.report.model import load_run

        rows = [r for r in load_run(run_dir).rows if r.get("renderer") == "lrsm" and r.get("total.relmse") is not None]
        best = min(rows, key=lambda r: r["total.relmse"]) if rows else None
        job = next((p for p in jobs if best and p.stem.startswith(str(best["job_id"]))), jobs[0])
    outs = []
    with sync_playwright() as p:
        browser = _launch(p)
        for page_path, name in ((run_dir / "index.html", "overview.png"), (job, "job.png")):
            pg = _Page(browser, DOC_VIEWPORT)
            page = pg.open(page_path)
            assert pg.broken_images() == [], pg.broken_images()
            pg.assert_clean()
            out = out_dir / name
            page.screenshot(path=str(out), full_page=False)
            outs.append(out)
            page.close()
        browser.close()
    return outs


if __name__ == "__main__":  # pragma: no cover - helper for docs/screenshots
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    for o in take_screenshots(Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3] if len(sys.argv) > 3 else None):
        print(o)
