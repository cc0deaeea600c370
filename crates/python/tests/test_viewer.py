"""`reppo view` / `reppo render`'s viewer.html in a real browser: Debian's chromium driven
by Playwright. The page loads with no console error, steps to later frames with the
slider, the buttons and the episode picker, and draws the UAV at the trace's pose."""

import json
import os
import shutil
import subprocess

import pytest

BIN = os.environ.get("REPPO_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "..", "target", "release", "reppo"))
UAV_RGB = (0x1F, 0x4F, 0xD6)

if os.environ.get("REPPO_SKIP_BROWSER") == "1":
    pytest.skip("REPPO_SKIP_BROWSER=1", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api")


def chromium_path():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.fail("chromium is not installed (apt-get install chromium, or REPPO_SKIP_BROWSER=1)")
    return path


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    if not os.path.exists(BIN):
        pytest.skip(f"no reppo binary at {BIN} (set REPPO_BIN)")
    out = tmp_path_factory.mktemp("render")
    subprocess.run(
        [BIN, "render", "--policy", "astar-oracle", "--scenario", "b", "--episodes", "2", "--seed", "3", "--out", str(out)],
        check=True, capture_output=True,
    )
    traces = [json.loads((out / f"trace_{k}.json").read_text()) for k in range(2)]
    return out / "viewer.html", traces


@pytest.fixture(scope="module")
def page(rendered):
    html, _ = rendered
    errors = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=chromium_path(),
            args=["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
        )
        pg = browser.new_page(viewport={"width": 1100, "height": 700})
        pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.on("pageerror", lambda e: errors.append(str(e)))
        # Any request other than the file itself means the page is not self-contained.
        requests = []
        pg.on("request", lambda r: requests.append(r.url) if not r.url.startswith("file:") else None)
        pg.goto(html.as_uri())
        pg.wait_for_function("window.reppoViewer !== undefined")
        yield pg, errors, requests
        browser.close()


def uav_pixel(pg, x, y):
    """The RGB of the world canvas at the canvas position of world point (x, y)."""
    return tuple(pg.evaluate(
        """([x, y]) => { const [cx, cy] = window.reppoViewer.toCanvas(x, y);
             const px = document.getElementById('world').getContext('2d')
               .getImageData(Math.round(cx), Math.round(cy), 1, 1).data;
             return [px[0], px[1], px[2]]; }""",
        [x, y],
    ))


def assert_drawn_at(pg, step):
    pos = step["pose"]["pos"]
    info = pg.locator("#info")
    assert float(info.get_attribute("data-x")) == pytest.approx(pos["x"], abs=1e-5)
    assert float(info.get_attribute("data-y")) == pytest.approx(pos["y"], abs=1e-5)
    # Within 3 per channel: the canvas may convert colours between colour spaces.
    got = uav_pixel(pg, pos["x"], pos["y"])
    assert all(abs(a - b) <= 3 for a, b in zip(got, UAV_RGB)), got


def test_page_loads_without_errors_or_requests(page, rendered):
    pg, errors, requests = page
    _, traces = rendered
    assert errors == []
    assert requests == []
    assert pg.locator("#episode option").count() == len(traces)
    assert int(pg.locator("#frame").get_attribute("max")) == len(traces[0]["steps"])
    assert_drawn_at(pg, traces[0]["initial"])


def test_slider_steps_to_a_later_frame_and_draws_the_uav_there(page, rendered):
    pg, errors, _ = page
    _, traces = rendered
    k = len(traces[0]["steps"]) * 2 // 3
    pg.locator("#frame").fill(str(k))  # fires the input event like a drag
    assert pg.locator("#info").get_attribute("data-frame") == str(k)
    assert_drawn_at(pg, traces[0]["steps"][k - 1])
    pg.locator("#fwd").click()
    assert_drawn_at(pg, traces[0]["steps"][k])
    assert f"step {k + 1}/" in pg.locator("#info").inner_text()
    assert errors == []


def test_episode_picker_switches_episode(page, rendered):
    pg, errors, _ = page
    _, traces = rendered
    pg.locator("#episode").select_option("1")
    n = len(traces[1]["steps"])
    assert int(pg.locator("#frame").get_attribute("max")) == n
    pg.locator("#frame").fill(str(n))
    assert_drawn_at(pg, traces[1]["steps"][-1])
    assert traces[1]["summary"]["outcome"] in pg.locator("#info").inner_text()
    assert errors == []


def test_play_advances_frames(page):
    # Regression: the pause click raced the end of the episode on a loaded machine (the
    # player stops by itself at the last frame, and a click after that plays again).
    # The check runs inside the page in one task, so no timer tick falls between the
    # state read and the click.
    pg, errors, _ = page
    pg.locator("#episode").select_option("0")
    pg.locator("#play").click()
    pg.wait_for_function("window.reppoViewer.frame >= 8")
    state = pg.evaluate("""() => {
        const b = document.getElementById("play");
        const n = Number(document.getElementById("frame").max);
        const playing = b.textContent === "pause";
        if (playing) b.click();
        return {playing, text: b.textContent, frame: window.reppoViewer.frame, n};
    }""")
    assert state["text"] == "play", state
    if not state["playing"]:
        assert state["frame"] == state["n"], f"stopped before the end: {state}"
    else:
        frame = state["frame"]
        pg.wait_for_timeout(300)
        assert pg.evaluate("window.reppoViewer.frame") == frame, "still playing after pause"
    assert errors == []
