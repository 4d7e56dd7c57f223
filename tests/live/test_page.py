"""The feedback page: state and pose as JSON, answers from the buttons and the keys, loopback
only (the browser part skips without Chromium or Playwright: tools/install_chromium.sh)."""

from __future__ import annotations

import json
import shutil
import urllib.error
import urllib.request

import pytest

from e2h.live.page import FeedbackPage, PageState


@pytest.fixture()
def page():
    state = PageState()
    state.skeleton = {"names": ["pelvis", "left_knee"], "edges": [[0, 1]]}
    server = FeedbackPage(state, "127.0.0.1", 0).start()
    yield state, server
    server.stop()


def _get(url: str):
    with urllib.request.urlopen(url, timeout=5) as reply:
        return json.loads(reply.read())


def _post(url: str, body: bytes) -> int:
    request = urllib.request.Request(url, data=body, method="POST",
                                     headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=5) as reply:
            return reply.status
    except urllib.error.HTTPError as err:
        return err.code


def test_the_page_serves_state_pose_and_takes_answers(page):
    state, server = page
    assert server.url.startswith("http://127.0.0.1:")
    state.update(attempt=3, decoded="running", probabilities={"running": 0.7, "walking": 0.3})
    state.message("running: skipped (stall: no EEG sample for 2.0 s)")
    state.pose([[0.0, 0.0, 0.9], [0.0, 0.1, 0.5]])
    got = _get(server.url + "state")
    assert got["attempt"] == 3 and got["decoded"] == "running"
    assert got["messages"] == ["running: skipped (stall: no EEG sample for 2.0 s)"]
    pose = _get(server.url + "pose")
    assert pose["index"] == 1 and pose["points"][1] == [0.0, 0.1, 0.5]
    assert pose["edges"] == [[0, 1]]
    assert _post(server.url + "respond", b'{"answer": "accept", "attempt": 3}') == 200
    assert state.responses.get(timeout=1) == ("accept", 3)
    assert _post(server.url + "respond", b'{"answer": "maybe", "attempt": 3}') == 400
    assert _post(server.url + "respond", b"not json") == 400
    assert state.responses.empty()


def test_the_page_refuses_any_address_but_loopback():
    with pytest.raises(ValueError, match="loopback only"):
        FeedbackPage(PageState(), "0.0.0.0", 0)


def test_buttons_and_keys_answer_the_attempt_in_a_browser(page, tmp_path):
    browser_path = shutil.which("chromium") or shutil.which("chromium-browser")
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright not installed")
    if browser_path is None:
        pytest.skip("no Chromium (tools/install_chromium.sh)")
    state, server = page
    state.update(phase="accept or retry?", intent="running", attempt=2, decoded="running",
                 budget_left_s=120.0, probabilities={"running": 0.8, "walking": 0.2},
                 respond="page")
    state.pose([[0.0, 0.0, 0.9], [0.05, 0.1, 0.5]])
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=browser_path,
                                    args=["--no-sandbox", "--disable-gpu"])
        try:
            tab = browser.new_page(viewport={"width": 1280, "height": 800})
            tab.goto(server.url)
            tab.wait_for_function("document.getElementById('decoded').textContent === 'running'")
            tab.click("#accept")
            assert state.responses.get(timeout=5) == ("accept", 2)
            tab.keyboard.press("r")
            assert state.responses.get(timeout=5) == ("retry", 2)
            assert "80.0 %" in tab.inner_text("#probs")
            tab.screenshot(path=str(tmp_path / "page.png"))
        finally:
            browser.close()
    assert (tmp_path / "page.png").stat().st_size > 10_000
