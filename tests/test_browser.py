"""Meshcat in a real browser: headless Chromium (Debian's ``chromium``) driven by Playwright opens
the live view of a grasp and its saved HTML replay, and the screenshots show the object.

The check counts the pixels of the object's own orange (hue within 12° of ``OBJECT_RGBA``'s,
saturated; the grey grid, the brown table and the arm are not) and, in the replay, of the
fingertip state colours; hiding the object in the page must take its count to about zero.
Screenshots go to pytest's ``tmp_path`` and to ``test-artifacts/`` in the repository root.

The tests skip when Chromium or Playwright is missing, and fail instead when
``ADAGRASP_REQUIRE_BROWSER=1`` (as ``.ci/run`` sets it).
"""

import colorsys
import io
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest
from matplotlib.colors import rgb_to_hsv
from PIL import Image

from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP
from adagrasp_drake.objects import OBJECT_RGBA
from adagrasp_drake.systems.fingertip_colors import STATE_COLORS

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
VIEWPORT = {"width": 1024, "height": 768}
CHEAP_GRASP = ["grasp", "--object", "sphere_d72", "--strategy", "force_coordination",
               "--dx-mm", "0", "--dy-mm", "0"]
OBJECT = "sphere_d72"
MIN_OBJECT_PIXELS = 300
"""At least this many orange pixels mean the object is drawn (the Φ72 sphere gives about 800 at
1024 x 768 from the default camera)."""
MAX_HIDDEN_PIXELS = 120
"""The same scene with the object hidden must stay below this (the world frame's x axis, a thin
red line drawn over the brown table, gives about 60)."""
MIN_TIP_PIXELS = 60
"""At least this many pixels of a state colour mean the fingertips wear it (five give 170-450)."""
TIMEOUT_S = 120.0


def _require_browser() -> None:
    """Skip the test when Chromium or Playwright is missing; fail if ADAGRASP_REQUIRE_BROWSER=1."""
    missing = []
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("Playwright for Python (pip install playwright)")
    if not CHROMIUM.is_file():
        missing.append(f"{CHROMIUM} (apt-get install chromium chromium-driver)")
    if missing:
        message = "the browser tests need " + " and ".join(missing)
        if os.environ.get("ADAGRASP_REQUIRE_BROWSER") == "1":
            pytest.fail(f"ADAGRASP_REQUIRE_BROWSER=1 but {message}", pytrace=False)
        pytest.skip(message)


def colour_pixels(png: bytes, rgba, min_saturation: float = 0.6) -> int:
    """How many pixels of the screenshot ``png`` have the hue of ``rgba`` (within 12°), at least
    ``min_saturation`` and a value of at least 0.2 (shaded, not black)."""
    hsv = rgb_to_hsv(np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float) / 255.0)
    hue = colorsys.rgb_to_hsv(*rgba[:3])[0]
    off = np.abs((hsv[..., 0] - hue + 0.5) % 1.0 - 0.5)
    return int(np.count_nonzero((off <= 12 / 360) & (hsv[..., 1] >= min_saturation)
                                & (hsv[..., 2] >= 0.2)))


def object_pixels(png: bytes) -> int:
    return colour_pixels(png, OBJECT_RGBA, min_saturation=0.75)


def _save(tmp_path: Path, name: str, png: bytes) -> Path:
    """Write the screenshot to ``tmp_path`` and copy it to ``test-artifacts/``."""
    path = tmp_path / name
    path.write_bytes(png)
    ARTIFACTS.mkdir(exist_ok=True)
    shutil.copy(path, ARTIFACTS / name)
    print(f"screenshot: {ARTIFACTS / name}")
    return path


@contextmanager
def _page(allowed):
    """A Chromium page whose requests are aborted unless ``allowed(url)``; yields (page, the
    list of refused URLs)."""
    from playwright.sync_api import sync_playwright

    refused = []

    def route(r):
        if allowed(r.request.url):
            r.continue_()
        else:
            refused.append(r.request.url)
            r.abort()

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            context = browser.new_context(viewport=VIEWPORT)
            context.route("**/*", route)
            yield context.new_page(), refused
        finally:
            browser.close()


def _hide_object(page) -> None:
    """Hide the object's illustration in the page (and redraw: a paused replay would not)."""
    page.evaluate(f"viewer.set_property(['drake', 'illustration', '{OBJECT}'], 'visible', false);"
                  " viewer.set_dirty()")


def _adagrasp(*argv: str) -> list[str]:
    return [sys.executable, "-m", "adagrasp_drake.cli", *argv]


@contextmanager
def _live_grasp(tmp_path: Path):
    """``adagrasp grasp --meshcat`` in a subprocess; yields the Meshcat URL it prints. Ends it
    with SIGINT (then kill) however the test ends."""
    stdout = open(tmp_path / "grasp_stdout.txt", "w")
    proc = subprocess.Popen(_adagrasp(*CHEAP_GRASP, "--meshcat"), cwd=ROOT, stdout=stdout,
                            stderr=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    reader = threading.Thread(target=lambda: [lines.put(line) for line in proc.stderr],
                              daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + TIMEOUT_S
        url, said = None, []
        while url is None:
            try:
                line = lines.get(timeout=0.5)
            except queue.Empty:
                if proc.poll() is not None:
                    pytest.fail(f"adagrasp grasp exited with {proc.returncode}: {''.join(said)}")
                if time.monotonic() > deadline:
                    pytest.fail(f"no Meshcat URL within {TIMEOUT_S} s; stderr: {''.join(said)}")
                continue
            said.append(line)
            match = re.match(r"Meshcat: (http://\S+)", line)
            url = match.group(1) if match else None
        yield url
    finally:
        stop = time.monotonic()
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        print(f"adagrasp grasp ended with code {proc.returncode} "
              f"{time.monotonic() - stop:.1f} s after SIGINT")
        reader.join(timeout=5)
        proc.stderr.close()
        stdout.close()


def _poll_screenshots(page, done, timeout: float = TIMEOUT_S) -> bytes:
    """Screenshots every 0.5 s until ``done(png)``; the last one, done or not, after ``timeout``."""
    deadline = time.monotonic() + timeout
    while True:
        png = page.screenshot()
        if done(png) or time.monotonic() > deadline:
            return png
        time.sleep(0.5)


def test_live_view_on_localhost_draws_the_object(tmp_path):
    _require_browser()
    with _live_grasp(tmp_path) as url:
        host = urlparse(url).hostname
        assert host in ("localhost", "127.0.0.1"), url
        with _page(lambda u: urlparse(u).hostname == host) as (page, refused):
            page.goto(url)
            start = time.monotonic()
            png = _poll_screenshots(page, lambda png: object_pixels(png) >= MIN_OBJECT_PIXELS)
            drawn = object_pixels(png)
            print(f"live view: {drawn} object pixels after {time.monotonic() - start:.1f} s")
            _save(tmp_path, "live_view.png", png)
            assert drawn >= MIN_OBJECT_PIXELS
            _hide_object(page)
            hidden = _poll_screenshots(page, lambda png: object_pixels(png) < MAX_HIDDEN_PIXELS,
                                       timeout=10.0)
            _save(tmp_path, "live_view_object_hidden.png", hidden)
            print(f"live view, object hidden: {object_pixels(hidden)} object pixels")
            assert object_pixels(hidden) < MAX_HIDDEN_PIXELS
            assert refused == []


def _seek(page, time_s: float) -> bytes:
    """Type ``time_s`` into the replay's time control and return a screenshot of that moment,
    taken with the controls closed (their sliders are blue)."""
    toggle = page.locator(".dg.main .close-button")
    toggle.click()
    page.locator(".dg li.cr.number", has=page.locator("span.property-name",
                                                     has_text=re.compile("^time$"))
                 ).locator("input").fill(f"{time_s:.3f}")
    page.keyboard.press("Enter")
    page.wait_for_function("t => Math.abs(viewer.animator.actions.reduce("
                           "(m, a) => Math.max(m, a.time), 0) - t) < 1e-3", arg=time_s)
    toggle.click()
    page.wait_for_timeout(200)
    return page.screenshot()


def test_grasp_replay_plays_offline_with_animation_controls_and_fingertip_colours(tmp_path):
    _require_browser()
    replay = tmp_path / "grasp.html"
    run = subprocess.run(_adagrasp(*CHEAP_GRASP, "--json", "--html", str(replay)), cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    phases = {p["name"]: p for p in json.loads(run.stdout)["phases"]}
    moments = {FREE: phases["approach"]["end"] / 2,
               CONTACT: phases["pregrasp"]["end"] - 0.05,
               GRASP: (phases["hold"]["start"] + phases["hold"]["end"]) / 2}

    with _page(lambda u: u.startswith(("file:", "data:", "blob:"))) as (page, refused):
        page.goto(replay.as_uri())
        page.wait_for_function("() => window.viewer && viewer.animator.duration > 0",
                               timeout=TIMEOUT_S * 1000)
        controls = page.evaluate("""() => {
            const title = [...document.querySelectorAll('.dg li.title')]
                .find(e => e.textContent === 'Animations');
            return title ? [...title.parentElement.querySelectorAll('li.cr .property-name')]
                .map(e => e.textContent) : [];
        }""")
        assert {"play", "pause", "reset", "time"} <= set(controls), controls
        page.locator(".dg.main .close-button").click()
        page.locator(".dg li.cr.function", has_text=re.compile("^pause$")).click()
        page.locator(".dg.main .close-button").click()

        for state, moment in moments.items():
            png = _seek(page, moment)
            _save(tmp_path, f"replay_{state}_{moment:.2f}s.png", png)
            counts = {s: colour_pixels(png, c) for s, c in STATE_COLORS.items()}
            print(f"replay at {moment:.2f} s: {object_pixels(png)} object pixels, "
                  f"fingertip colour pixels {counts}")
            assert object_pixels(png) >= MIN_OBJECT_PIXELS
            assert counts[state] >= MIN_TIP_PIXELS
            others = [s for s in (FREE, CONTACT, GRASP) if s != state]
            assert all(counts[s] < MIN_TIP_PIXELS / 2 for s in others), counts
        _hide_object(page)
        page.wait_for_timeout(300)
        hidden = page.screenshot()
        _save(tmp_path, "replay_object_hidden.png", hidden)
        print(f"replay, object hidden: {object_pixels(hidden)} object pixels")
        assert object_pixels(hidden) < MAX_HIDDEN_PIXELS
    assert refused == []
