"""The scene: any robot drawn from its visual geometry through Pinocchio's ``MeshcatVisualizer``,
with markers for the tool and the base, played live, replayed or animated.

Markers (frames by the robot's roles, so any arm on any base works):

* **desired** (translucent triad): the tool pose to hold in inertial space;
* **actual** (solid triad on ``robot.roles.tool``) and its **trail** (orange line);
* **base** (yellow bar along x of the frame moved by the last base joint, e.g. the cart's pan
  and tilt head): the base motion the disturbance causes; none for a fixed arm;
* **held still** (magenta ball and trail): where the tool would be carried if the arm kept its
  initial joint angles while the base moves, i.e. the motion the arm has to cancel.
"""

from __future__ import annotations

import contextlib
import io
import threading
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
import zmq

from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ShapeError, ViewerError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.robots import Robot, load_robot
from inertial_dr.robots.deck import with_deck_plate
from inertial_dr.robots.geometry import load_visual_model
from inertial_dr.robots.spacecraft import with_bus_geometry
from inertial_dr.viz.viewer.markers import (
    BALL_RADIUS, BASE_BAR_LENGTH, BASE_BAR_WIDTH, BASE_COLOR, HELD_COLOR, TRAIL_COLOR, TRIAD_LENGTH,
    TRIAD_WIDTH, add_triad, base_marker_frame, default_camera, robot_size)
from inertial_dr.viz.viewer.playback import DEFAULT_FPS, LiveDrawer, check_playback, check_rate, keyframes
from inertial_dr.viz.viewer.runs import check_result
from inertial_dr.viz.viewer.server import DEFAULT_HOST, Server, check_host

_REPLY_TIMEOUT_MS = 20_000
_BROWSER_POLL_S = 0.1


def _check_pose(T, name: str) -> np.ndarray:
    try:
        arr = np.asarray(T, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a 4×4 homogeneous transform: {exc}") from None
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be a finite 4×4 homogeneous transform, got shape {arr.shape}")
    return arr


class Viewer:
    """A robot in a meshcat scene served on ``http://host:port/static/``.

    Parameters
    ----------
    robot : Robot, optional
        Any robot with visual geometry (default: the bundled cart + PUMA).
    host : str
        Address the page listens on (default 127.0.0.1). ``""``, ``"0.0.0.0"`` or ``"::"``
        listen on every interface; any host other than loopback warns (anyone who can reach
        this machine can watch).
    port : int, optional
        Web port; None takes the first free one from 7000 (meshcat's rule).
    max_trail_points : int
        Points kept in each trail while drawing live (the cost of one draw stays bounded).

    Raises
    ------
    ViewerError
        The host is unknown or not this machine's, the port is busy, or the server did not start.
    ConfigurationError
        The port is not an integer in 1..65535.
    URDFError
        The robot's visual geometry cannot be read.
    """

    def __init__(
        self,
        robot: Robot | None = None,
        *,
        host: str = DEFAULT_HOST,
        port: int | None = None,
        max_trail_points: int = 2_000,
    ):
        from pinocchio.visualize import MeshcatVisualizer  # slow import (~0.7 s), only here

        self.robot = load_robot() if robot is None else robot
        self._tool = self.robot.roles.tool
        self._base_frame = base_marker_frame(self.robot)
        if not check_host(host):
            warnings.warn(
                f"the viewer listens on {repr(host) if host else 'every interface'}: anyone who can reach this machine "
                "can watch the scene", UserWarning, stacklevel=2)
        self.host = host
        visual_model = with_deck_plate(self.robot, with_bus_geometry(self.robot, load_visual_model(self.robot)))
        _, self._size = robot_size(self.robot)

        self._server = Server(host, port)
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
            self.set_camera(*default_camera(self.robot))
            self.reset()
        except BaseException:
            self.close()
            raise

    # -- server ------------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The page to open in a browser (every-interface hosts show this machine's name)."""
        return self._server.web_url

    @property
    def server_pid(self) -> int:
        """Process id of the meshcat server child."""
        return self._server.pid

    @property
    def closed(self) -> bool:
        """True once [`close`][inertial_dr.viz.viewer.scene.Viewer.close] has run."""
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
            raise ViewerError(f"the meshcat server stopped answering ({self._server.tail()})") from None

    def wait_for_browser(self, timeout_s: float | None = None) -> bool:
        """Block until a browser has the page open.

        Parameters
        ----------
        timeout_s : float, optional
            Longest wait (s); None waits until a browser connects (Ctrl-C stops it).

        Returns
        -------
        bool
            True when a browser is connected, False after ``timeout_s``.

        Raises
        ------
        ViewerError
            The viewer is closed, or its server stopped answering.
        """
        if timeout_s is not None:
            timeout_s = check_number(timeout_s, "timeout_s", minimum=0.0)
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self._send(self._browser_connected):
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(_BROWSER_POLL_S)
        return True

    def _browser_connected(self) -> bool:
        sock = self._vis.window.zmq_socket
        sock.send(b"wait")  # the server answers at once (see server.serve)
        return sock.recv() == b"ok"

    def wait(self, timeout_s: float | None = None) -> bool:
        """Keep the page up: block until Ctrl-C or ``timeout_s``, then close the viewer.

        The last line of a script that shows something, so the server does not stop when the
        script ends. Ctrl-C ends the wait quietly (no traceback).

        Parameters
        ----------
        timeout_s : float, optional
            Longest wait (s); None: until Ctrl-C.

        Returns
        -------
        bool
            True when interrupted by Ctrl-C, False when ``timeout_s`` passed.

        Raises
        ------
        ConfigurationError
            ``timeout_s`` is negative or not a number.
        """
        if timeout_s is not None:
            timeout_s = check_number(timeout_s, "timeout_s", minimum=0.0)
        try:
            threading.Event().wait(timeout_s)  # Ctrl-C interrupts it in the main thread
            return False
        except KeyboardInterrupt:
            return True
        finally:
            self.close()

    def serve_forever(self) -> None:
        """[`wait`][inertial_dr.viz.viewer.scene.Viewer.wait] with no timeout: keep the page up until Ctrl-C, then close the viewer."""
        self.wait(None)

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
        s = self._size
        markers = self._vis["markers"]
        add_triad(markers["desired"], 1.5 * TRIAD_LENGTH * s, 1.5 * TRIAD_WIDTH * s, 0.35)
        add_triad(markers["actual"], TRIAD_LENGTH * s, TRIAD_WIDTH * s, 1.0)
        if self._base_frame is not None:
            # A bar along x of the base's last moving link: its round parts (discs, pedestals)
            # hide a rotation otherwise.
            bar = markers["base"]["bar"]
            length = BASE_BAR_LENGTH * s
            bar.set_object(mg.Box([length, BASE_BAR_WIDTH * s, BASE_BAR_WIDTH * s]),
                           mg.MeshLambertMaterial(color=BASE_COLOR))
            bar.set_transform(mtf.translation_matrix([length / 2, 0.0, 0.0]))
        markers["held"].set_object(mg.Sphere(BALL_RADIUS * s), mg.MeshLambertMaterial(color=HELD_COLOR))

    def set_camera(self, target, position) -> None:
        """Point the default camera from ``position`` at ``target`` (both (3,) in frame 0, m)."""
        target = np.asarray(target, dtype=float)
        eye = np.asarray(position, dtype=float) - target
        self._send(self._vis["/Cameras/default"].set_transform, mtf.translation_matrix(target))
        # The camera node below is three.js's y-up frame: (x, y, z) -> (x, z, -y).
        self._send(
            self._vis["/Cameras/default/rotated/<object>"].set_property, "position", [eye[0], eye[2], -eye[1]]
        )

    def reset(self, desired=None, reference_q=None) -> None:
        """Clear the trails; show ``desired`` (4×4 T_0_E) or hide its triad.

        Parameters
        ----------
        desired : (4, 4) array, optional
            The desired tool pose.
        reference_q : (nq,) array, optional
            The configuration whose arm angles the "held still" marker keeps; by default the
            first sample drawn after the reset.
        """
        self._trail: list[np.ndarray] = []
        self._held_trail: list[np.ndarray] = []
        self._reference = None if reference_q is None else self.robot.check_q(reference_q, "reference_q")
        self._draw_line("trail", np.zeros((0, 3)), TRAIL_COLOR)
        self._draw_line("held_trail", np.zeros((0, 3)), HELD_COLOR)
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

    def held_still_point(self, q) -> np.ndarray:
        """Where the tool would be at ``q`` with the arm held at the reference configuration.

        The tool position (3,) in frame 0 (m) with the base coordinates of ``q`` and every other
        coordinate of the reference (see [`reset`][inertial_dr.viz.viewer.scene.Viewer.reset]).
        """
        held = self._reference.copy()
        held[self.robot.base_q] = np.asarray(q)[self.robot.base_q]
        return frame_pose(self.robot, held, self._tool)[:3, 3]

    def _place(self, target, q: np.ndarray, T_0_E: np.ndarray) -> np.ndarray:
        """Set every moving node's pose on ``target`` (the scene, or one animation frame).

        Returns the held-still tool position.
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
        if self._base_frame is not None:
            markers["base"].set_transform(frame_pose(self.robot, q, self._base_frame))
        held = self.held_still_point(q)
        markers["held"].set_transform(mtf.translation_matrix(held))
        return held

    def draw(self, q, T_0_E=None) -> None:
        """Show configuration ``q`` (nq,) and the tool pose ``T_0_E`` (default: forward kinematics)."""
        q = self.robot.check_q(q)
        T_0_E = frame_pose(self.robot, q, self._tool) if T_0_E is None else _check_pose(T_0_E, "T_0_E")
        if self._reference is None:
            self._reference = q.copy()
        held = self._send(self._place, self._vis, q, T_0_E)
        for trail, point in ((self._trail, T_0_E[:3, 3]), (self._held_trail, held)):
            trail.append(point.copy())
            if len(trail) > self._max_trail:  # keep the cost of one draw bounded
                del trail[: len(trail) - self._max_trail]
        self._draw_line("trail", np.array(self._trail), TRAIL_COLOR)
        self._draw_line("held_trail", np.array(self._held_trail), HELD_COLOR)

    # -- live, replay, animation -------------------------------------------------------

    def live(self, desired=None, fps: float = DEFAULT_FPS, speed: float | None = None) -> LiveDrawer:
        """An ``on_log(t, q, T_0_E)`` callback for ``simulate`` (see [`LiveDrawer`][inertial_dr.viz.viewer.playback.LiveDrawer]).

        Draws ``fps`` frames per second of simulated time (per wall-clock second when paced at
        ``speed``), skipping the samples in between; ``desired`` is shown as in [`reset`][inertial_dr.viz.viewer.scene.Viewer.reset].
        """
        self.reset(desired)
        return LiveDrawer(self, fps, speed)

    def watch(self, scenario, speed: float | None = 1.0, fps: float = DEFAULT_FPS):
        """Run ``simulate(scenario)`` on this viewer's robot, drawing it live.

        Parameters
        ----------
        scenario : Scenario
        speed : float or None
            Pace, × real time; None: as fast as it computes.
        fps : float
            Frames per second.

        Returns
        -------
        SimResult
            A diverged run is drawn up to the failure before its error propagates.

        Raises
        ------
        ConfigurationError
            The paced playback would be too long (see [`check_playback`][inertial_dr.viz.viewer.playback.check_playback]).
        """
        from inertial_dr.sim.loop import initial_configuration, simulate

        if speed is not None:
            check_playback(scenario.duration_s, speed, fps)
        q0 = initial_configuration(self.robot, scenario)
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

        Frames come at most ``fps`` per wall-clock second; when drawing falls behind, samples
        are skipped so the replay keeps time.

        Returns
        -------
        int
            The number of frames drawn.

        Raises
        ------
        ShapeError
            The result does not fit this viewer's robot.
        ConfigurationError
            A rate is bad or the playback too long (see [`check_playback`][inertial_dr.viz.viewer.playback.check_playback]).
        """
        t, q, T = check_result(result, self.robot)
        check_playback(t[-1] - t[0], speed, fps, len(t))
        period = 1.0 / check_rate(fps, "fps")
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

        Frame k of the animation (1/``fps`` s of playback each) shows the last sample at or
        before ``speed`` × k/``fps`` s (see [`keyframes`][inertial_dr.viz.viewer.playback.keyframes]). The trails are drawn whole.

        Returns
        -------
        int
            The number of keyframes.

        Raises
        ------
        ShapeError
            The result does not fit this viewer's robot.
        ConfigurationError
            A rate is bad or the animation too long (see [`check_playback`][inertial_dr.viz.viewer.playback.check_playback]).
        """
        t, q, T = check_result(result, self.robot)
        check_playback(t[-1] - t[0], speed, fps, len(t))
        frames, samples = keyframes(t, speed, fps)
        self.reset(result.T_0_E_desired, q[0])
        self.draw(q[0], T[0])  # the still scene before the animation starts
        self._trail = list(T[:, :3, 3])
        self._held_trail = [self.held_still_point(qi) for qi in q]
        self._draw_line("trail", np.array(self._trail), TRAIL_COLOR)
        self._draw_line("held_trail", np.array(self._held_trail), HELD_COLOR)
        anim = meshcat.animation.Animation(default_framerate=fps)
        for k, i in zip(frames.tolist(), samples.tolist()):
            with anim.at_frame(self._vis, k) as frame:
                self._place(frame, q[i], T[i])
        self._send(self._vis.set_animation, anim, play, 1)
        return len(frames)

    # -- export ------------------------------------------------------------------------

    def static_html(self) -> str:
        """The scene (with its animation, if any) as one self-contained HTML page."""
        return self._send(self._vis.static_html)

    def save_html(self, path: str | Path) -> Path:
        """Write [`static_html`][inertial_dr.viz.viewer.scene.Viewer.static_html] to ``path`` atomically; it opens from disk, no server.

        Returns
        -------
        Path
            The file written.
        """
        return atomic_write_text(path, self.static_html())


def export_html(
    result,
    path: str | Path,
    *,
    robot: Robot | None = None,
    speed: float = 1.0,
    fps: float = DEFAULT_FPS,
) -> Path:
    """Write ``result`` as one self-contained animated HTML file (a server runs meanwhile).

    Parameters
    ----------
    result : SimResult
    path : path
        The HTML file to write (atomically).
    robot : Robot, optional
        The robot the run was computed on (default: ``load_robot(result.meta.get("robot"))``).
    speed, fps : float
        Playback speed (× real time) and frames per second.

    Returns
    -------
    Path
        The file written.
    """
    if robot is None:
        robot = load_robot(getattr(result, "meta", {}).get("robot"))
    t, _, _ = check_result(result, robot)
    check_playback(t[-1] - t[0], speed, fps, len(t))  # before a server starts
    with Viewer(robot) as viewer:
        viewer.animate(result, speed=speed, fps=fps)
        return viewer.save_html(path)
