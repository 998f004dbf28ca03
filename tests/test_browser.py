"""The report in a real browser: headless Chromium loads ``reports/`` of a tiny run from disk.

Chromium is driven through the DevTools protocol on a pipe (``--remote-debugging-pipe``: the
browser reads commands on fd 3 and writes replies/events on fd 4, NUL-terminated JSON), so no
Python package beyond the standard library is needed. The run is a copy of the shared channel
run made a git repository (so the report names a real commit), with only the report job rerun.
Checked (issue 15): the index and every page load with networking disabled, with no console
error, no failed request and every image loaded; the overview counts equal ``claims.json``; a
claim link leads to its card; a provenance panel opens and names its rule, config keys and the
commit; a table sorts by a click; page sizes; markup planted in a campaign description is shown
as text (no injected element, no script run).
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

from conftest import EVIL_DESCRIPTION, run_snakemake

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



def _git(cwd: Path, *args: str) -> str:
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True, env=env).stdout.strip()


@pytest.fixture(scope="module")
def git_run(channel_run, tmp_path_factory) -> tuple[Path, str]:
    """The shared channel run copied into a git repository, its report rebuilt there: (folder, commit)."""
    wd = tmp_path_factory.mktemp("git_run") / "wd"
    shutil.copytree(channel_run, wd, symlinks=True)
    _git(wd, "init", "-q")
    _git(wd, "add", "Snakefile", "workflow", "commaware", "config", "tiny.yaml")
    _git(wd, "commit", "-q", "-m", "tiny run")
    run_snakemake(wd, "all", "--forcerun", "report")
    return wd, _git(wd, "rev-parse", "HEAD")


class Browser:
    """One headless Chromium with one page target, networking disabled."""

    def __init__(self, profile: str) -> None:
        self.dt = DevTools(profile)
        target = self.dt.send("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.dt.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.dt.send(f"{domain}.enable", session=self.session)
        self.dt.send("Network.emulateNetworkConditions", session=self.session, offline=True, latency=0,
                     downloadThroughput=-1, uploadThroughput=-1)

    def goto(self, url: str) -> None:
        self.dt.events = [e for e in self.dt.events if e.get("method") != "Page.loadEventFired"]
        self.dt.send("Page.navigate", session=self.session, url=url)
        self.dt.wait_event("Page.loadEventFired", timeout=120)
        self.dt.drain(0.3)

    def js(self, expression: str):
        res = self.dt.send("Runtime.evaluate", session=self.session, expression=expression, returnByValue=True,
                           awaitPromise=True)
        if "exceptionDetails" in res:
            raise AssertionError(f"script failed: {res['exceptionDetails']}")
        return res["result"].get("value")

    def problems_and_requests(self):
        problems, requests = [], []
        for ev in self.dt.events:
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
        return problems, requests

    def close(self) -> None:
        self.dt.close()


# every image loaded once made eager (the pages load figures lazily)
IMAGES_JS = r"""
(async () => {
  const imgs = Array.from(document.images);
  imgs.forEach(i => { i.loading = 'eager'; });
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => { i.onload = i.onerror = r; })));
  return imgs.map(i => ({src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0}));
})()
"""
FACTS_JS = r"""
(() => JSON.stringify({
  title: document.title,
  nav: Array.from(document.querySelectorAll('nav.bar a')).map(a => a.getAttribute('href')),
  counts: Array.from(document.querySelectorAll('#overview tr[data-stage] td[data-status]')).map(td =>
      [td.closest('tr').dataset.stage, td.dataset.status, parseInt(td.dataset.count, 10),
       td.querySelector('a') ? td.querySelector('a').getAttribute('href') : null]),
  claimLinks: Array.from(document.querySelectorAll('a.claim-link')).map(a => a.getAttribute('href')),
  pwned: window.__pwned || 0,
  evilText: document.body.innerText.includes('<script>window.__pwned = 1;'),
  onerrorImgs: document.querySelectorAll('img[onerror]').length,
}))()
"""


@pytest.fixture(scope="module")
def site(git_run, tmp_path_factory):
    """Every page of the report, loaded from a copy of ``reports/`` in a folder of its own."""
    wd, commit = git_run
    out = tmp_path_factory.mktemp("browser")
    reports = out / "reports"
    shutil.copytree(wd / "reports", reports)  # a self-contained folder needs nothing beside it
    pages = [reports / "index.html", *sorted((reports / "pages").glob("*.html"))]
    b = Browser(tempfile.mkdtemp(prefix="chromium-profile-", dir=out))
    loaded = {}
    try:
        for page in pages:
            b.goto(page.as_uri())
            images = b.js(IMAGES_JS)
            loaded[page.relative_to(reports).as_posix()] = {"images": images}
        b.goto((reports / "index.html").as_uri())
        facts = json.loads(b.js(FACTS_JS))
        shot = b.dt.send("Page.captureScreenshot", session=b.session, format="png", captureBeyondViewport=False)
        shot_path = out / "index.png"
        shot_path.write_bytes(base64.b64decode(shot["data"]))
        # follow the first claim link of the index to its card
        link = facts["claimLinks"][0]
        b.goto((reports / link.split("#")[0]).as_uri() + "#" + link.split("#", 1)[1])
        target = json.loads(b.js("JSON.stringify({hash: location.hash, tag: (document.querySelector(':target') || {}).tagName,"
                                 " cls: (document.querySelector(':target') || {className: ''}).className,"
                                 " id: (document.querySelector(':target') || {}).id,"
                                 " y: (document.querySelector(':target') || {getBoundingClientRect: () => ({top: -1})})"
                                 ".getBoundingClientRect().top})"))
        # open one provenance panel that names a config key, on the channel page
        b.goto((reports / "pages" / "channel.html").as_uri())
        panel = json.loads(b.js(r"""(() => {
          const d = Array.from(document.querySelectorAll('details.prov')).find(x => x.innerHTML.includes('← config'));
          if (!d) return JSON.stringify(null);
          d.open = true;
          return JSON.stringify({visible: d.querySelector('dl').getBoundingClientRect().height > 0,
                                 rule: d.querySelector('.prov-rule code') ? d.querySelector('.prov-rule code').textContent : null,
                                 config: Array.from(d.querySelectorAll('.prov-config code')).map(c => c.textContent),
                                 commit: d.querySelector('.prov-commit code').textContent});
        })()"""))
        # sort the per-job table of the performance page by wall time, twice
        b.goto((reports / "pages" / "performance.html").as_uri())
        sorting = json.loads(b.js(r"""(() => {
          const t = document.getElementById('per-job'), th = t.querySelectorAll('th')[2];
          const col = () => Array.from(t.tBodies[0].rows).map(r => parseFloat(r.children[2].dataset.v));
          const before = col(); th.click(); const up = col(); th.click(); const down = col();
          return JSON.stringify({before, up, down, sort: th.getAttribute('aria-sort')});
        })()"""))
        problems, requests = b.problems_and_requests()
    finally:
        b.close()
    return {"reports": reports, "pages": pages, "loaded": loaded, "facts": facts, "target": target, "link": link,
            "panel": panel, "sorting": sorting, "problems": problems, "requests": requests, "shot": shot_path,
            "commit": commit, "wd": wd}


def test_every_page_loads_with_its_images(site):
    assert set(site["loaded"]) >= {"index.html", "pages/channel.html", "pages/performance.html"}
    broken = {p: [i for i in v["images"] if not i["ok"]] for p, v in site["loaded"].items()}
    assert not any(broken.values()), f"images that did not load: {broken}"
    assert site["loaded"]["pages/channel.html"]["images"], "the channel page shows no figure"


def test_no_console_errors_or_failed_requests(site):
    assert site["problems"] == [], f"console errors / exceptions / failed loads: {site['problems']}"


def test_offline_and_self_contained(site):
    remote = [u for u in site["requests"] if not u.startswith(("file:", "data:", "about:"))]
    assert not remote, f"the pages asked the network for {remote[:5]}"
    for page in site["pages"]:
        html = page.read_text(encoding="utf-8")
        refs = re.findall(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//[^"'\s>]*""", html, flags=re.I)
        assert not refs, f"{page.name}: external references: {refs[:5]}"
        assert not re.search(r"@import|url\(\s*['\"]?https?:|<link\b", html, flags=re.I), page.name


def test_page_sizes(site):
    sizes = {p.name: p.stat().st_size for p in site["pages"]}
    assert sizes["index.html"] < 300_000, sizes
    assert all(s < 1_500_000 for s in sizes.values()), sizes


def test_overview_counts_equal_claims_json(site):
    claims = json.loads((site["reports"] / "claims.json").read_text())
    counts = site["facts"]["counts"]
    assert counts, "the overview table has no counts"
    stages = {c[0] for c in counts}
    assert {"channel", "router", "fixed_path", "site_visit", "clustering"} <= stages
    for stage, status, n, href in counts:
        assert n == sum(c["stage"] == stage and c["status"] == status for c in claims), (stage, status)
        assert (href is not None) == (n > 0)
    assert sum(c[2] for c in counts) == len(claims)


def test_claim_link_leads_to_its_card(site):
    t = site["target"]
    assert t["hash"] == "#" + site["link"].split("#", 1)[1]
    assert t["tag"] == "ARTICLE" and "claim" in t["cls"].split() and f"#{t['id']}" == t["hash"], t
    assert 0 <= t["y"] < 2000, f"the card is not scrolled into view: {t}"


def test_provenance_panel_names_rule_config_and_commit(site):
    p = site["panel"]
    assert p is not None, "no provenance panel on the channel page names a config key"
    assert p["visible"]
    meta_rules = {json.loads(f.read_text()).get("rule") for f in (site["wd"] / ".snakemake" / "metadata").iterdir()
                  if f.is_file()}
    assert p["rule"] in meta_rules, p
    assert any(c.startswith("channel.") for c in p["config"]), p
    assert p["commit"] == site["commit"] and re.fullmatch(r"[0-9a-f]{40}", p["commit"])


def test_table_sorts_by_a_click(site):
    s = site["sorting"]
    assert len(s["up"]) >= 3
    assert s["up"] == sorted(s["before"]) and s["down"] == sorted(s["before"], reverse=True)
    assert s["sort"] == "descending"


def test_screenshot_saved(site):
    data = site["shot"].read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, f"{site['shot']}: {len(data)} bytes"


def test_adversarial_description_is_escaped(site):
    facts = site["facts"]
    assert facts["pwned"] == 0, "markup from a campaign description ran in the page"
    assert facts["onerrorImgs"] == 0, "an injected <img onerror> element is in the DOM"
    assert facts["evilText"], "the description is not shown as text"
    html = (site["reports"] / "index.html").read_text(encoding="utf-8")
    assert EVIL_DESCRIPTION not in html
    assert "&lt;script&gt;window.__pwned" in html
