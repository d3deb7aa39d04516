"""A real headless Chromium driven over the DevTools protocol (websocket-client), for the tests
of what a browser shows: it loads a page, keeps what the page logs, and takes screenshots until
the page has drawn something or the time is up."""

from __future__ import annotations

import base64
import contextlib
import json
import re
import shutil
import subprocess
import tempfile
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
INSTALL = "apt-get install -y chromium (as root; .ci/run does this when it is missing)"
#: Headless, no GPU: WebGL through SwiftShader, as on a server.
FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--window-size=1280,800",
    "--remote-debugging-port=0",
)


@dataclass
class Page:
    """What a page did: its console errors and uncaught exceptions, and the last screenshot."""

    errors: list[str] = field(default_factory=list)
    png: bytes = b""

    def image(self) -> np.ndarray:
        """The last screenshot as (H, W, 3) uint8."""
        import io

        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(self.png)).convert("RGB"))


def colours(image: np.ndarray) -> int:
    """The number of distinct colours in ``image`` (H, W, 3)."""
    return len(np.unique(image.reshape(-1, 3), axis=0))


class _Session:
    def __init__(self, ws_url: str) -> None:
        import websocket

        self.ws = websocket.create_connection(ws_url, timeout=60, suppress_origin=True)
        self.next_id = 0
        self.events: list[dict] = []

    def call(self, method: str, **params) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)


def _errors(events: list[dict]) -> list[str]:
    out = []
    for e in events:
        p = e.get("params", {})
        if e.get("method") == "Runtime.exceptionThrown":
            out.append(p["exceptionDetails"].get("text", "exception"))
        elif e.get("method") == "Runtime.consoleAPICalled" and p.get("type") == "error":
            out.append(" ".join(str(a.get("value", a.get("description", ""))) for a in p["args"]))
        elif e.get("method") == "Log.entryAdded" and p["entry"].get("level") == "error":
            where = p["entry"].get("url")
            out.append(p["entry"].get("text", "") + (f" ({where})" if where else ""))
    return out


def load(url: str, drawn, timeout: float = 180.0, settle: float = 5.0) -> Page:
    """Open ``url`` in a fresh headless Chromium; screenshot every 2 s until ``drawn(image)``
    holds (then once more after ``settle`` seconds) or ``timeout`` passes."""
    assert CHROMIUM is not None, f"Chromium is not installed: {INSTALL}"
    with tempfile.TemporaryDirectory() as profile:
        proc = subprocess.Popen(
            [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            return _drive(proc, url, drawn, timeout, settle)
        finally:
            proc.terminate()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(10)
            if proc.poll() is None:
                proc.kill()


def _drive(proc, url, drawn, timeout, settle) -> Page:
    port = None
    for line in proc.stderr:  # "DevTools listening on ws://127.0.0.1:PORT/devtools/browser/..."
        m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
        if m:
            port = int(m.group(1))
            break
    assert port is not None, "Chromium did not start its DevTools server"
    targets = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list").read())
    page = next(t for t in targets if t["type"] == "page")
    s = _Session(page["webSocketDebuggerUrl"])
    for domain in ("Page", "Runtime", "Log"):
        s.call(f"{domain}.enable")
    s.call("Page.navigate", url=url)
    result = Page()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        time.sleep(2.0)
        result.png = base64.b64decode(s.call("Page.captureScreenshot", format="png")["data"])
        if drawn(result.image()):
            time.sleep(settle)
            result.png = base64.b64decode(s.call("Page.captureScreenshot", format="png")["data"])
            break
    s.call("Runtime.evaluate", expression="0")  # collects the events sent meanwhile
    result.errors = _errors(s.events)
    s.ws.close()
    return result


def save(page: Page, path: Path) -> Path:
    """The last screenshot into ``path`` (its folder made)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(page.png)
    return path
