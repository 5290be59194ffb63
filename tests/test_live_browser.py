"""The live page in a real browser (headless Chromium, as for the report): during a
replay, the page shows the steps arriving, the Fig. 9 view and the running M_L/M_U."""

from __future__ import annotations

import io
import json
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from test_report_browser import Browser, _chromium_or_skip

sys.path.insert(0, str(Path(__file__).parent / "live"))
from live_helpers import replay_and_listen

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

_STATE_JS = """
JSON.stringify({
  steps: Number(document.getElementById('count').dataset.steps),
  latest: document.getElementById('l-step').textContent,
  ml: document.getElementById('l-ml').textContent,
  reason: document.getElementById('reason').textContent,
  status: document.getElementById('status').textContent,
  canvases: Array.from(document.querySelectorAll('canvas')).map(c => c.width)
})
"""


def test_page_shows_steps_arriving_during_a_replay(shared_data: Path, tmp_path: Path) -> None:
    chromium = _chromium_or_skip()
    trial = shared_data / "treadmill" / "treadmill_events.c3d"
    ready = threading.Event()
    result: dict[str, Any] = {}

    def on_ready(run: Any) -> None:
        result["url"] = run.page_url
        ready.set()

    def session() -> None:
        try:
            result["run"] = replay_and_listen(
                # half speed: steps keep arriving for ~24 s, however long Chromium takes
                # to start on a busy machine
                trial,
                speed=0.5,
                http_port=0,
                idle_timeout_s=4.0,
                on_ready=on_ready,
            )
        except BaseException as exc:
            result["error"] = exc
            ready.set()

    worker = threading.Thread(target=session, daemon=True)
    worker.start()
    assert ready.wait(60), "the live session did not start"
    assert "error" not in result, result.get("error")
    url = result["url"]
    assert url.startswith("http://127.0.0.1:")
    seen: list[dict[str, Any]] = []
    with Browser(chromium) as browser:
        browser.open(url)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and worker.is_alive():
            seen.append(json.loads(browser.evaluate(_STATE_JS)))
            counts_so_far = {v["steps"] for v in seen if v["steps"] > 0}
            if seen[-1]["steps"] >= 8 and len(counts_so_far) >= 3:
                break
            time.sleep(0.3)
        shot = browser.screenshot(tmp_path / "live.png")
        log = browser.log
    worker.join(timeout=60)
    assert "error" not in result, result.get("error")
    counts = [s["steps"] for s in seen]
    assert max(counts) >= 8, counts
    arriving = sorted(set(c for c in counts if c > 0))
    assert len(arriving) >= 3, f"steps did not arrive one after another: {counts}"
    last = seen[-1]
    assert last["latest"] == str(last["steps"] - 1)
    assert last["ml"] not in ("", "-")
    assert last["reason"] == "valid"
    assert "FSR" in last["status"]
    assert log.problems == [], log.problems
    external = [u for u in log.requests if not u.startswith((url, "about:", "data:"))]
    assert external == [], external
    import matplotlib.image as mpimg

    pixels = mpimg.imread(io.BytesIO(shot.read_bytes()), format="png")
    assert pixels.std() > 0.05  # the canvases are drawn
