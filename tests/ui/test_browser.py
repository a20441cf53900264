"""The web interface in headless Chromium (Selenium 4): a real ``frb ui`` server, real maps and
run-ups. FRB_UI_SCREENSHOTS=1 writes docs/img/ui_<page>.png."""
from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path

import pytest


pytestmark = pytest.mark.browser

CHROMIUM, DRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
IMG = Path(__file__).resolve().parents[2] / "docs" / "img"
SHOTS = os.environ.get("FRB_UI_SCREENSHOTS") == "1"

webdriver = pytest.importorskip("selenium.webdriver")
if not (CHROMIUM.exists() and DRIVER.exists()):
    pytest.skip("needs /usr/bin/chromium and /usr/bin/chromedriver (.ci/run installs them)", allow_module_level=True)

from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402


@pytest.fixture(scope="module")
def server(tmp_path_factory, ui_tools):
    tmp = tmp_path_factory.mktemp("ui")
    ui = ui_tools.start_ui(tmp)
    yield {"proc": ui.proc, "port": ui.port, "store": ui.store, "tmp": tmp, "url": ui.url}
    if ui.proc.poll() is None:
        ui.proc.kill()
        ui.proc.wait(10)


@pytest.fixture(scope="module")
def browser(server):
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu", "--window-size=1400,1500" if SHOTS else "--window-size=1400,1100"):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=webdriver.ChromeService(executable_path=str(DRIVER)), options=opts)
    driver.get(server["url"])               # the printed URL carries the token; the page keeps it in a cookie
    yield driver
    driver.quit()


def wait(driver, cond, timeout=120, what=""):
    """Wait for ``cond``; generous timeouts (the machine is shared), the page's job list in the message."""
    try:
        return WebDriverWait(driver, timeout, poll_frequency=0.2).until(lambda d: cond(d))
    except Exception as exc:
        raise AssertionError(f"timed out waiting for {what or 'the page'}; jobs: {text_of(driver, 'jobs-table')!r}") from exc


def by_id(driver, id_):
    return driver.find_element(By.ID, id_)


def text_of(driver, id_) -> str:
    els = driver.find_elements(By.ID, id_)
    return els[0].text if els else ""


def set_value(driver, id_, value) -> None:
    el = by_id(driver, id_)
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(str(value))


def shot(driver, page: str) -> None:
    if SHOTS:
        time.sleep(1.0)
        driver.save_screenshot(str(IMG / f"ui_{page}.png"))


def test_map_click_runup_and_store(server, browser):
    d = browser
    wait(d, lambda d: d.find_elements(By.CSS_SELECTOR, "#rotor-figure .scatterlayer .trace"), what="rotor drawing")
    by_id(d, "load-baseline").click()
    wait(d, lambda d: "loaded the baseline" in text_of(d, "design-status"), what="baseline loaded")
    shot(d, "design")

    by_id(d, "tab-linear").click()
    set_value(d, "map-grid", 5)
    by_id(d, "map-run").click()
    wait(d, lambda d: "done" in text_of(d, "map-status"), timeout=180, what="map done")
    wait(d, lambda d: d.find_elements(By.CSS_SELECTOR, "#map-heatmap .hm, #map-heatmap .heatmaplayer image"),
         what="heatmap drawn")
    drag = by_id(d, "map-heatmap").find_element(By.CSS_SELECTOR, ".nsewdrag")
    ActionChains(d).move_to_element_with_offset(drag, 5, 5).click().perform()
    wait(d, lambda d: d.find_elements(By.ID, "modes-rows"), timeout=60, what="modes of the clicked cell")
    assert "picked inner" in text_of(d, "picked-point")
    assert "Hz" not in text_of(d, "modes-error")
    if SHOTS:
        by_id(d, "campbell-run").click()
        wait(d, lambda d: "done" in text_of(d, "campbell-status"), timeout=60)
        shot(d, "linear")

    by_id(d, "tab-runups").click()
    set_value(d, "runup-duration", 0.1)
    by_id(d, "runup-start").click()
    wait(d, lambda d: (by_id(d, "runup-waterfall").get_attribute("src") or "").startswith("data:image/png;base64,"),
         timeout=300, what="waterfall image")
    wait(d, lambda d: d.find_elements(By.ID, "regime-rows"), what="regime table")
    assert "krpm" not in text_of(d, "probe-error")
    rows = by_id(d, "regime-rows").find_elements(By.TAG_NAME, "tr")
    assert len(rows) >= 2
    shot(d, "runups")

    from frbenv.infra.store import EvaluationStore
    with EvaluationStore(server["store"]) as st:
        assert st.count(fidelity="linear") == 25
        assert st.count(fidelity="runup") == 1
        assert any(c.name.startswith("map-") for c in st.campaigns())
        (run,) = st.records(fidelity="runup")

    # the run as a "measured" probe record (CSV), uploaded and set beside the run (Figs. 5-6)
    from frbenv.nonlinear.result import RunUp
    from frbenv.signal.probe import write_probe
    r = RunUp.load(run.metrics["npz"])
    probe = server["tmp"] / "probe_measured.csv"
    write_probe(probe, r.t_s, r.speed_rpm, x_m=r.displacement("compressor_nose", "x"),
                y_m=r.displacement("compressor_nose", "y"))
    d.find_element(By.CSS_SELECTOR, "#probe-upload input[type=file]").send_keys(str(probe))
    wait(d, lambda d: "probe_measured" in text_of(d, "compare-a"), timeout=180, what="record listed")
    by_id(d, "compare-run").click()
    wait(d, lambda d: (by_id(d, "compare-image").get_attribute("src") or "").startswith("data:image/png;base64,"),
         timeout=180, what="side-by-side waterfalls")
    assert "similarity" in text_of(d, "compare-score")

    by_id(d, "tab-campaigns").click()
    wait(d, lambda d: "map-" in text_of(d, "camp-table"), timeout=60, what="campaign list")
    wait(d, lambda d: d.find_elements(By.CSS_SELECTOR, "#camp-figure .scatterlayer .trace"), what="convergence")
    shot(d, "campaigns")
    if SHOTS:
        by_id(d, "tab-nonlinear").click()
        by_id(d, "bif-run").click()           # Hopf points and sweeps (no branch): about 15-30 s
        wait(d, lambda d: "done" in text_of(d, "nl-status"), timeout=180, what="bifurcation diagram")
        shot(d, "nonlinear")


def test_bad_uploads_show_the_error_in_the_page(server, browser):
    d = browser
    import frbenv
    text = frbenv.load_design().to_toml()
    at = text.index("outer_clearance_m", text.index('name = "turbine_side"'))
    end = text.index("\n", at)
    bad = server["tmp"] / "bad_design.toml"
    bad.write_text(text[:at] + "outer_clearance_m = -1e-05" + text[end:])
    by_id(d, "tab-design").click()
    d.find_element(By.CSS_SELECTOR, "#design-upload input[type=file]").send_keys(str(bad))
    wait(d, lambda d: "outer_clearance_m" in text_of(d, "design-error"), timeout=60, what="field error")
    err = text_of(d, "design-error")
    assert "line " in err and "[[bearing]] #1" in err and "must be > 0" in err

    csv = server["tmp"] / "probe_bad.csv"
    csv.write_text("time_s,speed_rpm\n0,1000\n0.001,1001\n")
    by_id(d, "tab-runups").click()
    d.find_element(By.CSS_SELECTOR, "#probe-upload input[type=file]").send_keys(str(csv))
    wait(d, lambda d: "probe_bad.csv" in text_of(d, "probe-error"), timeout=60, what="probe error")


def test_save_asks_before_overwriting_and_the_cookie_keeps_the_token(server, browser):
    d = browser
    d.get(f"http://127.0.0.1:{server['port']}/")      # no ?token= now: the cookie carries it
    wait(d, lambda d: d.find_elements(By.CSS_SELECTOR, "#rotor-figure .scatterlayer .trace"), what="page again")
    target = server["tmp"] / "ui-files" / "saved.toml"
    set_value(d, "design-save-path", target)
    by_id(d, "design-save").click()
    wait(d, lambda d: "saved" in text_of(d, "design-status"), what="first save")
    first = target.read_text()
    text = by_id(d, "design-text")
    text.send_keys(Keys.CONTROL, Keys.END)
    text.send_keys("\n# edited in the page\n")
    by_id(d, "design-save").click()
    alert = wait(d, lambda d: _alert(d), what="the overwrite question")
    assert "exists" in alert.text
    alert.dismiss()                                   # no: the file stays as it was
    wait(d, lambda d: "confirm to overwrite" in text_of(d, "design-status"), what="asked")
    assert target.read_text() == first
    by_id(d, "design-save").click()
    wait(d, lambda d: _alert(d), what="the overwrite question again").accept()
    wait(d, lambda d: "saved" in text_of(d, "design-status"), what="confirmed save")
    assert target.read_text().endswith("# edited in the page\n")
    set_value(d, "design-save-path", "/etc/frb-ui-test.toml")
    by_id(d, "design-save").click()
    wait(d, lambda d: "outside the folders" in text_of(d, "design-error"), what="refused save")
    by_id(d, "job-cancel").click()
    wait(d, lambda d: "choose a queued or running job" in text_of(d, "job-cancel-status"), what="cancel answer")


def _alert(d):
    try:
        return d.switch_to.alert
    except Exception:
        return False


def test_sigterm_stops_cleanly_and_frees_the_port(server, ui_tools):
    proc, port = server["proc"], server["port"]
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(30) == 0
    assert not ui_tools.port_open(port)
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))

