"""The web interface on a rotor of the user's own (examples/semi_floating.toml, given on the command
line): the design page draws it, the linear page maps it and shows the modes of a clicked cell, and
the store holds its points under its own design hash."""
from __future__ import annotations

from pathlib import Path

import pytest

pytestmark = pytest.mark.browser
webdriver = pytest.importorskip("selenium.webdriver")
CHROMIUM, DRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
if not (CHROMIUM.exists() and DRIVER.exists()):
    pytest.skip("needs /usr/bin/chromium and /usr/bin/chromedriver (.ci/run installs them)", allow_module_level=True)

from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

OWN = Path(__file__).resolve().parents[2] / "examples" / "semi_floating.toml"


def test_every_linear_step_works_on_an_own_toml_rotor(tmp_path, ui_tools):
    import frbenv
    from frbenv.infra.store import EvaluationStore
    design = frbenv.load_design(OWN)
    ui = ui_tools.start_ui(tmp_path, str(OWN))
    proc, store = ui.proc, ui.store
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu", "--window-size=1400,1100"):
        opts.add_argument(arg)
    d = webdriver.Chrome(service=webdriver.ChromeService(executable_path=str(DRIVER)), options=opts)
    try:
        d.get(ui.url)
        wait = WebDriverWait(d, 180, poll_frequency=0.2).until
        wait(lambda d: d.find_elements(By.CSS_SELECTOR, "#rotor-figure .scatterlayer .trace"))
        assert design.name in d.find_element(By.ID, "design-name").text
        d.find_element(By.ID, "tab-linear").click()
        grid = d.find_element(By.ID, "map-grid")
        grid.send_keys(Keys.CONTROL, "a")
        grid.send_keys("3")
        d.find_element(By.ID, "map-run").click()
        wait(lambda d: "done" in d.find_element(By.ID, "map-status").text)
        wait(lambda d: d.find_elements(By.CSS_SELECTOR, "#map-heatmap .hm, #map-heatmap .heatmaplayer image"))
        drag = d.find_element(By.ID, "map-heatmap").find_element(By.CSS_SELECTOR, ".nsewdrag")
        ActionChains(d).move_to_element_with_offset(drag, 5, 5).click().perform()
        wait(lambda d: d.find_elements(By.ID, "modes-rows"))
    finally:
        d.quit()
        proc.terminate()
        proc.wait(30)
    with EvaluationStore(store) as st:
        recs = st.records(fidelity="linear")
    assert len(recs) == 9 and {r.design["design_hash"] for r in recs} == {design.hash}
