"""``--serve``: an ``.rrd`` file shown in Rerun's web viewer, hosted from this machine.

The rerun-sdk's own viewer (``rerun FILE --serve-web``) hosts the web viewer over HTTP and a
gRPC server that streams the file to it, with the blueprint the file holds, as the native viewer
shows it. It runs as a child process in a session of its own; :func:`serve` prints the one URL to
open, waits until interrupted (Ctrl-C, or SIGTERM) and then stops the child and everything it
started, so that nothing is left behind. On 127.0.0.1 by default: from a laptop, forward the two
ports (``ssh -L``, docs/rerun.md).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from cfdata.base.errors import ConfigError
from cfdata.viz import require_rerun

#: How long the viewer may take to start listening.
START_TIMEOUT_S = 60.0
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def free_port(bind: str) -> int:
    """A port nothing listens on at ``bind`` now (the OS's choice)."""
    family = socket.AF_INET6 if ":" in bind else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((bind, 0))
        return s.getsockname()[1]


def check_port(bind: str, port: int, option: str) -> None:
    """One line if ``port`` cannot be listened on at ``bind``."""
    if not 0 < port < 65536:
        raise ConfigError(f"{option} must be a port (1-65535), got {port}")
    family = socket.AF_INET6 if ":" in bind else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((bind, port))
        except OSError as exc:
            raise ConfigError(f"{option} {port} on {bind}: {exc.strerror}") from None


def url(host: str, port: int, grpc_port: int) -> str:
    """The web viewer's page, told where the file's data comes from."""
    data = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{port}/?url={quote(data, safe='')}"


def command(path: Path, bind: str, port: int, grpc_port: int) -> list[str]:
    """The rerun-sdk's viewer serving ``path`` on the web (its console script beside this
    Python, else its module)."""
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent))
    base = [exe] if exe else [sys.executable, "-m", "rerun"]
    return [
        *base,
        str(path),
        "--serve-web",
        "--bind",
        bind,
        "--web-viewer-port",
        str(port),
        "--port",
        str(grpc_port),
    ]


def _listening(host: str, port: int) -> bool:
    with contextlib.suppress(OSError), socket.create_connection((host, port), timeout=0.5):
        return True
    return False


def _stop(child: subprocess.Popen) -> None:
    """The child's whole process group: SIGTERM, then SIGKILL after 5 s."""
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(child.pid, sig)
        try:
            child.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


def check_ports(bind: str, port: int | None, grpc_port: int | None) -> None:
    """Before any work: the ports given can be listened on at ``bind``, and are two."""
    if port is not None:
        check_port(bind, port, "--port")
    if grpc_port is not None:
        check_port(bind, grpc_port, "--grpc-port")
    if port is not None and port == grpc_port:
        raise ConfigError(f"--port and --grpc-port are both {port}: give two ports")


def start(path: Path, bind: str, port: int | None, grpc_port: int | None, log):
    """Start the viewer on ``path``; returns ``(child, url)`` once its web page answers. Ports
    not given are free ones; ``log`` (a text file) takes the viewer's own messages, and the last
    of them is the error if it fails to start."""
    require_rerun()
    if not Path(path).is_file():
        raise ConfigError(f"{path}: no such .rrd file to serve")
    port = port if port is not None else free_port(bind)
    grpc_port = grpc_port if grpc_port is not None else free_port(bind)
    check_ports(bind, port, grpc_port)
    host = "127.0.0.1" if bind in ("0.0.0.0", "::") else bind
    child = subprocess.Popen(
        command(path, bind, port, grpc_port),
        start_new_session=True,
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=log,
        text=True,
    )
    deadline = time.monotonic() + START_TIMEOUT_S
    while not (_listening(host, port) and _listening(host, grpc_port)):
        if child.poll() is not None or time.monotonic() > deadline:
            _stop(child)
            log.seek(0)
            why = log.read().strip().splitlines()
            raise ConfigError("the Rerun viewer did not start" + (f": {why[-1]}" if why else ""))
        time.sleep(0.2)
    return child, url(host, port, grpc_port)


def serve(path: Path, bind: str = "127.0.0.1", port: int | None = None, grpc_port=None) -> None:
    """Host ``path`` in Rerun's web viewer until interrupted: the URL on stdout, a line of its
    own; a warning on stderr when ``bind`` is not a loopback address."""
    if bind not in LOOPBACK:
        print(
            f"warning: --bind {bind}: anyone who can reach this machine on these ports can read "
            "the data",
            file=sys.stderr,
        )
    with tempfile.TemporaryFile("w+") as log:
        child, link = start(path, bind, port, grpc_port, log)
        # Ctrl-C and SIGTERM end the serving, also where the shell started this with SIGINT
        # ignored (a background job)
        previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            print(link, flush=True)
            print("serving; Ctrl-C to stop", file=sys.stderr, flush=True)
            code = child.wait()
            raise ConfigError(f"the Rerun viewer stopped (exit code {code})")
        except KeyboardInterrupt:
            pass
        finally:
            _stop(child)
            for sig, handler in previous.items():
                signal.signal(sig, handler)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
