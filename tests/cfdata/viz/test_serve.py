"""``--serve``: the web viewer hosted from the toolkit, loaded in a real headless Chromium.

The browser is Debian's ``chromium`` (WebGL through SwiftShader). ``.ci/run`` installs it when it
is missing; here its absence fails the test with the command that installs it.
"""

from __future__ import annotations

import os
import re
import selectors
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cfdata.base.errors import ConfigError
from cfdata.cli import app as cfdata_app
from cfdata.viz import serve
from tests import browser
from tests.cli import invoke, one_line_error

#: Where the screenshot is kept (the README's picture is made from it).
ARTEFACTS = Path(os.environ.get("CFTEST_ARTEFACTS", "/tmp/cftest-artefacts"))


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_serve_options_go_with_serve_and_a_taken_port_is_one_line(cf_file, tmp_path):
    out = tmp_path / "v.rrd"
    r = invoke(cfdata_app, "view", cf_file, "--out", out, "--port", "9999")
    assert "--port goes with --serve" in one_line_error(r) and not out.exists()
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = invoke(cfdata_app, "view", cf_file, "--out", out, "--serve", "--port", str(port))
        assert f"--port {port}" in one_line_error(r) and not out.exists()  # before any work


def test_another_address_than_loopback_is_warned_of(cf_file, tmp_path, capsys):
    rrd = tmp_path / "v.rrd"
    rrd.write_bytes(b"")  # never opened: the taken port is refused first
    with pytest.raises(ConfigError, match="--bind nosuchhost"):
        serve.check_ports("nosuchhost", None, None)
    assert serve.url(serve.host_of("::1"), 1, 2).startswith("http://[::1]:1/")
    with socket.socket() as taken:
        taken.bind(("0.0.0.0", 0))
        taken.listen()
        with pytest.raises(ConfigError, match="--port"):
            serve.serve(rrd, bind="0.0.0.0", port=taken.getsockname()[1])
    assert "anyone who can reach" in capsys.readouterr().err


def _url_of(proc: subprocess.Popen, timeout: float = 180.0) -> str:
    """The line the command prints with the URL, read as it comes (at most ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    seen = []
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if not sel.select(timeout=1.0):
                if proc.poll() is not None:
                    break
                continue
            line = proc.stdout.readline()
            if not line:
                break
            seen.append(line)
            if line.startswith("http://"):
                return line.strip()
    proc.kill()
    raise AssertionError(f"no URL printed: {''.join(seen)} {proc.stderr.read()}")


#: What the web viewer asks of the internet (fonts, a release check, telemetry, the examples
#: list): on a machine without it these fail, and the page logs each failure.
OFF_MACHINE = re.compile(r"\((https?://(?!127\.0\.0\.1)[^)]+)\)$")


def _own_errors(errors: list[str]) -> list[str]:
    """The page's errors but the failed requests to hosts off this machine (unresolved, refused,
    timed out: ``net::ERR_...``) and the fetch errors they raise, one for each at most."""
    away = [e for e in errors if OFF_MACHINE.search(e) and "net::ERR_" in e]
    fetch = [e for e in errors if e.startswith("TypeError: Failed to fetch")]
    rest = [e for e in errors if e not in away and e not in fetch]
    return rest + fetch[len(away) :]


def _robot_drawn(image: np.ndarray) -> bool:
    """The 3D panel (the left half, below the top bar) shows the TriFinger: many colours, and
    its red, green and blue fingers."""
    panel = image[70:520, 10:630].astype(int)
    r, g, b = panel[..., 0], panel[..., 1], panel[..., 2]
    fingers = [
        ((r > 150) & (g < 80) & (b < 80)).sum(),
        ((g > 120) & (r < 80) & (b < 80)).sum(),
        ((b > 120) & (r < 80) & (g < 80)).sum(),
    ]
    return browser.colours(panel.astype(np.uint8)) > 100 and min(fingers) > 200


@pytest.mark.slow
def test_viz_serve_is_drawn_by_a_headless_chromium_and_ctrl_c_leaves_nothing(
    fit_file, cf_model, tmp_path
):
    if browser.CHROMIUM is None:
        pytest.fail(f"the web viewer test needs Chromium: {browser.INSTALL}")
    port = serve.free_port("127.0.0.1")
    grpc = serve.free_port("127.0.0.1")
    cmd = [sys.executable, "-m", "cfmodels", "viz", str(fit_file), "--model", str(cf_model)]
    cmd += ["--out", str(tmp_path / "viz.rrd"), "--no-png", "--serve", "--port", str(port)]
    cmd += ["--grpc-port", str(grpc)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = _url_of(proc)
        assert url.startswith(f"http://127.0.0.1:{port}/") and str(grpc) in url
        page = browser.load(url, _robot_drawn, timeout=240)
        png = browser.save(page, ARTEFACTS / "viz-web.png")
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        code = proc.wait(60)
    assert code == 0, proc.stderr.read()
    assert not _listening(port) and not _listening(grpc)  # the viewer is gone too
    assert _robot_drawn(page.image()), f"the 3D panel shows no robot: see {png}"
    assert not _own_errors(page.errors), _own_errors(page.errors)
