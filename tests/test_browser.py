"""The report in a real browser: headless Chromium renders ``reports/index.html`` of a tiny run.

Chromium is driven through the DevTools protocol on a pipe (``--remote-debugging-pipe``: the
browser reads commands on fd 3 and writes replies/events on fd 4, NUL-terminated JSON), so no
Python package beyond the standard library is needed. Checked: every image loads
(``naturalWidth > 0``), no console errors or uncaught exceptions, the claims table is present,
a screenshot is saved, the page is self-contained (no http(s) references, no network request
other than ``file:``/``data:``, rendered with networking disabled) and markup planted in a
campaign description is shown as text (no injected element, no script run).
"""

from __future__ import annotations

import base64
import json
import os
import re
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

from conftest import EVIL_DESCRIPTION

CHROMIUM = os.environ.get("COMMAWARE_CHROMIUM", "/usr/bin/chromium")
pytestmark = [
    pytest.mark.workflow,
    pytest.mark.skipif(not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)),
                       reason=f"headless Chromium not found at {CHROMIUM} (Debian package 'chromium'; "
                              "CI installs it in .ci/run)"),
]
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=127.0.0.1:9",
         "--window-size=1280,2000"]


class DevTools:
    """A minimal Chrome DevTools protocol client over ``--remote-debugging-pipe``."""

    def __init__(self, user_data_dir: str) -> None:
        r_cmd, self._w_cmd = os.pipe()  # we write commands -> browser fd 3
        self._r_evt, w_evt = os.pipe()  # browser fd 4 -> we read
        self.log = open(os.path.join(user_data_dir, "chromium.log"), "wb")

        def _fds():
            os.dup2(r_cmd, 3)
            os.dup2(w_evt, 4)

        self.proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={user_data_dir}",
                                      "--remote-debugging-pipe", "about:blank"],
                                     stdin=subprocess.DEVNULL, stdout=self.log, stderr=self.log,
                                     preexec_fn=_fds, pass_fds=(3, 4))  # dup2-ed onto 3 and 4 above
        os.close(r_cmd)
        os.close(w_evt)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []

    def _read_message(self, timeout: float) -> dict | None:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self._r_evt], [], [], left)
            if not ready:
                return None
            chunk = os.read(self._r_evt, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe (see chromium.log)")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def send(self, method: str, session: str | None = None, timeout: float = 60.0, **params) -> dict:
        self._id += 1
        mid = self._id
        cmd = {"id": mid, "method": method, "params": params}
        if session:
            cmd["sessionId"] = session
        os.write(self._w_cmd, json.dumps(cmd).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            msg = self._read_message(max(deadline - time.monotonic(), 0.0))
            if msg is None:
                raise TimeoutError(f"no reply to {method} within {timeout} s")
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_event(self, method: str, timeout: float = 60.0) -> dict:
        for ev in self.events:
            if ev.get("method") == method:
                return ev
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self._read_message(deadline - time.monotonic())
            if msg is None:
                break
            self.events.append(msg)
            if msg.get("method") == method:
                return msg
        raise TimeoutError(f"no {method} event within {timeout} s")

    def drain(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            msg = self._read_message(deadline - time.monotonic())
            if msg is None:
                break
            self.events.append(msg)

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=10)
        except Exception:  # noqa: BLE001 - the browser may already be gone
            pass
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._w_cmd)
        os.close(self._r_evt)
        self.log.close()


CHECK_JS = r"""
(() => {
  const imgs = Array.from(document.images).map(i => ({src: i.src.slice(0, 40), complete: i.complete,
                                                      w: i.naturalWidth, h: i.naturalHeight}));
  const table = document.getElementById('claims-table');
  return JSON.stringify({
    title: document.title,
    images: imgs,
    claimsTable: !!table,
    claimRows: table ? table.querySelectorAll('tbody tr, tr').length : 0,
    scripts: document.scripts.length,
    pwned: window.__pwned || 0,
    evilText: document.body.innerText.includes('<script>window.__pwned = 1;'),
    onerrorImgs: document.querySelectorAll('img[onerror]').length,
  });
})()
"""


@pytest.fixture(scope="module")
def rendered(channel_run, tmp_path_factory):
    """Render the report offline; returns (page facts, console problems, request URLs, screenshot path)."""
    html = channel_run / "reports" / "index.html"
    out_dir = tmp_path_factory.mktemp("browser")
    # render a copy in a folder of its own: a self-contained page needs nothing beside it
    page = out_dir / "index.html"
    shutil.copy2(html, page)
    profile = tempfile.mkdtemp(prefix="chromium-profile-", dir=out_dir)
    dt = DevTools(profile)
    try:
        target = dt.send("Target.createTarget", url="about:blank")["targetId"]
        session = dt.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            dt.send(f"{domain}.enable", session=session)
        dt.send("Network.emulateNetworkConditions", session=session, offline=True, latency=0,
                downloadThroughput=-1, uploadThroughput=-1)
        dt.send("Page.navigate", session=session, url=page.as_uri())
        dt.wait_event("Page.loadEventFired", timeout=120)
        dt.drain(1.0)
        facts = json.loads(dt.send("Runtime.evaluate", session=session, expression=CHECK_JS,
                                   returnByValue=True)["result"]["value"])
        shot = dt.send("Page.captureScreenshot", session=session, format="png", captureBeyondViewport=False)
        shot_path = out_dir / "report.png"
        shot_path.write_bytes(base64.b64decode(shot["data"]))
        problems, requests = [], []
        for ev in dt.events:
            m, p = ev.get("method"), ev.get("params", {})
            if m == "Runtime.exceptionThrown":
                problems.append(("exception", p["exceptionDetails"].get("text"),
                                 p["exceptionDetails"].get("exception", {}).get("description")))
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                problems.append(("console", p.get("type"), [a.get("value") for a in p.get("args", [])]))
            elif m == "Log.entryAdded" and p["entry"].get("level") == "error":
                problems.append(("log", p["entry"].get("source"), p["entry"].get("text"), p["entry"].get("url")))
            elif m == "Network.requestWillBeSent":
                requests.append(p["request"]["url"])
            elif m == "Network.loadingFailed":
                problems.append(("network", p.get("errorText"), p.get("requestId")))
    finally:
        dt.close()
    return facts, problems, requests, shot_path


def test_every_image_loads(rendered):
    facts = rendered[0]
    assert facts["images"], "the report shows no image"
    broken = [i for i in facts["images"] if not i["complete"] or i["w"] <= 0]
    assert not broken, f"images that did not load: {broken}"


def test_no_console_errors(rendered):
    assert rendered[1] == [], f"console errors / exceptions / failed loads: {rendered[1]}"


def test_claims_table_present(rendered):
    facts = rendered[0]
    assert facts["claimsTable"] and facts["claimRows"] >= 2, facts


def test_screenshot_saved(rendered):
    shot = rendered[3]
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, f"screenshot {shot}: {len(data)} bytes"


def test_page_is_self_contained_and_offline(rendered, channel_run):
    html = (channel_run / "reports" / "index.html").read_text(encoding="utf-8")
    refs = re.findall(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//[^"'\s>]*""", html, flags=re.I)
    assert not refs, f"external references: {refs[:5]}"
    assert not re.search(r"@import|url\(\s*['\"]?https?:", html, flags=re.I)
    remote = [u for u in rendered[2] if not u.startswith(("file:", "data:", "about:"))]
    assert not remote, f"the page asked the network for {remote[:5]}"


def test_adversarial_description_is_escaped(rendered, channel_run):
    facts = rendered[0]
    assert facts["pwned"] == 0, "markup from a campaign description ran in the page"
    assert facts["onerrorImgs"] == 0, "an injected <img onerror> element is in the DOM"
    assert facts["evilText"], "the description is not shown as text"
    html = (channel_run / "reports" / "index.html").read_text(encoding="utf-8")
    assert EVIL_DESCRIPTION not in html
    assert "&lt;script&gt;window.__pwned" in html
