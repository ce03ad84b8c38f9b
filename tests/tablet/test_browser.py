"""End to end in a real headless browser (Debian's chromium and chromedriver, Selenium
downloads nothing): the tablet page of the ACANTO workflow (thesis §1, §7.6) on a
10-inch tablet, portrait and landscape: text >= 18 px, touch targets >= 48 px, WCAG AA
contrast; tap a destination, the walker moves and reaches it, the arrival is announced;
a screenshot is kept under out/test-artifacts/tablet/."""

from __future__ import annotations

import math
import re
import time
from pathlib import Path as FsPath

import pytest
from tablet_helpers import make_session

CHROMIUM = FsPath("/usr/bin/chromium")
CHROMEDRIVER = FsPath("/usr/bin/chromedriver")
ARTIFACTS = FsPath(__file__).resolve().parents[2] / "out" / "test-artifacts" / "tablet"
#: A 10-inch tablet in CSS pixels (1280 x 800 at a device pixel ratio of 1.5-2).
LANDSCAPE, PORTRAIT = (1280, 800), (800, 1280)

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is not installed "
                                                              "(apt-get install chromium chromium-driver)")]

#: Every visible element with its own text, its computed font size and colours, and every button's box.
MEASURE_JS = """
const out = {texts: [], buttons: [], labels: []};
for (const el of document.querySelectorAll('body *')) {
  if (el.closest('svg')) continue;
  const own = Array.from(el.childNodes).some(n => n.nodeType === 3 && n.textContent.trim());
  const r = el.getBoundingClientRect();
  if (!own || r.width === 0 || r.height === 0) continue;
  const cs = getComputedStyle(el);
  let bg = 'rgba(0, 0, 0, 0)';
  for (let e = el; e; e = e.parentElement) {
    const c = getComputedStyle(e).backgroundColor;
    if (c !== 'rgba(0, 0, 0, 0)' && c !== 'transparent') { bg = c; break; }
  }
  out.texts.push({tag: el.tagName, id: el.id, text: el.textContent.trim().slice(0, 30),
                  size: parseFloat(cs.fontSize), color: cs.color, bg: bg});
}
for (const b of document.querySelectorAll('button')) {
  const r = b.getBoundingClientRect();
  out.buttons.push({text: b.textContent.trim(), w: r.width, h: r.height});
}
const map = document.getElementById('map').getBoundingClientRect();
out.clipped = [];
for (const t of document.querySelectorAll('.place-label')) {
  const r = t.getBoundingClientRect();
  out.labels.push(r.height);
  if (r.left < map.left || r.right > map.right || r.top < map.top || r.bottom > map.bottom) out.clipped.push(t.textContent);
}
const controls = document.querySelector('.controls').getBoundingClientRect();
out.map = [map.left, map.top, map.right, map.bottom];
out.controls = [controls.left, controls.top, controls.right, controls.bottom];
return out;
"""


def _luminance(rgb: str) -> float:
    r, g, b = (int(v) / 255 for v in re.findall(r"[\d.]+", rgb)[:3])
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in (r, g, b)]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def contrast(fg: str, bg: str) -> float:
    """WCAG 2.1 contrast ratio of two opaque CSS ``rgb()`` colours."""
    hi, lo = sorted((_luminance(fg), _luminance(bg)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


def test_contrast_formula():
    assert contrast("rgb(0, 0, 0)", "rgb(255, 255, 255)") == pytest.approx(21.0)
    assert contrast("rgb(118, 118, 118)", "rgb(255, 255, 255)") == pytest.approx(4.54, abs=0.01)


@pytest.fixture(scope="module")
def server():
    from sharewalk.tablet.server import TabletServer

    session = make_session(speed=4.0)
    with TabletServer(session, host="127.0.0.1", port=0) as srv:
        yield srv


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-dev-shm-usage", f"--user-data-dir={tmp_path_factory.mktemp('chromium')}"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def _wait(predicate, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    return False


def _check_sizes(browser, size):
    browser.set_window_rect(width=size[0], height=size[1])
    # the inner size is what the media queries see: set it exactly
    inner = browser.execute_script("return [window.innerWidth, window.innerHeight]")
    browser.set_window_rect(width=2 * size[0] - inner[0], height=2 * size[1] - inner[1])
    assert _wait(lambda: browser.execute_script("return [window.innerWidth, window.innerHeight]") == list(size), 5)
    time.sleep(0.2)  # the resize handler rescales the map's labels
    m = browser.execute_script(MEASURE_JS)
    assert len(m["texts"]) > 10
    small = [t for t in m["texts"] if t["size"] < 18.0]
    assert not small, small
    low = [(t, round(contrast(t["color"], t["bg"]), 2)) for t in m["texts"]
           if t["bg"] != "rgba(0, 0, 0, 0)" and contrast(t["color"], t["bg"]) < 4.5]
    assert not low, low
    tiny = [b for b in m["buttons"] if b["w"] < 48 or b["h"] < 48]
    assert len(m["buttons"]) == 6 and not tiny, m["buttons"]  # five places and stop
    assert min(m["labels"]) >= 18.0, m["labels"]  # the map's place names, as drawn on screen
    assert not m["clipped"], m["clipped"]  # and inside the map
    mp, ct = m["map"], m["controls"]
    if size[0] > size[1]:
        assert mp[2] <= ct[0] + 1, (mp, ct)  # landscape: the map beside the buttons
    else:
        assert mp[3] <= ct[1] + 1, (mp, ct)  # portrait: the map above the buttons
    return m


def tap(browser, element):
    """A finger's tap (a W3C touch pointer: pointerdown and pointerup, then the click)."""
    from selenium.webdriver.common.actions import interaction
    from selenium.webdriver.common.actions.action_builder import ActionBuilder
    from selenium.webdriver.common.actions.pointer_input import PointerInput

    actions = ActionBuilder(browser, mouse=PointerInput(interaction.POINTER_TOUCH, "finger"))
    actions.pointer_action.move_to(element).pointer_down().pointer_up()
    actions.perform()


def test_the_page_fits_a_tablet_in_portrait_and_landscape(server, browser):
    browser.get(server.url())
    assert _wait(lambda: browser.execute_script("return document.body.dataset.phase") == "idle", 20)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    for size, name in ((LANDSCAPE, "landscape"), (PORTRAIT, "portrait")):
        _check_sizes(browser, size)
        assert browser.save_screenshot(str(ARTIFACTS / f"idle-{name}.png"))


def test_tap_a_destination_and_the_walker_takes_you_there(server, browser):
    from selenium.webdriver.common.by import By

    browser.set_window_rect(width=LANDSCAPE[0], height=LANDSCAPE[1])
    browser.get(server.url())
    assert _wait(lambda: browser.execute_script("return document.body.dataset.phase") in ("idle", "stopped",
                                                                                             "arrived"), 20)
    assert browser.execute_script("return document.body.dataset.connected") == "true"
    walker = browser.find_element(By.ID, "walker")
    start = (float(walker.get_attribute("data-x")), float(walker.get_attribute("data-y")))
    button = browser.find_element(By.CSS_SELECTOR, 'button.place[data-place="corner_ne"]')
    assert button.text == "Corner NE"
    tap(browser, button)
    announce = browser.find_element(By.ID, "announce")
    assert _wait(lambda: "Going to Corner NE" in announce.text, 10), announce.text
    assert button.get_attribute("aria-pressed") == "true"
    assert browser.find_element(By.ID, "path").get_attribute("points").count(",") > 20
    assert _wait(lambda: "arrived" in announce.text or announce.get_attribute("data-level") == "error", 60)
    assert announce.text == "You have arrived at Corner NE.", announce.text
    assert announce.get_attribute("aria-live") == "assertive"
    end = (float(walker.get_attribute("data-x")), float(walker.get_attribute("data-y")))
    goal = server.session.map.places["corner_ne"]
    assert math.dist(start, end) > 5.0 and math.dist(end, goal) < 1.0, (start, end)
    stats = browser.execute_script("return {states: window.sharewalk.states, lat: window.sharewalk.latencies}")
    assert stats["states"] > 20
    trail = browser.find_element(By.ID, "trail").get_attribute("points")
    assert trail.count(",") > 20  # the walk was drawn as it happened
    events = [li.text for li in browser.find_elements(By.CSS_SELECTOR, "#events li")]
    assert events[0] == "You have arrived at Corner NE." and len(events) > 1
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "arrived-landscape.png"
    assert browser.save_screenshot(str(shot)) and shot.stat().st_size > 10_000
    lat = sorted(stats["lat"])
    print(f"\npage: {stats['states']} states, latency median {1000 * lat[len(lat) // 2]:.1f} ms, "
          f"max {1000 * lat[-1]:.1f} ms; screenshot {shot}")
    # the connection gone silent (the page's clock 60 s on: no message for longer than
    # STALE_MS): Stop falls back to POST /api/command, and the walker is released
    browser.execute_script("const now = Date.now; Date.now = () => now() + 60000;")
    tap(browser, browser.find_element(By.ID, "stop"))
    assert _wait(lambda: browser.execute_script("return window.sharewalk.stopPosts") == 1, 5)
    assert _wait(lambda: announce.text.startswith(("Stopped", "The walker is released")), 10), announce.text
    assert server.session.guidance.io.released
