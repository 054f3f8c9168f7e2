"""The playground in a real headless browser (Debian's chromium and
chromium-driver, driven by Selenium): load the page, wait for the first
image, change the filter and see the image change, drag the camera, use
the keyboard, split the view, and save a screenshot.

TEXKIT_BIN names the texkit binary; TEXKIT_TEST_OUT the folder for the
screenshot (default target/test-output).
"""

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import Select, WebDriverWait

ROOT = Path(__file__).resolve().parents[4]


def binary():
    b = os.environ.get("TEXKIT_BIN") or str(ROOT / "target" / "debug" / "texkit")
    assert os.path.isfile(b), f"the texkit binary is not built: {b}"
    return b


@pytest.fixture(scope="module")
def server():
    p = subprocess.Popen([binary(), "serve", "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = p.stdout.readline()
    assert "http://" in line, line
    url = line.split("http://")[1].strip().rstrip("/")
    yield "http://" + url
    p.kill()
    p.wait()


@pytest.fixture(scope="module")
def browser():
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_path = shutil.which("chromedriver") or "/usr/lib/chromium/chromedriver"
    assert chromium and os.path.exists(driver_path), "install chromium and chromium-driver (test.sh does)"
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,900"):
        options.add_argument(arg)
    d = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    d.set_page_load_timeout(60)
    yield d
    d.quit()


def image_data(d, which="image-a"):
    """The shown image's pixels as a data URL."""
    return d.execute_script(
        """const img = document.getElementById(arguments[0]);
           const c = document.createElement('canvas');
           c.width = img.naturalWidth; c.height = img.naturalHeight;
           c.getContext('2d').drawImage(img, 0, 0);
           return c.toDataURL();""",
        which,
    )


def wait_ready(d, after_seq=0, which="image-a", timeout=120):
    def ready(drv):
        e = drv.find_element(By.ID, which)
        s = e.get_attribute("data-state")
        seq = int(e.get_attribute("data-seq") or 0)
        return s == "ready" and seq > after_seq and seq
    return WebDriverWait(d, timeout, poll_frequency=0.1).until(ready)


def test_playground(server, browser):
    d = browser
    d.get(server + "/")
    assert "texkit playground" in d.title
    seq = wait_ready(d)
    Select(d.find_element(By.ID, "scene")).select_by_visible_text("sphere_pole")
    seq = wait_ready(d, seq)
    width = d.find_element(By.ID, "width")
    width.clear()
    width.send_keys("240", Keys.TAB)
    seq = wait_ready(d, seq)
    Select(d.find_element(By.ID, "filter")).select_by_visible_text("nearest")
    seq = wait_ready(d, seq)
    nearest = image_data(d)
    Select(d.find_element(By.ID, "filter")).select_by_visible_text("ewa")
    seq = wait_ready(d, seq)
    ewa = image_data(d)
    assert nearest != ewa, "changing the filter from nearest to ewa changed nothing"
    # One footprint a 2 x 2 quad instead of each pixel's own.
    Select(d.find_element(By.ID, "derivatives")).select_by_visible_text("quad")
    seq = wait_ready(d, seq)
    assert image_data(d) != ewa, "quad derivatives changed nothing"
    Select(d.find_element(By.ID, "derivatives")).select_by_visible_text("exact")
    seq = wait_ready(d, seq)
    assert image_data(d) == ewa, "exact derivatives are the scene's default"
    status = d.find_element(By.ID, "status").text
    assert "Rendered in" in status, status

    # Drag the camera: previews while dragging, then the full image.
    view = d.find_element(By.ID, "view")
    ActionChains(d).move_to_element(view).click_and_hold().move_by_offset(60, 15).move_by_offset(40, 10).release().perform()
    seq = wait_ready(d, seq)
    dragged = image_data(d)
    assert dragged != ewa, "dragging did not move the camera"

    # The keyboard alone: focus the view, orbit with an arrow key.
    view.send_keys(Keys.ARROW_LEFT)
    seq = wait_ready(d, seq)
    assert image_data(d) != dragged

    # Split view: the right half renders with its own filter.
    d.find_element(By.ID, "split").click()
    Select(d.find_element(By.ID, "filter_b")).select_by_visible_text("nearest")
    seq = wait_ready(d, seq)
    wait_ready(d, 0, which="image-b")
    assert d.find_element(By.ID, "divider").is_displayed()
    # Each half is labelled with what it shows; convolve is on both sides.
    assert d.find_element(By.ID, "label-a").text.startswith("left: ewa")
    assert d.find_element(By.ID, "label-b").text.startswith("right: nearest")
    assert "convolve" in [o.text for o in Select(d.find_element(By.ID, "filter_b")).options]

    # A width beyond the server's limit is clamped, and the page says so.
    # (clear() is a change of its own, to the auto width: wait for the
    # render of the typed width.)
    width.clear()
    width.send_keys("5000", Keys.TAB)
    WebDriverWait(d, 120, poll_frequency=0.1).until(
        lambda drv: drv.execute_script(
            "const i = document.getElementById('image-a'); return i.dataset.state === 'ready' && i.naturalWidth === 1024"
        )
    )
    note = d.find_element(By.ID, "note")
    assert note.is_displayed() and "1024" in note.text, note.text
    # Empty fields show the scene's own values: sphere_pole has no wood,
    # relief_wall's relief steps and wood_pyramid's ring width are numbers.
    assert d.find_element(By.ID, "ring_width").get_attribute("placeholder") == "not in this scene"
    # (Back to a small single image first: renders at 1024 take long.)
    seq = int(d.find_element(By.ID, "image-a").get_attribute("data-seq"))
    d.find_element(By.ID, "split").click()
    width.clear()
    width.send_keys("120", Keys.TAB)
    WebDriverWait(d, 120, poll_frequency=0.1).until(
        lambda drv: drv.execute_script(
            "const i = document.getElementById('image-a'); return i.dataset.state === 'ready' && i.naturalWidth === 120"
        )
    )
    seq = int(d.find_element(By.ID, "image-a").get_attribute("data-seq"))
    for scene, field, textured in (("relief_wall", "linear", True), ("wood_pyramid", "ring_width", False)):
        Select(d.find_element(By.ID, "scene")).select_by_visible_text(scene)
        seq = wait_ready(d, seq)
        hint = d.find_element(By.ID, field).get_attribute("placeholder")
        assert hint.endswith("(scene's)") and float(hint.split()[0]) > 0, (scene, hint)
        # The filter list names the scene's filter (none for a solid texture).
        own = d.find_element(By.CSS_SELECTOR, "#filter option[value='']").text
        assert (own != "scene's (none)") == textured and own.startswith("scene's ("), (scene, own)
    # The page has a favicon (no 404 in the console).
    assert d.find_element(By.CSS_SELECTOR, "link[rel=icon]")

    out = Path(os.environ.get("TEXKIT_TEST_OUT", ROOT / "target" / "test-output"))
    out.mkdir(parents=True, exist_ok=True)
    time.sleep(0.2)
    assert d.save_screenshot(str(out / "playground.png"))
    assert (out / "playground.png").stat().st_size > 10_000

    # At 700 x 900 the image is first and inside the first viewport, shown
    # at the size it was rendered for (the auto width), not stretched.
    d.set_window_size(700, 900)
    d.get(server + "/")
    wait_ready(d)
    box = d.execute_script(
        """const r = document.getElementById('image-a').getBoundingClientRect();
           const img = document.getElementById('image-a');
           return [r.top, r.bottom, r.width, window.innerHeight, img.naturalWidth, window.devicePixelRatio];"""
    )
    top, bottom, shown, inner, natural, dpr = box
    assert 0 <= top and bottom <= inner, box
    assert abs(shown * dpr - natural) <= 1, box
