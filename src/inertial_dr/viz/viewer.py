"""Browser 3-D view of the cart + PUMA: live, replayed, or exported to one HTML file.

The robot is drawn from the URDF's visual geometry through Pinocchio's
``MeshcatVisualizer``. Markers show what the controller is doing:

* **desired** (translucent triad): the end-effector pose to hold in inertial space;
* **actual** (solid triad) and its **trail** (orange line);
* **platform** (yellow bar along x3 on the pan disc): the platform motion the disturbance causes;
* **carried** (magenta ball and trail): where the tool would be if the arm kept its first
  joint angles while the platform moves, i.e. the motion the arm has to cancel.

Three ways to use it::

    with Viewer() as viewer:                     # a meshcat server on 127.0.0.1
        print(viewer.url)                        # open it in a browser
        result = viewer.watch(scenario)          # simulate(..., on_log=viewer.live(...)), drawn live
        viewer.replay(result, speed=0.5)         # wall-clock paced, half speed
        viewer.animate(result)                   # meshcat animation (scrub in the page)
        viewer.save_html("run.html")             # one self-contained file, no server needed

    export_html(result, "run.html")              # the last two lines in one call

The meshcat server (``meshcat.servers.zmqserver``) runs as a child process. Its web
page listens on ``host`` (default 127.0.0.1); its command channel is always bound to
127.0.0.1 because it accepts unauthenticated scene commands. The child ends with
:meth:`Viewer.close` (or the ``with`` block, or interpreter exit), and also by itself
when this process dies, even by SIGKILL: it watches the pipe on its stdin.

This is the only module of the package that imports meshcat.
"""

from __future__ import annotations

import contextlib
import errno
import io
import ipaddress
import math
import os
import select
import socket
import subprocess
import sys
import tempfile
import time
import warnings
import weakref
from collections.abc import Callable
from pathlib import Path

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
import zmq

from inertial_dr.core.errors import ConfigurationError, ShapeError, URDFError, ViewerError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.robots import Robot, load_robot
from inertial_dr.robots.geometry import load_visual_model

DEFAULT_HOST = "127.0.0.1"
DEFAULT_FPS = 30.0
#: An exported animation larger than this is refused (tens of MB of HTML).
MAX_ANIMATION_FRAMES = 20_000

_START_TIMEOUT_S = 30.0
_REPLY_TIMEOUT_MS = 20_000

# Marker colours (0xRRGGBB) and sizes (m).
_AXIS_COLORS = (0xE0302B, 0x2DB84B, 0x2B6FE0)
_TRAIL_COLOR = 0xFF8C00
_CARRIED_COLOR = 0xD23CD2
_TRIAD_LENGTH = 0.18
_TRIAD_WIDTH = 0.014
_PLATFORM_BAR_LENGTH = 0.8
_PLATFORM_COLOR = 0xF2C200

# Camera: orbit target and eye position in frame 0 (m), chosen so the whole cart,
# the rail and the arm's reach are in view.
CAMERA_TARGET = (0.6, 0.15, 0.7)
CAMERA_POSITION = (1.9, -0.9, 2.0)


def _is_loopback(host: str) -> bool:
    try:
        infos = socket.getaddrinfo(host, None)
    except socket.gaierror as exc:
        raise ViewerError(f"unknown viewer host {host!r}: {exc.strerror}") from None
    return all(ipaddress.ip_address(info[4][0].split("%")[0]).is_loopback for info in infos)


class _Server:
    """The meshcat zmq/web server as a child process (see :func:`_serve`)."""

    def __init__(self, host: str, port: int | None):
        env = dict(os.environ)
        # The child must import this package even when it is not installed.
        src = str(Path(__file__).resolve().parents[1])
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        cmd = [sys.executable, "-u", "-m", "inertial_dr.viz.viewer", "--serve", host, "" if port is None else str(port)]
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
        self.web_url = info["web_url"]

    @property
    def pid(self) -> int:
        return self.proc.pid

    def _read_startup(self) -> dict[str, str]:
        fd = self.proc.stdout.fileno()
        deadline = time.monotonic() + _START_TIMEOUT_S
        buf = b""
        info: dict[str, str] = {}
        while "web_url" not in info:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerError(f"the meshcat server did not start within {_START_TIMEOUT_S:.0f} s")
            ready, _, _ = select.select([fd], [], [], remaining)
            chunk = os.read(fd, 4096) if ready else b""
            if ready and not chunk:  # the child exited
                self.proc.wait(timeout=5)
                raise ViewerError(f"the meshcat server exited during start-up (code {self.proc.returncode}): {self._tail()}")
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                key, _, value = line.decode(errors="replace").strip().partition("=")
                if key == "error":
                    raise ViewerError(value)
                if key in ("zmq_url", "web_url"):
                    info[key] = value
        return info

    def _tail(self, n: int = 600) -> str:
        self._log.seek(0)
        text = self._log.read().decode(errors="replace").strip()
        return text[-n:] or "(no output)"

    def close(self) -> None:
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


def _serve(host: str, port: int | None) -> int:
    """Child process: run meshcat's ZMQWebSocketBridge with the web page on ``host``.

    meshcat 0.3.2's own server binds its web port on every interface and offers no
    host option, so ``listen`` is given the address here. The zmq command channel
    takes a free port on 127.0.0.1. Prints ``zmq_url=``/``web_url=`` lines (as
    meshcat's server does) or one ``error=`` line.
    """
    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda p, **kw: listen(p, address=host, **kw)
            return app

        def wait_for_websockets(self):
            # meshcat answers "wait" on the raw socket from a timer; outside the stream's
            # event handler that loses the stream's next read event and every later
            # command hangs. Reply through the stream instead.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

    try:
        bridge = Bridge(zmq_url="tcp://127.0.0.1:*", host=host, port=port)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            print(f"error=port {port} on {host} is already in use (another viewer?); "
                  "choose another port, or give none to take the first free one from 7000")
        else:
            print(f"error=cannot listen on {host}:{port}: {exc.strerror or exc}")
        return 3
    zmq_url = bridge.zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()
    print(f"zmq_url={zmq_url}")
    print(f"web_url={bridge.web_url}", flush=True)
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


def _add_triad(node, length: float, width: float, opacity: float) -> None:
    """Three bars along x, y, z under ``node`` (lines are 1 px wide in WebGL, too thin to read)."""
    for axis, color in enumerate(_AXIS_COLORS):
        size = [width] * 3
        size[axis] = length
        offset = np.eye(4)
        offset[axis, 3] = length / 2
        material = mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1.0)
        node[f"axis_{axis}"].set_object(mg.Box(size), material)
        node[f"axis_{axis}"].set_transform(offset)


def _sample_times(t: np.ndarray, speed: float, fps: float) -> np.ndarray:
    """Sample indices shown at ``fps`` frames per playback second, ``speed`` × real time.

    Frame k shows the last sample at or before t[0] + k·speed/fps; a final frame shows
    the last sample when the grid stops short of it.
    """
    span = (t[-1] - t[0]) / speed * fps
    times = t[0] + np.arange(int(math.floor(span + 1e-9)) + 1) * (speed / fps)
    idx = np.searchsorted(t, times * (1 + 1e-12) + 1e-12, side="right") - 1
    if idx[-1] != len(t) - 1:
        idx = np.append(idx, len(t) - 1)
    return np.clip(idx, 0, len(t) - 1)


def _check_rate(value: float, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a positive number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ConfigurationError(f"{name} must be a positive finite number, got {value!r}")
    return v


class Viewer:
    """The cart + PUMA in a meshcat scene served on ``http://host:port/static/``.

    ``port=None`` takes the first free port from 7000 (meshcat's rule); a given port
    that is busy raises :class:`ViewerError`. A host other than loopback makes the
    page reachable from other machines and warns. Use as a context manager, or call
    :meth:`close`.
    """

    def __init__(
        self,
        robot: Robot | None = None,
        *,
        host: str = DEFAULT_HOST,
        port: int | None = None,
        tool_frame: str = "E",
        platform_frame: str = "3",
        max_trail_points: int = 2_000,
    ):
        from pinocchio.visualize import MeshcatVisualizer  # slow import (~0.7 s), only here

        self.robot = load_robot() if robot is None else robot
        self.robot.frame_id(tool_frame)  # fail early on unknown names
        self.robot.frame_id(platform_frame)
        self._tool, self._platform = tool_frame, platform_frame
        if port is not None and not (isinstance(port, int) and 0 < port < 65536):
            raise ConfigurationError(f"port must be an integer in 1..65535, got {port!r}")
        self.host = host
        if not _is_loopback(host):
            warnings.warn(
                f"the viewer listens on {host!r}: anyone who can reach this machine can watch the scene",
                UserWarning,
                stacklevel=2,
            )
        visual_model = load_visual_model(self.robot)

        self._server = _Server(host, port)
        self._finalizer = weakref.finalize(self, self._server.close)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self._vis = meshcat.Visualizer(zmq_url=self._server.zmq_url)
            self._configure_socket()
            self._viz = MeshcatVisualizer(self.robot.model, None, visual_model)
            self._viz.initViewer(viewer=self._vis)
            self._viz.loadViewerModel(rootNodeName="robot")
            self._max_trail = int(max_trail_points)
            self._load_markers()
            self.set_camera()
            self.reset()
        except BaseException:
            self.close()
            raise

    # -- server ------------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The page to open in a browser."""
        url = self._server.web_url
        if self.host in ("0.0.0.0", "::", ""):
            url = url.replace(f"//{self.host}:", f"//{socket.gethostname()}:", 1)
        return url

    @property
    def server_pid(self) -> int:
        """Process id of the meshcat server child."""
        return self._server.pid

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def _configure_socket(self) -> None:
        sock = self._vis.window.zmq_socket
        sock.setsockopt(zmq.RCVTIMEO, _REPLY_TIMEOUT_MS)
        sock.setsockopt(zmq.LINGER, 0)

    def _send(self, fn: Callable, *args):
        if self.closed:
            raise ViewerError("the viewer is closed")
        try:
            return fn(*args)
        except zmq.Again:
            raise ViewerError(f"the meshcat server stopped answering ({self._server._tail()})") from None

    def wait_for_browser(self, timeout_s: float | None = None) -> bool:
        """Block until a browser has the page open; False after ``timeout_s``."""
        window = self._vis.window
        window.zmq_socket.send(b"wait")
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not window.zmq_socket.poll(200):
            if deadline is not None and time.monotonic() > deadline:
                # A REQ socket cannot drop its pending request: start a fresh one.
                window.zmq_socket.close(linger=0)
                window.connect_zmq()
                self._configure_socket()
                return False
        window.zmq_socket.recv()
        return True

    def open(self) -> Viewer:
        """Open the page in the default web browser."""
        import webbrowser

        webbrowser.open(self.url, new=2)
        return self

    def close(self) -> None:
        """Stop the server child and wait for it to exit (idempotent)."""
        vis = getattr(self, "_vis", None)
        if vis is not None:
            with contextlib.suppress(Exception):
                vis.window.zmq_socket.close(linger=0)
        self._finalizer()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<Viewer {'closed' if self.closed else self.url}>"

    # -- notebooks ---------------------------------------------------------------------

    def jupyter_cell(self, height: int = 480):
        """An ``IPython.display.HTML`` frame showing the live scene (last line of a cell)."""
        return self._vis.jupyter_cell(height=height)

    def _repr_html_(self) -> str:
        if self.closed:
            return "<p>closed inertial_dr viewer</p>"
        return self.jupyter_cell().data

    # -- scene -------------------------------------------------------------------------

    def _load_markers(self) -> None:
        markers = self._vis["markers"]
        _add_triad(markers["desired"], 1.5 * _TRIAD_LENGTH, 1.5 * _TRIAD_WIDTH, 0.35)
        _add_triad(markers["actual"], _TRIAD_LENGTH, _TRIAD_WIDTH, 1.0)
        # A bar along x3 lying on the pan disc: the disc and the pedestal are round, so
        # without it a pan rotation is hard to see. (Frame 3's "up" is −y3.)
        bar = markers["platform"]["bar"]
        bar.set_object(mg.Box([_PLATFORM_BAR_LENGTH, 0.02, 0.07]), mg.MeshLambertMaterial(color=_PLATFORM_COLOR))
        bar.set_transform(mtf.translation_matrix([_PLATFORM_BAR_LENGTH / 2, -0.065, 0.0]))
        markers["carried"].set_object(mg.Sphere(0.03), mg.MeshLambertMaterial(color=_CARRIED_COLOR))

    def set_camera(self, target=CAMERA_TARGET, position=CAMERA_POSITION) -> None:
        """Point the default camera from ``position`` at ``target`` (both in frame 0, m)."""
        target = np.asarray(target, dtype=float)
        eye = np.asarray(position, dtype=float) - target
        self._send(self._vis["/Cameras/default"].set_transform, mtf.translation_matrix(target))
        # The camera node below is three.js's y-up frame: (x, y, z) -> (x, z, -y).
        self._send(
            self._vis["/Cameras/default/rotated/<object>"].set_property, "position", [eye[0], eye[2], -eye[1]]
        )

    def reset(self, desired=None, reference_q=None) -> None:
        """Clear the trails; show ``desired`` (4×4 T_0_E) or hide its triad.

        ``reference_q`` fixes the arm angles of the "carried" marker; by default the
        first sample drawn after the reset.
        """
        self._trail: list[np.ndarray] = []
        self._carried_trail: list[np.ndarray] = []
        self._reference = None if reference_q is None else self.robot.check_q(reference_q, "reference_q")
        self._draw_line("trail", np.zeros((0, 3)), _TRAIL_COLOR)
        self._draw_line("carried_trail", np.zeros((0, 3)), _CARRIED_COLOR)
        node = self._vis["markers"]["desired"]
        if desired is None:
            self._send(node.set_property, "visible", False)
        else:
            self._send(node.set_transform, _check_pose(desired, "desired"))
            self._send(node.set_property, "visible", True)

    def _draw_line(self, name: str, points: np.ndarray, color: int) -> None:
        node = self._vis["markers"][name]
        if len(points) < 2:
            self._send(node.delete)
            return
        geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
        self._send(node.set_object, mg.Line(geometry, mg.LineBasicMaterial(color=color)))

    def _carried_q(self, q: np.ndarray) -> np.ndarray:
        carried = self._reference.copy()
        carried[self.robot.base_v] = q[self.robot.base_v]
        return carried

    def _place(self, target, q: np.ndarray, T_0_E: np.ndarray) -> np.ndarray:
        """Set every moving node's pose on ``target`` (the scene, or one animation frame).

        Returns the carried tool position.
        """
        viz = self._viz
        scene = viz.viewer
        viz.viewer = target  # MeshcatVisualizer draws through whatever it holds
        try:
            viz.display(q)
        finally:
            viz.viewer = scene
        markers = target["markers"]
        markers["actual"].set_transform(T_0_E)
        markers["platform"].set_transform(frame_pose(self.robot, q, self._platform))
        carried = frame_pose(self.robot, self._carried_q(q), self._tool)[:3, 3]
        markers["carried"].set_transform(mtf.translation_matrix(carried))
        return carried

    def draw(self, q, T_0_E=None) -> None:
        """Show configuration ``q`` (9,) and the tool pose ``T_0_E`` (default: forward kinematics)."""
        q = self.robot.check_q(q)
        T_0_E = frame_pose(self.robot, q, self._tool) if T_0_E is None else _check_pose(T_0_E, "T_0_E")
        if self._reference is None:
            self._reference = q.copy()
        carried = self._send(self._place, self._vis, q, T_0_E)
        for trail, point in ((self._trail, T_0_E[:3, 3]), (self._carried_trail, carried)):
            trail.append(point.copy())
            if len(trail) > self._max_trail:  # keep the cost of one draw bounded
                del trail[: len(trail) - self._max_trail]
        self._draw_line("trail", np.array(self._trail), _TRAIL_COLOR)
        self._draw_line("carried_trail", np.array(self._carried_trail), _CARRIED_COLOR)

    # -- live, replay, animation -------------------------------------------------------

    def live(self, desired=None, fps: float = DEFAULT_FPS, speed: float | None = None) -> LiveDrawer:
        """An ``on_log(t, q, T_0_E)`` callback for ``simulate``: draws ``fps`` frames per
        second of simulated time (per wall-clock second when paced at ``speed``), skipping
        the samples in between. See :class:`LiveDrawer`."""
        self.reset(desired)
        return LiveDrawer(self, fps, speed)

    def watch(self, scenario, speed: float | None = 1.0, fps: float = DEFAULT_FPS):
        """Run ``simulate(scenario)`` drawing it live (paced at ``speed`` × real time;
        ``None``: as fast as it computes). Returns the ``SimResult``; a diverged run is
        drawn up to the failure before its error propagates."""
        from inertial_dr.sim.loop import simulate

        q0 = self.robot.neutral()
        q0[self.robot.base_v] = scenario.eta0
        q0[self.robot.arm_v] = scenario.theta0
        drawer = self.live(desired=frame_pose(self.robot, q0, self._tool), fps=fps, speed=speed)
        try:
            return simulate(scenario, robot=self.robot, on_log=drawer)
        finally:
            drawer.flush()

    def replay(
        self,
        result,
        speed: float = 1.0,
        fps: float = DEFAULT_FPS,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> int:
        """Play a ``SimResult`` paced by the wall clock, ``speed`` × real time.

        Frames come at most ``fps`` per wall-clock second; when drawing falls behind,
        samples are skipped so the replay keeps time. Returns the number of frames drawn.
        """
        speed = _check_rate(speed, "speed")
        period = 1.0 / _check_rate(fps, "fps")
        t, q, T = _check_result(result, self.robot)
        self.reset(result.T_0_E_desired, q[0])
        start = clock()
        drawn, last = 0, -1
        while True:
            frame_start = clock()
            sim_t = t[0] + (frame_start - start) * speed
            i = min(int(np.searchsorted(t, sim_t, side="right")) - 1, len(t) - 1)
            if i != last:
                self.draw(q[i], T[i])
                drawn, last = drawn + 1, i
            if i == len(t) - 1:
                return drawn
            sleep(max(0.0, frame_start + period - clock()))

    def animate(self, result, speed: float = 1.0, fps: float = DEFAULT_FPS, play: bool = True) -> int:
        """Load ``result`` as a meshcat animation (played and scrubbed in the page).

        One keyframe per 1/``fps`` s of playback, showing the sample at ``speed`` × that
        time. The trails are drawn whole. Returns the number of keyframes.
        """
        speed = _check_rate(speed, "speed")
        fps = _check_rate(fps, "fps")
        t, q, T = _check_result(result, self.robot)
        idx = _sample_times(t, speed, fps)
        if len(idx) > MAX_ANIMATION_FRAMES:
            raise ConfigurationError(
                f"{len(idx)} animation frames ({t[-1] - t[0]:.1f} s at speed {speed} and {fps} fps) exceed "
                f"{MAX_ANIMATION_FRAMES}; raise the speed or lower the frame rate"
            )
        self.reset(result.T_0_E_desired, q[0])
        self.draw(q[0], T[0])  # the still scene before the animation starts
        self._trail = list(T[:, :3, 3])
        self._carried_trail = [frame_pose(self.robot, self._carried_q(qi), self._tool)[:3, 3] for qi in q]
        self._draw_line("trail", np.array(self._trail), _TRAIL_COLOR)
        self._draw_line("carried_trail", np.array(self._carried_trail), _CARRIED_COLOR)
        anim = meshcat.animation.Animation(default_framerate=fps)
        for k, i in enumerate(idx):
            with anim.at_frame(self._vis, k) as frame:
                self._place(frame, q[i], T[i])
        self._send(self._vis.set_animation, anim, play, 1)
        return len(idx)

    # -- export ------------------------------------------------------------------------

    def static_html(self) -> str:
        """The scene (with its animation, if any) as one self-contained HTML page."""
        return self._send(self._vis.static_html)

    def save_html(self, path: str | Path) -> Path:
        """Write :meth:`static_html` to ``path`` atomically; it opens from disk, no server."""
        return atomic_write_text(path, self.static_html())


class LiveDrawer:
    """The ``on_log(t, q, T_0_E)`` callback of :meth:`Viewer.live`.

    Draws the first sample at or after each multiple of ``speed``/``fps`` s of simulated
    time (counted from the first sample) and returns at once for the others, so a run
    slows down only by the time spent drawing. With ``speed`` given, it also holds the
    run back to ``speed`` × real time (a person can follow it); with ``speed=None`` it
    never waits. :meth:`flush` draws the last sample if it was skipped.
    """

    def __init__(
        self,
        viewer: Viewer,
        fps: float = DEFAULT_FPS,
        speed: float | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ):
        self.viewer = viewer
        self.speed = None if speed is None else _check_rate(speed, "speed")
        self.period = (self.speed or 1.0) / _check_rate(fps, "fps")
        self.frames_drawn = 0
        self._clock, self._sleep = clock, sleep
        self._t0: float | None = None
        self._wall0 = 0.0
        self._next_slot = 0
        self._pending = None

    def __call__(self, t: float, q, T_0_E) -> None:
        t = float(t)
        if self._t0 is None:
            self._t0, self._wall0 = t, self._clock()
        slot = math.floor((t - self._t0) / self.period + 1e-9)
        if slot < self._next_slot:
            self._pending = (np.array(q, dtype=float), np.array(T_0_E, dtype=float))
            return
        if self.speed is not None:
            self._sleep(max(0.0, self._wall0 + (t - self._t0) / self.speed - self._clock()))
        self.viewer.draw(q, T_0_E)
        self.frames_drawn += 1
        self._next_slot = slot + 1
        self._pending = None

    def flush(self) -> None:
        """Draw the last sample if it was skipped (call when the run ends)."""
        if self._pending is not None:
            self.viewer.draw(*self._pending)
            self.frames_drawn += 1
            self._pending = None


def _check_pose(T, name: str) -> np.ndarray:
    try:
        arr = np.asarray(T, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a 4×4 homogeneous transform: {exc}") from None
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be a finite 4×4 homogeneous transform, got shape {arr.shape}")
    return arr


def _check_result(result, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, q, T_0_E)`` of a ``SimResult``, checked for shape and order."""
    try:
        t = np.asarray(result.t, dtype=float)
        q = np.asarray(result.q, dtype=float)
        T = np.asarray(result.T_0_E, dtype=float)
    except AttributeError as exc:
        raise ShapeError(f"expected a SimResult with t, q and T_0_E: {exc}") from None
    n = len(t)
    if t.ndim != 1 or n == 0 or q.shape != (n, robot.nq) or T.shape != (n, 4, 4):
        raise ShapeError(
            f"SimResult arrays must be t (N,), q (N, {robot.nq}), T_0_E (N, 4, 4); "
            f"got {t.shape}, {q.shape}, {T.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q)) and np.all(np.isfinite(T))):
        raise ShapeError("SimResult contains NaN or inf (a diverged run? view its .partial up to the failure)")
    if np.any(np.diff(t) < 0):
        raise ShapeError("SimResult times t must be non-decreasing")
    return t, q, T


def export_html(
    result,
    path: str | Path,
    *,
    robot: Robot | None = None,
    speed: float = 1.0,
    fps: float = DEFAULT_FPS,
) -> Path:
    """Write ``result`` as one self-contained animated HTML file (a server runs meanwhile)."""
    with Viewer(robot) as viewer:
        viewer.animate(result, speed=speed, fps=fps)
        return viewer.save_html(path)


# Chromium flags for software WebGL (meshcat needs WebGL; headless machines have no GPU).
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-background-networking",
)
_PAGE_HOOK = 'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'
_COMMAND_MARK = 'fetch("data:application/octet-binary;base64,'
_COUNTER = (
    "window.__commandsDone = 0; { const handle = viewer.handle_command_bytearray.bind(viewer);"
    " viewer.handle_command_bytearray = (b) => { handle(b); window.__commandsDone++; }; }"
)


def find_browser() -> tuple[str, str] | None:
    """Paths of a Chromium binary and its chromedriver, or None when either is missing."""
    import shutil

    browser = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


def chromium(size: tuple[int, int] = (960, 640), profile_dir: str | Path | None = None):
    """A selenium driver for headless Chromium on software WebGL, with a fixed viewport.

    The caller quits it. ``profile_dir`` (a fresh folder) is the browser profile.
    """
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise ViewerError("rendering needs selenium (pip install selenium)") from None
    found = find_browser()
    if found is None:
        raise ViewerError("rendering needs chromium and chromedriver on PATH")
    options = webdriver.ChromeOptions()
    options.binary_location = found[0]
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    if profile_dir is not None:
        options.add_argument(f"--user-data-dir={profile_dir}")
    # Explicit paths: selenium must not go looking for (or downloading) a driver.
    driver = webdriver.Chrome(options=options, service=Service(found[1]))
    try:
        width, height = size
        driver.execute_cdp_cmd(
            "Emulation.setDeviceMetricsOverride",
            {"width": int(width), "height": int(height), "deviceScaleFactor": 1, "mobile": False},
        )
    except BaseException:
        driver.quit()
        raise
    return driver


def next_frames(driver) -> None:
    """Return once the page has drawn two more animation frames."""
    driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        " requestAnimationFrame(() => requestAnimationFrame(() => done()));"
    )


def render_png(
    html_path: str | Path,
    times_s=(0.0,),
    *,
    size: tuple[int, int] = (960, 640),
    script: str | None = None,
    timeout_s: float = 30.0,
) -> list[bytes]:
    """Screenshots (PNG bytes) of an exported page in headless Chromium, one per playback time.

    ``times_s`` are seconds of the page's animation (sim time / speed). ``script`` is
    JavaScript run once the scene is loaded (``viewer`` is meshcat's viewer object).
    Needs ``selenium`` and a Chromium with chromedriver; runs on software WebGL.
    The page is loaded from a copy that counts meshcat's applied commands, so each shot
    waits until the whole scene is in place and two frames have been drawn.
    """
    html = Path(html_path).read_text()
    if _PAGE_HOOK not in html:
        raise ViewerError(f"{html_path} is not a page exported by meshcat 0.3 (no viewer set-up found)")
    n_commands = html.count(_COMMAND_MARK)
    shots = []
    with tempfile.TemporaryDirectory(prefix="inertial_dr_render_") as tmp:
        page = Path(tmp) / "page.html"
        page.write_text(html.replace(_PAGE_HOOK, _PAGE_HOOK + _COUNTER, 1))
        driver = chromium(size, Path(tmp) / "profile")
        try:
            driver.set_script_timeout(timeout_s)
            driver.get(page.as_uri())
            deadline = time.monotonic() + timeout_s
            while driver.execute_script("return window.__commandsDone") < n_commands:
                if time.monotonic() > deadline:
                    raise ViewerError(f"the page did not finish loading its scene within {timeout_s:.0f} s")
                time.sleep(0.05)
            if script:
                driver.execute_script(script)
            for t in times_s:
                driver.execute_script(
                    "viewer.animator.pause(); viewer.animator.seek(arguments[0]); viewer.set_dirty();", float(t)
                )
                next_frames(driver)
                shots.append(driver.get_screenshot_as_png())
        finally:
            driver.quit()
    return shots


def _main(argv: list[str]) -> int:
    if len(argv) == 3 and argv[0] == "--serve":
        return _serve(argv[1], int(argv[2]) if argv[2] else None)
    print("usage: python -m inertial_dr.viz.viewer --serve HOST PORT|''", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
