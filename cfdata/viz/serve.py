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

from cfdata.base.errors import ConfigError, ViewerError
from cfdata.viz import require_rerun

#: How long the viewer may take to start listening.
START_TIMEOUT_S = 60.0
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def _family(bind: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in bind else socket.AF_INET


def free_port(bind: str) -> int:
    """A port nothing listens on at ``bind`` now (the OS's choice)."""
    with socket.socket(_family(bind), socket.SOCK_STREAM) as s:
        try:
            s.bind((bind, 0))
        except OSError as exc:  # an address that is not this machine's, or no address at all
            raise ConfigError(f"--bind {bind}: cannot listen there ({exc})") from None
        return s.getsockname()[1]


def check_port(bind: str, port: int, option: str) -> None:
    """One line if ``port`` cannot be listened on at ``bind`` (a port left in TIME_WAIT by an
    earlier session can: the viewer reuses it too)."""
    if not 0 < port < 65536:
        raise ConfigError(f"{option} must be a port (1-65535), got {port}")
    with socket.socket(_family(bind), socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((bind, port))
        except OSError as exc:
            raise ConfigError(f"{option} {port} on {bind}: {exc.strerror or exc}") from None


def host_of(bind: str) -> str:
    """The host a browser reaches the server at: loopback as it is, this machine's name for an
    address that listens on every interface; an IPv6 address in brackets."""
    host = socket.gethostname() if bind in ("0.0.0.0", "::") else bind
    return f"[{host}]" if ":" in host else host


def url(host: str, port: int, grpc_port: int) -> str:
    """The web viewer's page, told where the file's data comes from (``host`` as
    :func:`host_of` gives it)."""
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


def _listening(bind: str, port: int) -> bool:
    """Something accepts connections on ``port`` of the address ``bind`` listens on."""
    target = ("::1" if ":" in bind else "127.0.0.1") if bind in ("0.0.0.0", "::") else bind
    with contextlib.suppress(OSError), socket.create_connection((target, port), timeout=0.5):
        return True
    return False


#: What ends the serving: Ctrl-C, a kill, the terminal (or the ssh session) going away.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _stop(child: subprocess.Popen) -> None:
    """The child's whole process group: SIGTERM, then SIGKILL after 5 s; a second Ctrl-C
    meanwhile does not cut this short."""
    previous = {sig: signal.signal(sig, signal.SIG_IGN) for sig in STOP_SIGNALS}
    try:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(child.pid, sig)
            try:
                child.wait(5.0)
                return
            except subprocess.TimeoutExpired:
                continue
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _last_line(log) -> str:
    log.seek(0)
    lines = log.read().strip().splitlines()
    return f": {lines[-1]}" if lines else ""


def check_ports(bind: str, port: int | None, grpc_port: int | None) -> None:
    """Before any work: ``bind`` is an address of this machine, the ports given can be listened
    on there, and are two."""
    free_port(bind)
    if port is not None:
        check_port(bind, port, "--port")
    if grpc_port is not None:
        check_port(bind, grpc_port, "--grpc-port")
    if port is not None and port == grpc_port:
        raise ConfigError(f"--port and --grpc-port are both {port}: give two ports")


def start(path: Path, bind: str, port: int | None, grpc_port: int | None, log):
    """Start the viewer on ``path``; returns ``(child, url)`` once both its ports answer. Ports
    not given are free ones; ``log`` (a text file) takes the viewer's own messages, and the last
    of them is the error if it fails to start. Interrupted while it starts, it is stopped."""
    require_rerun()
    if not Path(path).is_file():
        raise ConfigError(f"{path}: no such .rrd file to serve")
    port = port if port is not None else free_port(bind)
    grpc_port = grpc_port if grpc_port is not None else free_port(bind)
    check_ports(bind, port, grpc_port)
    child = subprocess.Popen(
        command(path, bind, port, grpc_port),
        start_new_session=True,
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=log,
        text=True,
    )
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not (_listening(bind, port) and _listening(bind, grpc_port)):
            if child.poll() is not None or time.monotonic() > deadline:
                raise ViewerError("the Rerun viewer did not start" + _last_line(log))
            time.sleep(0.2)
    except BaseException:
        _stop(child)
        raise
    return child, url(host_of(bind), port, grpc_port)


def serve(path: Path, bind: str = "127.0.0.1", port: int | None = None, grpc_port=None) -> None:
    """Host ``path`` in Rerun's web viewer until interrupted: the URL on stdout, a line of its
    own; a warning on stderr when ``bind`` is not a loopback address. Ctrl-C, SIGTERM and SIGHUP
    end it (exit 0), also where the shell started it with SIGINT ignored (a background job)."""
    if bind not in LOOPBACK:
        print(
            f"warning: --bind {bind}: anyone who can reach this machine on these ports can read "
            "the data",
            file=sys.stderr,
        )
    previous = {sig: signal.signal(sig, _interrupt) for sig in STOP_SIGNALS}
    try:
        with tempfile.TemporaryFile("w+") as log:
            child, link = start(path, bind, port, grpc_port, log)
            try:
                print(link, flush=True)
                print("serving; Ctrl-C to stop", file=sys.stderr, flush=True)
                code = child.wait()
                raise ViewerError(f"the Rerun viewer stopped (exit code {code}){_last_line(log)}")
            finally:
                _stop(child)
    except KeyboardInterrupt:
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
