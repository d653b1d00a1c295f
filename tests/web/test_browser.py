"""The dashboard in a real browser: Chromium (the distribution's) driven by Playwright.

A real ``valvewatch serve`` (uvicorn) runs on 127.0.0.1 for each test and is stopped
after it. Screenshots go to the test's tmp_path, and also to the folder named by
VALVEWATCH_SCREENSHOTS (docs/img for the documentation) when that is set.
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import pytest

from valvewatch._users import hash_secret
from valvewatch.live import Store, apply_action

from .servers import ServeProcess

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]

pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).exists(), reason=f"no Chromium at {CHROMIUM} (apt-get install chromium)"
)
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")


def Server(store: Path, *extra: str) -> ServeProcess:
    """``valvewatch serve STORE`` in a child process, at a port it chose, polling each 1 s."""
    return ServeProcess(store, "--poll", "1", *extra)


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture
def server(store):
    s = Server(store)
    yield s
    s.stop()


def _context(browser, **kw):
    ctx = browser.new_context(viewport={"width": 1280, "height": 860}, **kw)
    pg = ctx.new_page()
    pg.set_default_timeout(15000)
    dialogs: list[str] = []
    errors: list[str] = []
    pg.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.dialogs = dialogs
    pg.errors = errors
    return ctx, pg


@pytest.fixture
def page(browser):
    ctx, pg = _context(browser)
    yield pg
    ctx.close()
    assert pg.errors == [], f"script errors on the page: {pg.errors}"


def shot(page, tmp_path: Path, name: str) -> Path:
    """Screenshot to tmp_path, and to $VALVEWATCH_SCREENSHOTS when set."""
    path = tmp_path / f"{name}.png"
    page.screenshot(path=str(path), full_page=True)
    extra = os.environ.get("VALVEWATCH_SCREENSHOTS")
    if extra:
        Path(extra).mkdir(parents=True, exist_ok=True)
        shutil.copy(path, Path(extra) / f"dashboard-{name}.png")
    assert path.stat().st_size > 5000
    return path


def _head_colour(page, valve: str) -> str:
    return page.eval_on_selector(
        f'.tile[data-valve="{valve}"] .head', "e => getComputedStyle(e).backgroundColor"
    )


@pytest.mark.slow
def test_fleet_page_shows_each_valve_in_its_ne107_colour(server, store, page, tmp_path):
    page.goto(server.url + "/")
    page.wait_for_selector("body[data-ready='1']")
    assert page.locator(".tile").count() == 12
    v3 = page.locator('.tile[data-valve="V003"]')
    assert v3.get_attribute("data-status") == "maintenance_required"
    assert "Maintenance required" in v3.inner_text() and "\u2692" in v3.inner_text()
    assert _head_colour(page, "V003") == "rgb(21, 101, 192)"  # blue
    assert _head_colour(page, "V002") == "rgb(208, 2, 27)"  # failure red
    assert _head_colour(page, "V004") == "rgb(245, 216, 0)"  # out of specification yellow
    assert _head_colour(page, "V005") == "rgb(240, 140, 0)"  # function check orange
    assert _head_colour(page, "V001") == "rgb(46, 158, 68)"  # good green
    # worst first: failure, function check, out of spec, maintenance, then the good ones
    order = page.eval_on_selector_all(".tile", "ts => ts.map(t => t.dataset.valve)")
    assert order[:4] == ["V002", "V005", "V004", "V003"]
    shot(page, tmp_path, "fleet")
    page.fill("#filter", "V01")
    page.wait_for_function("() => document.querySelectorAll('.tile').length === 3")
    page.fill("#filter", "")
    page.select_option("#status-filter", "maintenance_required")
    page.wait_for_function("() => document.querySelectorAll('.tile').length === 1")
    # live: an acknowledgement from elsewhere (the command line's code) shows by itself,
    # pushed by the server (the page polls only when the event stream is refused)
    page.wait_for_function("() => document.body.dataset.live === 'sse'")
    with Store(store) as s:
        apply_action(s, "V003", "ack", time.time(), by="cli")
    page.wait_for_function(
        "() => document.querySelector('.tile[data-valve=\"V003\"]').innerText"
        ".includes('acknowledged') && !document.querySelector('.tile[data-valve=\"V003\"]')"
        ".innerText.includes('unacknowledged')",
        timeout=10000,
    )
    assert page.get_attribute("body", "data-live") == "sse"


@pytest.mark.slow
def test_valve_page_chart_has_data_and_zooms(server, page, tmp_path):
    page.goto(server.url + "/valves/V003")
    page.wait_for_selector("body[data-ready='1']")
    drawn = int(page.get_attribute("#chart-score", "data-drawn"))
    assert drawn == 60  # a day's span holds all 60 windows, each its own column
    # the canvas has the score line drawn in its colour (#1f5fbf), not just axes
    blue = page.eval_on_selector(
        "#chart-score canvas",
        """c => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                  let n = 0; for (let i = 0; i < d.length; i += 4)
                    if (d[i] < 80 && d[i+1] > 60 && d[i+1] < 130 && d[i+2] > 150) n++;
                  return n; }""",
    )
    assert blue > 200
    assert "60 windows" in page.inner_text("#span-label")
    assert page.inner_text("#alarm-state") == "unacknowledged"
    # this store's windows were written without samples: the position chart says so
    page.wait_for_function("() => document.querySelector('#trace-note').textContent !== ''")
    assert page.inner_text("#trace-note").startswith("no trace stored")
    shot(page, tmp_path, "valve")
    box = page.locator("#chart-score canvas").bounding_box()
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + box["width"] * 0.90, y)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.99, y, steps=5)
    page.mouse.up()
    page.wait_for_function(
        "() => document.querySelector('#chart-score').dataset.drawn !== '60'", timeout=10000
    )
    assert int(page.get_attribute("#chart-score", "data-drawn")) < 60


OPERATOR = ("ana", "pw-Kd8Rq2Zx7Lm4Vt9B")
VIEWER = ("vic", "pw-Hs3Wn6Yc1Pf8Jq5R")


def _users_file(tmp_path: Path) -> Path:
    f = tmp_path / "users.toml"
    f.write_text(
        "".join(
            f'[[user]]\nname = "{n}"\nrole = "{role}"\n'
            f'password_hash = "{hash_secret(pw, log2_n=10)}"\n'
            for (n, pw), role in ((OPERATOR, "operator"), (VIEWER, "viewer"))
        )
    )
    return f


@pytest.mark.slow
def test_acknowledging_in_the_page_is_journaled_with_the_operators_name(browser, store, tmp_path):
    """A dashboard with users: the browser signs in (HTTP Basic), an operator's
    acknowledge and shelve reach the store under the operator's name, a viewer gets no
    buttons."""
    srv = Server(store, "--users", str(_users_file(tmp_path)))
    ctx, page = _context(
        browser, http_credentials={"username": OPERATOR[0], "password": OPERATOR[1]}
    )
    try:
        page.goto(srv.url + "/alarms")
        page.wait_for_selector("tr[data-valve='V003']")
        assert page.inner_text("#user") == "ana (operator)"
        shot(page, tmp_path, "alarms")
        page.click("tr[data-valve='V003'] button[data-action='ack']")
        page.wait_for_selector("tr[data-valve='V003'][data-state='acknowledged']")
        with Store(store) as s:
            st = s.state("V003")
            assert st is not None and st.alarm.state.value == "acknowledged"
            last = s.journal("V003")[-1]
        assert (last.event, last.to_state, last.by) == ("acknowledge", "acknowledged", "ana")
        page.select_option("#shelve-for", "8h")
        page.click("tr[data-valve='V003'] button[data-action='shelve']")
        page.wait_for_selector("tr[data-valve='V003'][data-state='shelved']")
        with Store(store) as s:
            assert s.state("V003").alarm.state.value == "shelved"
            assert s.journal("V003")[-1].by == "ana"
        assert page.errors == []
        ctx.close()
        ctx, page = _context(
            browser, http_credentials={"username": VIEWER[0], "password": VIEWER[1]}
        )
        page.goto(srv.url + "/alarms")
        page.wait_for_selector("tr[data-valve='V003']")
        assert page.inner_text("#user") == "vic (viewer)"
        assert page.locator("button[data-action]").count() == 0
        page.goto(srv.url + "/valves/V003")
        page.wait_for_selector("body[data-ready='1']")
        assert page.locator("button[data-action]").count() == 0
        assert "vic may read only" in page.inner_text("main")
        assert page.errors == []
    finally:
        ctx.close()
        srv.stop()


@pytest.mark.slow
def test_without_credentials_a_dashboard_with_users_shows_nothing(browser, store, tmp_path):
    srv = Server(store, "--users", str(_users_file(tmp_path)))
    ctx, page = _context(browser)
    try:
        # the browser is asked to sign in (401, WWW-Authenticate: Basic); headless,
        # with no one to ask, it gives up on the page
        try:
            r = page.goto(srv.url + "/")
            assert r is not None and r.status == 401
        except sync_api.Error as exc:
            assert "ERR_INVALID_AUTH_CREDENTIALS" in str(exc)
        assert page.locator(".tile").count() == 0 and "V003" not in page.content()
    finally:
        ctx.close()
        srv.stop()


@pytest.mark.slow
def test_a_bad_url_gives_a_clean_error_page(server, page, tmp_path):
    r = page.goto(server.url + "/valves/%3Cscript%3Ealert(1)")
    assert r is not None and r.status == 400
    assert "400 Bad request" in page.inner_text("h1")
    assert "'<script>alert(1)'" in page.inner_text(".error-message")
    shot(page, tmp_path, "error")
    # a name with a slash is no valve route at all: a 404 page that names the path
    r = page.goto(server.url + "/valves/%3Cscript%3Ealert(1)%3C%2Fscript%3E")
    assert r is not None and r.status == 404
    assert "<script>alert(1)</script>" in page.inner_text(".error-message")
    r = page.goto(server.url + "/valves/V999")
    assert r is not None and r.status == 404
    assert "no valve 'V999'" in page.inner_text(".error-message")
    r = page.goto(server.url + "/no/such/page")
    assert r is not None and r.status == 404 and "Traceback" not in page.content()
    assert page.dialogs == []


@pytest.mark.slow
def test_stored_text_is_shown_as_text(store, page, tmp_path):
    with Store(store) as s:
        apply_action(s, "V003", "ack", 1_797_336_100.0, by="<img src=x onerror=alert(1)>")
    srv = Server(store)
    try:
        page.goto(srv.url + "/valves/V003")
        page.wait_for_selector("body[data-ready='1']")
        assert "<img src=x onerror=alert(1)>" in page.inner_text("table.journal")
        assert page.locator("table.journal img").count() == 0
        page.goto(srv.url + "/alarms")
        page.wait_for_selector("tr[data-valve='V003']")
        assert page.locator("img").count() == 0
    finally:
        srv.stop()
    assert page.dialogs == []


@pytest.mark.slow
def test_fleet_results_directory_in_the_browser(fleet_results, page, tmp_path):
    """``serve RESULTS`` of real ``fleet`` commands: tiles, a valve's chart, no alarms."""
    import pandas as pd

    results = Path(shutil.copytree(fleet_results, tmp_path / "results"))
    summary = pd.read_parquet(results / "summary.parquet")
    srv = Server(results)
    try:
        page.goto(srv.url + "/")
        page.wait_for_selector("body[data-ready='1']")
        assert page.locator(".tile").count() == 3
        assert page.get_attribute('.tile[data-valve="V003"]', "data-status") == (
            "maintenance_required"
        )
        assert _head_colour(page, "V003") == "rgb(21, 101, 192)"  # blue
        assert _head_colour(page, "V001") == "rgb(46, 158, 68)"  # good green
        v3 = page.inner_text('.tile[data-valve="V003"]')
        fault = summary.set_index("valve").loc["V003", "diagnosis_fault"]
        assert "diagnosis" in v3 and fault.replace("_", " ") in v3 and "alarm" not in v3
        assert "2026-01-01 02:24" in v3  # the last window's end, not a time since
        assert "fleet results, read-only" in page.inner_text("h1")
        assert page.get_attribute("body", "data-read-only") == "1"
        shot(page, tmp_path, "results-fleet")
        # a new detect run (the summary replaced) is pushed to the open page
        page.wait_for_function("() => document.body.dataset.live === 'sse'")
        summary.loc[summary["valve"] == "V002", ["status", "status_code"]] = ["Failure", 1]
        summary.to_parquet(results / ".summary.tmp")
        os.replace(results / ".summary.tmp", results / "summary.parquet")
        page.wait_for_function(
            "() => document.querySelector('.tile[data-valve=\"V002\"]').dataset.status"
            " === 'failure'",
            timeout=10000,
        )
        page.goto(srv.url + "/valves/V003")
        page.wait_for_selector("body[data-ready='1']")
        windows = int(summary.set_index("valve").loc["V003", "windows"])
        assert int(page.get_attribute("#chart-score", "data-drawn")) == windows
        assert f"{windows} windows" in page.inner_text("#span-label")
        assert fault.replace("_", " ") in page.inner_text("#diagnosis")
        assert page.locator("button[data-action]").count() == 0
        shot(page, tmp_path, "results-valve")
        page.goto(srv.url + "/alarms")
        assert "has no alarms" in page.inner_text("#no-alarms")
        shot(page, tmp_path, "results-alarms")
    finally:
        srv.stop()


def _ink(page, selector: str, rgb: tuple[int, int, int]) -> int:
    """Pixels of the canvas under ``selector`` within 40 of the colour ``rgb``."""
    return page.eval_on_selector(
        selector + " canvas",
        """(c, rgb) => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                  let n = 0; for (let i = 0; i < d.length; i += 4)
                    if (Math.abs(d[i] - rgb[0]) + Math.abs(d[i+1] - rgb[1]) +
                        Math.abs(d[i+2] - rgb[2]) < 40 && d[i+3] > 200) n++;
                  return n; }""",
        list(rgb),
    )


@pytest.mark.slow
def test_valve_page_shows_the_position_trace_and_the_diagnosis(diagnosed_store, page, tmp_path):
    srv = Server(diagnosed_store)
    try:
        page.goto(srv.url + "/valves/V002")
        page.wait_for_selector("body[data-ready='1']")
        # the samples over the score chart's span (it opens just before the first window's
        # end, so the first window's first samples are left of it)
        page.wait_for_function(
            "() => Number(document.querySelector('#chart-position').dataset.samples) > 1700"
        )
        full = int(page.get_attribute("#chart-position", "data-samples"))
        assert full <= 1920  # 12 windows of 160 samples are stored
        # min/max columns: the lines are drawn
        assert int(page.get_attribute("#chart-position", "data-drawn")) > 100
        assert _ink(page, "#chart-position", (0xE0, 0x7B, 0x00)) > 200  # predicted, orange
        assert _ink(page, "#chart-position", (0x1B, 0x1F, 0x24)) > 200  # measured
        assert _ink(page, "#chart-residual", (0x7B, 0x3F, 0xB5)) > 200  # residual, purple
        # the signature (input against position) and the position histogram are drawn too
        page.wait_for_function(
            "() => Number(document.querySelector('#chart-signature').dataset.drawn) > 10"
            " && Number(document.querySelector('#chart-histogram').dataset.drawn) > 3"
        )
        assert _ink(page, "#chart-signature", (0x1F, 0x5F, 0xBF)) > 100  # the cells, blue
        fault = page.inner_text("#last-fault")
        assert "friction rose from 5.0 % to about" in fault
        assert page.inner_text("#alarm-priority") == "high"
        assert "friction rose from 5.0 %" in page.inner_text("table.journal")
        shot(page, tmp_path, "valve-diagnosis")
        # a zoom on the score chart zooms the position chart with it
        box = page.locator("#chart-score canvas").bounding_box()
        y = box["y"] + box["height"] / 2
        page.mouse.move(box["x"] + box["width"] * 0.55, y)
        page.mouse.down()
        page.mouse.move(box["x"] + box["width"] * 0.75, y, steps=5)
        page.mouse.up()
        page.wait_for_function(
            f"() => Number(document.querySelector('#chart-position').dataset.samples) < {full}",
            timeout=10000,
        )
        n = int(page.get_attribute("#chart-position", "data-samples"))
        assert 0 < n < full
        page.goto(srv.url + "/alarms")
        page.wait_for_selector("tr[data-valve='V002']")
        row = page.inner_text("tr[data-valve='V002']")
        assert "high" in row and "diagnosis: friction rose from 5.0 %" in row
        # the cause in the valve's words, what to do and since when; the detector's words
        cause = page.inner_text("tr[data-valve='V002'] .cause")
        assert cause.startswith("friction rose from 5.0 % to about") and "probability" not in cause
        assert "action: check the packing, lubricate the stem" in row
        assert "onset: " in row and "(on-delay)" in page.inner_text("tr[data-valve='V002'] .detail")
        shot(page, tmp_path, "alarms-diagnosis")
        page.goto(srv.url + "/")
        page.wait_for_selector(".tile[data-valve='V002'] .cause")
        tile = page.inner_text(".tile[data-valve='V002']")
        assert "friction rose from 5.0 % to about" in tile
        assert "check the packing, lubricate the stem" in tile and "onset" in tile
        assert page.locator(".tile[data-valve='V001'] .cause").count() == 0  # healthy
        assert page.evaluate(CUT_TEXT) == []  # the new lines are not cut either
        shot(page, tmp_path, "fleet-cause")
    finally:
        srv.stop()


#: Elements of the tiles that clip their text without an ellipsis and a tooltip.
CUT_TEXT = """() => [...document.querySelectorAll('.tile *')].filter(e => {
    const s = getComputedStyle(e);
    return s.overflow === 'hidden' && s.whiteSpace === 'nowrap'
        && !(s.textOverflow === 'ellipsis' && e.title);
}).map(e => e.className)"""

# Records, per canvas, the text of its last drawing that runs past the canvas's edges
# (canvas text is not in the page's layout, so scrollWidth does not see it cut).
CANVAS_CUT_RECORDER = """(() => {
  const C = CanvasRenderingContext2D.prototype, fill = C.fillText, clear = C.clearRect;
  C.clearRect = function (...a) { this.canvas.cutText = []; return clear.apply(this, a); };
  C.fillText = function (text, x, y, ...rest) {
    const w = this.measureText(text).width, a = this.textAlign;
    const x0 = a === "center" ? x - w / 2 : a === "right" || a === "end" ? x - w : x;
    if (x0 < -0.5 || x0 + w > this.canvas.clientWidth + 0.5) {
      (this.canvas.cutText = this.canvas.cutText || []).push(String(text));
    }
    return fill.call(this, text, x, y, ...rest);
  };
})()"""
CANVAS_CUT = "() => [...document.querySelectorAll('canvas')].flatMap(c => c.cutText || [])"


@pytest.mark.slow
def test_pages_draw_before_the_stream_and_fit_a_narrow_window(server, browser, tmp_path):
    ctx, page = _context(browser)
    try:
        # at the load event, before any message of the event stream, the tiles are there
        page.goto(server.url + "/", wait_until="load")
        assert page.locator(".tile").count() == 12
        assert page.evaluate(CUT_TEXT) == []
        v2 = page.locator('.tile[data-valve="V002"]').inner_text()
        assert "signals lost since" in v2 and "Maintenance required" in v2
        page.goto(server.url + "/alarms", wait_until="load")
        assert page.locator("#alarm-rows tr").count() >= 1
    finally:
        ctx.close()
    assert page.errors == []
    ctx = browser.new_context(viewport={"width": 390, "height": 844})
    ctx.add_init_script(CANVAS_CUT_RECORDER)
    page = ctx.new_page()
    page.set_default_timeout(15000)
    try:
        for path, name in (
            ("/", "fleet-narrow"),
            ("/valves/V002", "valve-narrow"),
            ("/alarms", "alarms-narrow"),
        ):
            page.goto(server.url + path)
            page.wait_for_selector("body[data-ready='1']")
            wide = page.evaluate("() => document.documentElement.scrollWidth - innerWidth")
            assert wide <= 1, f"{path} is {wide} px wider than a narrow window"
            if path.startswith("/valves/"):  # its charts drawn, their text inside them
                page.wait_for_function(
                    "() => [...document.querySelectorAll('.chart')].every(c => c.dataset.drawn)"
                )
            assert page.evaluate(CANVAS_CUT) == [], f"{path}: text cut at a chart's edge"
            # every alarm shows its valve in the window, not in a table scrolled beside it
            hidden = page.evaluate(
                "() => [...document.querySelectorAll('#alarm-rows a')]"
                ".filter(a => a.getBoundingClientRect().right > innerWidth).map(a => a.textContent)"
            )
            assert hidden == [], f"{path}: valves outside the window: {hidden}"
            shot(page, tmp_path, name)
    finally:
        ctx.close()


@pytest.mark.slow
def test_the_shift_report_prints(server, page, tmp_path):
    page.goto(server.url + "/report?since=2026-12-15T04:00&until=2026-12-15T12:00")
    page.wait_for_selector("#report-status")
    assert "12 valves" in page.inner_text("#report-span")
    assert "signals lost" in page.inner_text("#report-signals")
    shot(page, tmp_path, "report")
    page.emulate_media(media="print")
    assert not page.locator("form.toolbar").is_visible()  # the form is not printed
    pdf = tmp_path / "report.pdf"
    page.pdf(path=str(pdf))
    assert pdf.read_bytes()[:4] == b"%PDF"


def _bluish(page, selector: str) -> int:
    """Pixels of the canvas under ``selector`` drawn in a blue (the OP-PV plot's cells)."""
    return page.eval_on_selector(
        selector + " canvas",
        """c => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                  let n = 0; for (let i = 0; i < d.length; i += 4)
                    if (d[i+2] - d[i] > 60 && d[i+3] > 200) n++;
                  return n; }""",
    )


@pytest.mark.slow
def test_a_loop_page_draws_its_op_pv_plot_and_trend(loop_results, page, tmp_path):
    """``serve RESULTS`` of ``fleet loop-check``: the fleet page's loops in the order of
    the results, and the first loop's page with its trend and OP-PV plot drawn."""
    import pandas as pd

    from valvewatch.fleet import loop_order, loops_path, read_loop_trace

    order = loop_order(pd.read_parquet(loops_path(loop_results)))["loop"].tolist()
    srv = Server(loop_results)
    try:
        page.goto(srv.url + "/")
        page.wait_for_selector("#loops")
        rows = page.eval_on_selector_all("#loops tbody tr", "rs => rs.map(r => r.dataset.loop)")
        assert rows[: len(order)] == order and rows[-1] == "BROKEN"
        assert (
            page.eval_on_selector(
                f'tr[data-loop="{order[0]}"] .verdict', "e => getComputedStyle(e).backgroundColor"
            )
            == "rgb(208, 2, 27)"
        )  # stiction red
        shot(page, tmp_path, "results-loops")
        page.click(f'a[href="/loops/{order[0]}"]')
        page.wait_for_selector("body[data-ready='1']")
        stored = len(read_loop_trace(loop_results, order[0]).frame)
        for chart in ("#chart-op", "#chart-pv"):
            assert 0 < int(page.get_attribute(chart, "data-drawn")) <= stored
        assert _ink(page, "#chart-op", (0x1F, 0x77, 0xB4)) > 500  # the OP's line
        assert _ink(page, "#chart-pv", (0xD6, 0x27, 0x28)) > 500  # the PV's line
        assert _ink(page, "#chart-pv", (0x2C, 0xA0, 0x2C)) > 100  # the SP's dashes
        assert int(page.get_attribute("#chart-op-pv", "data-drawn")) > 50  # cells of its path
        assert _bluish(page, "#chart-op-pv") > 2000
        assert "stiction" in page.inner_text("#loop-verdict")
        assert page.locator("#methods tbody tr").count() == 4
        shot(page, tmp_path, "results-loop")
        # a drag across the OP's trend zooms both trends
        span = {c: float(page.get_attribute(c, "data-span")) for c in ("#chart-op", "#chart-pv")}
        box = page.locator("#chart-op canvas").bounding_box()
        y = box["y"] + box["height"] / 2
        page.mouse.move(box["x"] + 100, y)
        page.mouse.down()
        page.mouse.move(box["x"] + 300, y, steps=5)
        page.mouse.up()
        page.wait_for_function(
            "s => Number(document.querySelector('#chart-pv').dataset.span) < s",
            arg=span["#chart-pv"],
        )
        for chart, before in span.items():
            assert float(page.get_attribute(chart, "data-span")) < 0.4 * before, chart
        assert _ink(page, "#chart-op", (0x1F, 0x77, 0xB4)) > 500
        page.dblclick("#chart-op canvas")
        assert float(page.get_attribute("#chart-op", "data-span")) == span["#chart-op"]
    finally:
        srv.stop()
