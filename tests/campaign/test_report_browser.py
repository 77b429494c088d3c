"""The campaign report opened in a real browser: headless Chromium, 1400 x 900 px.

The report is built from a synthetic campaign (the stages after simulate on run files
from a known truth, as in test_stages.py: no simulation), opened from its file, and the
test fails on a console error or uncaught exception, a broken image, a link to nowhere,
a table wider than the page without its own scroll box, content running off the right
edge, or a missing section; and, printed on an A4 page (print media), on content
running off the paper.  A screenshot of the top of the page is saved in the test's
tmp folder and, when the environment variable BPMPIPE_ARTEFACTS names a folder, copied
there.

Chromium is driven over the DevTools protocol (websocket-client).  It is Debian's
``chromium`` (``make setup`` installs it when missing); without it the test fails and
says how to get it, it is not skipped.
"""

import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest
import yaml
from synthetic import campaign_config, write_synthetic_campaign
from test_stages import every_test_campaign, run_stages

from bpmpipe.campaign.layout import TEST_RESPONSES
from bpmpipe.campaign.report import SECTIONS
from conftest import DEFAULT_CONFIG

#: the responses of a campaign of UCS tests only
UCS_RESPONSES = TEST_RESPONSES["ucs"]

#: the window of the check (a laptop screen)
VIEWPORT = (1400, 900)

#: the page of the print check: A4 at 96 px per inch
PRINT_PAGE = (794, 1123)

#: longest wait for Chromium to start and for the page to load [s]
BROWSER_TIMEOUT = 60

#: flags of a headless Chromium that makes no connection of its own
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync",
                  "--disable-default-apps", "--disable-extensions", "--mute-audio",
                  "--hide-scrollbars")

#: the sections every report of a reached, validated campaign without specimen files has
#: (the synthetic campaign has no specimens, so no crack patterns)
EXPECTED_SECTIONS = [name for name in SECTIONS if name != "cracks" and not (
    name.startswith("response-") and name.removeprefix("response-") not in UCS_RESPONSES)]

#: measured in the page once it has loaded, with every <details> opened
CHECKS_JS = """
(() => {
  const page = document.documentElement;
  const out = {sections: [...document.querySelectorAll('section[id]')].map(s => s.id),
               headings: [...document.querySelectorAll('h2')].map(h => h.textContent),
               broken_images: [], bad_links: [], unboxed_tables: [], overflowing: [],
               images: document.images.length, tables: 0};
  for (const img of document.images) {
    if (!img.complete || img.naturalWidth === 0) out.broken_images.push(img.alt);
  }
  for (const a of document.querySelectorAll('a[href]')) {
    const href = a.getAttribute('href');
    if (href.startsWith('#')) {
      if (!document.getElementById(href.slice(1))) out.bad_links.push(href);
    } else {
      out.bad_links.push(href);  // the report is one self-contained page
    }
  }
  for (const d of document.querySelectorAll('details')) d.open = true;
  const width = page.clientWidth;
  for (const table of document.querySelectorAll('table')) {
    out.tables += 1;
    let box = table.parentElement, boxed = false;
    for (; box && box !== document.body; box = box.parentElement) {
      const overflow = getComputedStyle(box).overflowX;
      if (overflow === 'auto' || overflow === 'scroll') { boxed = true; break; }
    }
    const room = table.parentElement.clientWidth;
    if (!boxed && table.scrollWidth > room) {
      out.unboxed_tables.push({head: table.rows[0].textContent.slice(0, 80),
                               width: table.scrollWidth, room: room});
    }
  }
  for (const el of document.body.querySelectorAll('*')) {
    const r = el.getBoundingClientRect();
    let clipped = false;
    for (let box = el.parentElement; box && box !== document.body; box = box.parentElement) {
      if (getComputedStyle(box).overflowX !== 'visible') { clipped = true; break; }
    }
    if (!clipped && r.width > 0 && r.right > width + 1) {
      out.overflowing.push(el.tagName + ' ' + (el.id || el.className || '') + ' right ' +
                           Math.round(r.right));
    }
  }
  out.page_width = page.scrollWidth;
  out.viewport_width = width;
  return JSON.stringify(out);
})()
"""


def chromium_binary():
    """The Chromium to use: $BPMPIPE_CHROMIUM, else chromium on the PATH; fail if none."""
    found = os.environ.get("BPMPIPE_CHROMIUM") or shutil.which("chromium") \
        or shutil.which("chromium-browser")
    if not found:
        pytest.fail("no Chromium found for the browser test of the report: run `make setup` "
                    "(as root it installs Debian's chromium), or `apt-get install -y "
                    "chromium`, or set BPMPIPE_CHROMIUM to a Chromium binary")
    return found


class Page:
    """One page of a headless Chromium, driven over the DevTools protocol."""

    def __init__(self, binary, viewport=VIEWPORT):
        try:
            import websocket
        except ImportError:
            pytest.fail("the browser test needs websocket-client: pip install -e '.[test]'")
        self.profile = tempfile.mkdtemp(prefix="bpmpipe-chromium-")
        self.process = subprocess.Popen(
            [binary, *CHROMIUM_FLAGS, f"--user-data-dir={self.profile}",
             "--remote-debugging-port=0", "--remote-debugging-address=127.0.0.1",
             f"--window-size={viewport[0]},{viewport[1]}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        port_file = Path(self.profile) / "DevToolsActivePort"
        deadline = time.monotonic() + BROWSER_TIMEOUT
        while not (port_file.exists() and port_file.read_text().count("\n") >= 1):
            if self.process.poll() is not None or time.monotonic() > deadline:
                error = self.process.stderr.read().decode(errors="replace")[-2000:] \
                    if self.process.poll() is not None else "timed out"
                self.close()
                pytest.fail(f"Chromium ({binary}) did not start: {error}")
            time.sleep(0.05)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
            targets = json.load(r)
        url = next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")
        self.socket = websocket.create_connection(url, timeout=BROWSER_TIMEOUT,
                                                  suppress_origin=True)
        self.next_id = 0
        self.console = []
        self.events = []
        for method in ("Page.enable", "Runtime.enable", "Log.enable"):
            self.call(method)
        self.call("Emulation.setDeviceMetricsOverride", width=viewport[0],
                  height=viewport[1], deviceScaleFactor=1, mobile=False)

    def call(self, method, **params):
        """Send one command; return its result (events meanwhile are recorded)."""
        self.next_id += 1
        self.socket.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.socket.recv())
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self._event(message)

    def _event(self, message):
        method, params = message.get("method"), message.get("params", {})
        self.events.append(method)
        if method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
            self.console.append("console." + params["type"] + ": " + " ".join(
                str(a.get("value", a.get("description", ""))) for a in params["args"]))
        elif method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            self.console.append("exception: " + details.get("exception", {}).get(
                "description", details.get("text", "")))
        elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
            entry = params["entry"]
            self.console.append(f"{entry['source']}: {entry['text']} {entry.get('url', '')}")

    def open(self, path):
        """Load ``path`` and wait for its load event."""
        self.call("Page.navigate", url=Path(path).resolve().as_uri())
        while "Page.loadEventFired" not in self.events:
            self._event(json.loads(self.socket.recv()))

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"page script failed: {result['exceptionDetails']}")
        return result["result"]["value"]

    def screenshot(self, path):
        """A PNG of the viewport (the top of the page, before anything is scrolled)."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        Path(path).write_bytes(base64.b64decode(data))
        return path

    def settle(self):
        """Let late console messages arrive (a short read with a timeout)."""
        self.socket.settimeout(0.3)
        try:
            while True:
                self._event(json.loads(self.socket.recv()))
        except Exception:  # the timeout: nothing more came
            pass
        self.socket.settimeout(BROWSER_TIMEOUT)

    def close(self):
        if getattr(self, "socket", None) is not None:
            self.socket.close()
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        shutil.rmtree(self.profile, ignore_errors=True)


def check_in_browser(report, screenshot, printed=False):
    """Open ``report`` in headless Chromium; its measurements (:data:`CHECKS_JS`), the
    console errors, and a screenshot of the top of the page written to ``screenshot``.

    With ``printed``, also the measurements of the page as printed (print media on an
    A4 page, :data:`PRINT_PAGE`), under the key "print".
    """
    page = Page(chromium_binary())
    try:
        page.open(report)
        page.screenshot(screenshot)
        checks = json.loads(page.evaluate(CHECKS_JS))
        if printed:
            page.call("Emulation.setEmulatedMedia", media="print")
            page.call("Emulation.setDeviceMetricsOverride", width=PRINT_PAGE[0],
                      height=PRINT_PAGE[1], deviceScaleFactor=1, mobile=False)
            checks["print"] = json.loads(page.evaluate(CHECKS_JS)) | {"console": []}
        page.settle()
        checks["console"] = page.console
    finally:
        page.close()
    return checks


def problems(checks, expected_sections):
    """What the checks of :func:`check_in_browser` found wrong, as sentences."""
    found = [f"console: {line}" for line in checks["console"]]
    found += [f"broken image: {alt}" for alt in checks["broken_images"]]
    found += [f"link to nowhere: {href}" for href in checks["bad_links"]]
    found += [f"table wider than the page without its own scroll box: {t}"
              for t in checks["unboxed_tables"]]
    found += [f"runs off the right edge of the {checks['viewport_width']}-px window: {e}"
              for e in checks["overflowing"][:10]]
    if checks["page_width"] > checks["viewport_width"]:
        found.append(f"the page is {checks['page_width']} px wide in a "
                     f"{checks['viewport_width']}-px window")
    found += [f"missing section: {name}" for name in expected_sections
              if name not in checks["sections"]]
    return found


@pytest.fixture(scope="module")
def synthetic_report(tmp_path_factory):
    campaign = campaign_config(yaml.safe_load(DEFAULT_CONFIG.read_text()))
    layout = write_synthetic_campaign(tmp_path_factory.mktemp("browser") / "synthetic",
                                      campaign, failed_run="a03")
    run_stages(layout, campaign, campaign.targets)
    return layout


def test_report_renders_in_a_real_browser(synthetic_report, tmp_path):
    started = time.monotonic()
    screenshot = tmp_path / "report_top.png"
    checks = check_in_browser(synthetic_report.report, screenshot, printed=True)
    artefacts = os.environ.get("BPMPIPE_ARTEFACTS")
    if artefacts:
        Path(artefacts).mkdir(parents=True, exist_ok=True)
        shutil.copy2(screenshot, Path(artefacts) / "report_top.png")
    print(f"\nbrowser check: {time.monotonic() - started:.1f} s; screenshot {screenshot}")
    assert not problems(checks, EXPECTED_SECTIONS), "\n".join(problems(checks,
                                                                       EXPECTED_SECTIONS))
    printed = problems(checks["print"], EXPECTED_SECTIONS)
    assert not printed, "printed on A4:\n" + "\n".join(printed)
    assert checks["images"] == 1 + 6 * len(UCS_RESPONSES)
    assert checks["sections"][0] == "answers"
    assert screenshot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_report_of_every_test_and_target_renders_in_a_real_browser(tmp_path):
    """The campaign with Brazilian and triaxial tests and five targets: a section per
    fitted response (bts, sigma1, ci_ratio too), nothing off the page, on A4 either."""
    _, layout = every_test_campaign(tmp_path / "synthetic")
    checks = check_in_browser(layout.report, tmp_path / "report_top.png", printed=True)
    expected = [name for name in SECTIONS if name != "cracks"]
    assert {"response-bts", "response-sigma1", "response-ci_ratio"} <= set(expected)
    assert not problems(checks, expected), "\n".join(problems(checks, expected))
    printed = problems(checks["print"], expected)
    assert not printed, "printed on A4:\n" + "\n".join(printed)


def test_browser_check_catches_a_broken_page(tmp_path):
    """The check is not blind: a page with each fault is reported for each."""
    wide = "<table><tr>" + "<td>bond.tensile_strength 1.375e+08</td>" * 40 + "</tr></table>"
    page = tmp_path / "broken.html"
    page.write_text("<!DOCTYPE html><html><body><section id='answers'>"
                    "<img alt='gone' src='data:image/png;base64,AAAA'>"
                    "<a href='#nowhere'>x</a>" + wide + "</section>"
                    "<script>console.error('boom')</script></body></html>")
    found = "\n".join(problems(check_in_browser(page, tmp_path / "broken.png"),
                               ["answers", "provenance"]))
    for fault in ("console: console.error: boom", "broken image: gone",
                  "link to nowhere: #nowhere", "without its own scroll box",
                  "px wide in a 1400-px window", "missing section: provenance"):
        assert fault in found, found
