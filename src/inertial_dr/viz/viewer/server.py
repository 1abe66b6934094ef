"""The meshcat server as a child process: its web page on a chosen host, its command channel on loopback.

The child (``python -m inertial_dr.viz.viewer --serve HOST PORT``) runs meshcat's
``ZMQWebSocketBridge``. Its web page listens on ``host``; its zmq command channel is always
bound to 127.0.0.1 because it accepts unauthenticated scene commands. The child ends with
[`Server.close`][inertial_dr.viz.viewer.server.Server.close], and also by itself when the parent dies, even by SIGKILL: it watches the
pipe on its stdin.

Hosts: a name or address of this machine; ``""``, ``"0.0.0.0"`` and ``"::"`` mean every
interface (the page is then open to the network, and the viewer warns).
"""

from __future__ import annotations

import contextlib
import errno
import ipaddress
import os
import select
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from inertial_dr.core.checks import check_int
from inertial_dr.core.errors import ViewerError

DEFAULT_HOST = "127.0.0.1"
#: Hosts that mean "every interface".
WILDCARD_HOSTS = ("", "0.0.0.0", "::")

_START_TIMEOUT_S = 30.0


def check_host(host: str) -> bool:
    """Check that the page can listen on ``host``; True when it is reachable from this machine only.

    Parameters
    ----------
    host : str
        A host name or address of this machine, or a wildcard (``""``, ``"0.0.0.0"``, ``"::"``).

    Returns
    -------
    bool
        True for loopback addresses only (127.0.0.0/8, ::1, a name resolving to them).

    Raises
    ------
    ViewerError
        The name does not resolve, or no socket can be bound to one of its addresses (an address
        of another machine).
    """
    if not isinstance(host, str):
        raise ViewerError(f"the viewer host must be a string, got {host!r}")
    if host in WILDCARD_HOSTS:
        return False
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise ViewerError(f"unknown viewer host {host!r}: {exc.strerror}") from None
    for family, kind, proto, _, address in infos:
        # Bind a throw-away socket: an address that is not this machine's fails here, in
        # one line, rather than after meshcat has tried a thousand ports.
        with socket.socket(family, kind, proto) as probe:
            try:
                probe.bind((address[0], 0) + tuple(address[2:]))
            except OSError as exc:
                raise ViewerError(f"cannot listen on {host}: {exc.strerror or exc}") from None
    return all(ipaddress.ip_address(info[4][0].split("%")[0]).is_loopback for info in infos)


def page_url(host: str, port: int) -> str:
    """``http://host:port/static/``, an IPv6 address in brackets and a wildcard as this machine's name."""
    if host in WILDCARD_HOSTS:
        host = socket.gethostname()
    elif ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/static/"


class Server:
    """The meshcat zmq/web server child (see the module note).

    Parameters
    ----------
    host : str
        Address the web page listens on (checked with [`check_host`][inertial_dr.viz.viewer.server.check_host] by the caller).
    port : int or None
        Web port; None takes the first free one from 7000 (meshcat's rule).

    Raises
    ------
    ViewerError
        The port is busy, the host cannot be listened on, or the child did not start within 30 s.
    """

    def __init__(self, host: str, port: int | None):
        if port is not None:
            port = check_int(port, "port", minimum=1, maximum=65535)
        env = dict(os.environ)
        # The child must import this package even when it is not installed.
        src = str(Path(__file__).resolve().parents[3])
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        cmd = [sys.executable, "-u", "-m", "inertial_dr.viz.viewer", "--serve", host, "" if port is None else str(port)]
        self.host = host
        self._log = tempfile.TemporaryFile()
        # A new session: Ctrl-C in a terminal or a notebook reaches only this process,
        # which then closes the server in order.
        self.proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log, env=env, start_new_session=True
        )
        try:
            info = self._read_startup()
        except BaseException:
            self.close()
            raise
        self.zmq_url = info["zmq_url"]
        #: the web port the page listens on
        self.port = int(info["web_port"])

    @property
    def pid(self) -> int:
        """Process id of the child."""
        return self.proc.pid

    @property
    def web_url(self) -> str:
        """The page's URL (see [`page_url`][inertial_dr.viz.viewer.server.page_url])."""
        return page_url(self.host, self.port)

    def _read_startup(self) -> dict[str, str]:
        fd = self.proc.stdout.fileno()
        deadline = time.monotonic() + _START_TIMEOUT_S
        buf = b""
        info: dict[str, str] = {}
        while "web_port" not in info:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerError(f"the meshcat server did not start within {_START_TIMEOUT_S:.0f} s")
            ready, _, _ = select.select([fd], [], [], remaining)
            chunk = os.read(fd, 4096) if ready else b""
            if ready and not chunk:  # the child exited
                self.proc.wait(timeout=5)
                raise ViewerError(f"the meshcat server exited during start-up (code {self.proc.returncode}): {self.tail()}")
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                key, _, value = line.decode(errors="replace").strip().partition("=")
                if key == "error":
                    raise ViewerError(value)
                if key in ("zmq_url", "web_port"):
                    info[key] = value
        return info

    def tail(self, n: int = 600) -> str:
        """The last ``n`` characters the child wrote to stderr (for error messages)."""
        self._log.seek(0)
        text = self._log.read().decode(errors="replace").strip()
        return text[-n:] or "(no output)"

    def close(self) -> None:
        """Stop the child and wait for it to exit (idempotent)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout, self._log):
            with contextlib.suppress(OSError):
                f.close()


def serve(host: str, port: int | None) -> int:
    """Child process: run meshcat's ZMQWebSocketBridge with the web page on ``host``.

    meshcat 0.3.2's own server binds its web port on every interface and offers no host
    option, so ``listen`` is given the address here. The zmq command channel takes a free
    port on 127.0.0.1; its ``wait`` command answers at once whether a browser is connected.
    Prints ``zmq_url=``/``web_port=`` lines or one ``error=`` line.

    Returns
    -------
    int
        The exit code: 0 after a normal stop, 3 when the page cannot listen.
    """
    import tornado.ioloop
    import zmq
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda p, **kw: listen(p, address=host, **kw)
            return app

        def wait_for_websockets(self):
            # Answer "wait" at once, "ok" when a browser has the page open and "no" otherwise:
            # meshcat holds the reply until a browser comes, and a REP socket with a reply
            # pending takes no other command, so a client that stops waiting could never draw.
            self.zmq_stream.send(b"ok" if self.websocket_pool else b"no")

    try:
        bridge = Bridge(zmq_url="tcp://127.0.0.1:*", host=host, port=port)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            print(f"error=port {port} on {host or 'every interface'} is already in use (another viewer?); "
                  "choose another port, or give none to take the first free one from 7000")
        else:
            print(f"error=cannot listen on {host or 'every interface'}:{port}: {exc.strerror or exc}")
        return 3
    print(f"zmq_url={bridge.zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()}")
    print(f"web_port={bridge.fileserver_port}", flush=True)
    os.dup2(2, 1)  # later prints must not fill a pipe nobody reads

    loop = tornado.ioloop.IOLoop.current()

    def on_stdin(fd, events):
        try:
            data = os.read(fd, 4096)
        except OSError:
            data = b""
        if not data:  # the parent is gone
            loop.stop()

    loop.add_handler(sys.stdin.fileno(), on_stdin, loop.READ | loop.ERROR)
    bridge.run()
    return 0


def main(argv: list[str]) -> int:
    """``python -m inertial_dr.viz.viewer --serve HOST PORT|''``: run [`serve`][inertial_dr.viz.viewer.server.serve]."""
    if len(argv) == 3 and argv[0] == "--serve":
        return serve(argv[1], int(argv[2]) if argv[2] else None)
    print("usage: python -m inertial_dr.viz.viewer --serve HOST PORT|''", file=sys.stderr)
    return 2
