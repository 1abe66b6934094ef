"""The meshcat viewer: scene contents against independent kinematics (yourdfpy), frame
scheduling against brute force, the server's binding and clean-up checked from /proc,
and the exported page rendered in a real headless Chromium."""

from __future__ import annotations

import base64
import io
import ipaddress
import math
import os
import re
import signal
import fcntl
import socket
import struct
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass

import numpy as np
import pytest
import umsgpack
import yourdfpy

import inertial_dr.viz.viewer as V
from inertial_dr.robots import load_robot, with_roles
from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.cli import main as cli_main
from inertial_dr.core.errors import ConfigurationError, ShapeError, ViewerError
from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.sim.loop import SimResult, simulate

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="checks sockets and processes in /proc")


# ------------------------------------------------------------------------------ helpers


def scene_commands(html: str) -> list[dict]:
    """The meshcat commands a static page replays, decoded from their base64 msgpack."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    return {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in commands if c["type"] == "set_transform"}


def listening(port: int) -> list[str]:
    """Local addresses with a TCP socket in LISTEN state on ``port`` (IPv4 and IPv6)."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            next(f)
            for line in f:
                local, state = line.split()[1], line.split()[3]
                addr_hex, port_hex = local.split(":")
                if state == "0A" and int(port_hex, 16) == port:
                    raw = bytes.fromhex(addr_hex)
                    # /proc stores each 32-bit word in host (little-endian) order.
                    raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
                    found.append(str(ipaddress.ip_address(raw)))
    return found


def other_addresses() -> list[str]:
    """This machine's non-loopback IPv4 addresses that a socket can be bound to."""
    addrs = set()
    try:
        addrs.update(i[4][0] for i in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET))
    except OSError:
        pass
    # Every interface's address, read locally with SIOCGIFADDR: no traffic leaves the machine.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for _, name in socket.if_nameindex():
            try:
                packed = fcntl.ioctl(s.fileno(), 0x8915, struct.pack("256s", name.encode()[:15]))
            except OSError:
                continue  # no IPv4 address on this interface
            addrs.add(socket.inet_ntoa(packed[20:24]))
    return sorted(a for a in addrs if not ipaddress.ip_address(a).is_loopback)


def answers(address: str, port: int) -> bool:
    try:
        with socket.create_connection((address, port), timeout=2):
            return True
    except OSError:
        return False


def alive(pid: int) -> bool:
    """True while ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def wait_gone(pid: int, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while alive(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def server_children(parent: int) -> list[int]:
    """Live meshcat server processes whose parent is ``parent``."""
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmd = f.read()
        except (FileNotFoundError, ProcessLookupError, ValueError):
            continue
        if ppid == parent and b"inertial_dr.viz.viewer" in cmd and alive(int(entry)):
            pids.append(int(entry))
    return pids


def port_of(url: str) -> int:
    return int(re.search(r":(\d+)/", url).group(1))


@dataclass
class Run:
    """A hand-made trajectory with the SimResult fields the viewer reads."""

    t: np.ndarray
    q: np.ndarray
    T_0_E: np.ndarray
    T_0_E_desired: np.ndarray


def pan_sweep(robot, q0, duration=2.0, dt=0.0036, amplitude=0.5) -> Run:
    t = np.arange(0.0, duration + 1e-12, dt)
    q = np.tile(q0, (t.size, 1))
    q[:, 1] = amplitude * np.sin(2 * np.pi * t / duration)
    T = np.array([frame_pose(robot, qi, "E") for qi in q])
    return Run(t, q, T, frame_pose(robot, q0, "E"))


def turning_run(robot, name: str, duration=2.0, dt=0.01, angle=0.5) -> SimResult:
    """A saved-run-shaped SimResult of ``robot`` (named ``name`` in its meta): from its nominal
    configuration, its first revolute joint (the cart's pan, an arm's shoulder) turns ``angle``
    rad between 0.5 s and 1 s."""
    model = robot.model
    joint = next(model.getJointId(j) for j in robot.base_joints + robot.arm_joints
                 if model.joints[model.getJointId(j)].shortname().startswith("JointModelR"))
    t = np.arange(0.0, duration + 1e-12, dt)
    q = np.tile(robot.nominal_q, (t.size, 1))
    q[:, model.joints[joint].idx_q] += angle * np.clip((t - 0.5) / 0.5, 0.0, 1.0)
    T = np.array([frame_pose(robot, qi, robot.roles.tool) for qi in q])
    n, nv = t.size, robot.nv
    zeros = np.zeros((n, nv))
    return SimResult(t=t, q=q, v=zeros, tau=zeros, q_setpoint=q.copy(), T_0_E=T, T_0_E_desired=T[0],
                     error=np.zeros((n, 4)), delta_theta_d=np.zeros((n, 6)), meta={"robot": name})


@pytest.fixture(scope="module")
def viewer(robot):
    with V.Viewer(robot) as v:
        yield v


@pytest.fixture(scope="module")
def step_run(robot) -> SimResult:
    """A real closed-loop run: 30° pan step at 0.5 s with rejection, 2 s."""
    return simulate(X.scenario("step_30deg", duration_s=2.0), robot=robot)


# ---------------------------------------------------------------- scheduling (no server)


@pytest.mark.parametrize("speed,fps", [(1.0, 30.0), (0.5, 30.0), (3.0, 24.0), (1.0, 7.0), (0.02, 30.0)])
def test_keyframes_show_the_last_sample_at_or_before_each_frame(speed, fps):
    t = np.cumsum(np.r_[0.0, np.random.default_rng(1).uniform(0.001, 0.01, 400)])
    frames, samples = V.keyframes(t, speed, fps)
    # Oracle: every frame of the grid, brute force; a final frame shows the last sample.
    expected = []
    k = 0
    while t[0] + k * speed / fps <= t[-1] + 1e-12:
        frame_t = t[0] + k * speed / fps
        expected.append(max(i for i in range(t.size) if t[i] <= frame_t + 1e-9))
        k += 1
    if expected[-1] != t.size - 1:
        expected.append(t.size - 1)
    assert np.all(np.diff(frames) > 0) and frames[0] == 0 and frames[-1] == len(expected) - 1
    # the animation holds each key until the next one
    shown = samples[np.searchsorted(frames, np.arange(len(expected)), side="right") - 1]
    assert shown.tolist() == expected
    assert len(frames) <= 2 * len(set(expected))  # slow motion costs keys per sample, not per frame


def test_playback_limits_are_checked_from_the_numbers_before_anything_is_allocated():
    import tracemalloc

    t = np.arange(0.0, 16.0, 0.0036)
    tracemalloc.start()
    try:
        for speed in (1e-300, 1e-6):
            with pytest.raises(ConfigurationError, match="raise --speed"):
                V.check_playback(t[-1], speed, 30.0, len(t))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000
    # frames: duration / speed × fps slots and a final frame, capped by the samples
    assert V.check_playback(2.0, 0.5, 30.0) == 122
    assert V.check_playback(2.0, 0.01, 30.0, n_samples=556) == 556
    n = V.MAX_ANIMATION_FRAMES + 1
    with pytest.raises(ConfigurationError, match=f"{n} frames .* exceed {V.MAX_ANIMATION_FRAMES}: raise --speed"):
        V.check_playback(100.0, 0.1, 30.0, n_samples=n)


class _Recorder:
    def __init__(self, clock=None):
        self.samples = []
        self.wall = []
        self.clock = clock

    def draw(self, q, T_0_E=None):
        self.samples.append(np.array(q, dtype=float)[0])
        if self.clock is not None:
            self.wall.append(self.clock.now)


class _FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now

    def sleep(self, s):
        assert s >= 0
        self.now += s


def test_live_drawer_draws_the_first_sample_of_each_frame_slot_and_flushes_the_last():
    rec = _Recorder()
    drawer = V.LiveDrawer(rec, fps=30.0)
    t = np.arange(0.0, 2.0, 0.0036)
    for ti in t:
        drawer(ti, np.full(9, ti), np.eye(4))
    drawer.flush()
    # Oracle: one draw per distinct slot floor(t·fps), at the slot's first sample, plus the last sample.
    slots = np.floor(t * 30.0 + 1e-9)
    first_of_slot = t[np.r_[True, slots[1:] != slots[:-1]]]
    expected = list(first_of_slot) + ([t[-1]] if t[-1] != first_of_slot[-1] else [])
    assert np.allclose(rec.samples, expected)
    assert drawer.frames_drawn == len(expected)
    assert len(first_of_slot) <= math.floor(t[-1] * 30.0) + 1  # never above the cap


def test_live_drawer_with_speed_holds_the_run_to_the_wall_clock():
    clock = _FakeClock()
    rec = _Recorder(clock)
    drawer = V.LiveDrawer(rec, fps=30.0, speed=2.0, clock=clock, sleep=clock.sleep)
    for ti in np.arange(0.0, 3.0, 0.0036):  # the "simulation" itself takes no time
        drawer(ti, np.full(9, ti), np.eye(4))
    sim = np.array(rec.samples)
    assert np.allclose(np.array(rec.wall) - 100.0, sim / 2.0)
    # 30 frames per wall-clock second at speed 2: one per 1/15 s of simulated time
    slots = np.floor(sim * 15.0 + 1e-9)
    assert np.all(np.diff(slots) == 1) and slots[0] == 0


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "fast"])
def test_rates_must_be_positive_finite_numbers(bad):
    with pytest.raises(ConfigurationError):
        V.LiveDrawer(_Recorder(), fps=bad)
    with pytest.raises(ConfigurationError):
        V.LiveDrawer(_Recorder(), speed=bad)


# ------------------------------------------------------------------------- scene contents


def test_drawn_scene_matches_independent_urdf_kinematics(viewer, robot, q_nominal):
    q = q_nominal.copy()
    q[:3] = [0.4, 0.3, -0.1]
    q[4] += 0.2
    viewer.reset()
    viewer.draw(q)
    tf = transforms(scene_commands(viewer.static_html()))

    urdf = yourdfpy.URDF.load(str(robot.source), load_meshes=False, build_collision_scene_graph=False)
    urdf.update_cfg(q)
    checked = 0
    for link in urdf.robot.links:
        T_0_link = urdf.get_transform(link.name, "link_0")
        for i, visual in enumerate(link.visuals):
            origin = np.eye(4) if visual.origin is None else visual.origin
            assert np.allclose(tf[f"/meshcat/robot/visuals/{link.name}_{i}"], T_0_link @ origin, atol=1e-9)
            checked += 1
    assert checked == 16

    assert np.allclose(tf["/meshcat/markers/actual"], urdf.get_transform("link_E", "link_0"), atol=1e-9)
    # the base marker rides on the link the last base joint moves
    assert robot.frame_id(V.base_marker_frame(robot)) == robot.frame_id("3")
    assert np.allclose(tf["/meshcat/markers/base"], urdf.get_transform("link_3", "link_0"), atol=1e-9)


def test_held_still_marker_is_the_reference_tool_point_turned_with_the_pan(viewer, robot, q_nominal):
    viewer.reset(reference_q=q_nominal)
    q = q_nominal.copy()
    q[1] = 0.4  # pan only
    q[5] -= 0.3  # arm motion must not move the carried point
    viewer.draw(q)
    tf = transforms(scene_commands(viewer.static_html()))
    axis = frame_pose(robot, q_nominal, "2")[:3, 3]  # the pan axis is vertical through frame 2
    p = frame_pose(robot, q_nominal, "E")[:3, 3] - axis
    c, s = math.cos(0.4), math.sin(0.4)
    expected = axis + np.array([c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
    assert np.allclose(tf["/meshcat/markers/held"][:3, 3], expected, atol=1e-9)


def test_markers_follow_the_roles_of_a_robot_without_a_base(q_nominal):
    arm = with_roles(load_robot(base_joints=()), tool="9")  # no base joints, the tool on the wrist flange
    assert V.base_marker_frame(arm) is None
    q = q_nominal.copy()
    q[1] = 0.4
    q[5] -= 0.3
    with V.Viewer(arm) as v:
        v.reset(reference_q=q_nominal)
        v.draw(q)
        tf = transforms(scene_commands(v.static_html()))
    urdf = yourdfpy.URDF.load(str(arm.source), load_meshes=False, build_collision_scene_graph=False)
    urdf.update_cfg(q)
    assert np.allclose(tf["/meshcat/markers/actual"], urdf.get_transform("link_9", "link_0"), atol=1e-9)
    assert not [p for p in tf if p.startswith("/meshcat/markers/base")]
    urdf.update_cfg(q_nominal)  # nothing moves the base: held still, the tool stays where it started
    assert np.allclose(tf["/meshcat/markers/held"][:3, 3], urdf.get_transform("link_9", "link_0")[:3, 3], atol=1e-9)


def test_default_camera_sees_every_link_of_the_nominal_robot(robot):
    target, eye = V.default_camera(robot)
    urdf = yourdfpy.URDF.load(str(robot.source), load_meshes=False, build_collision_scene_graph=False)
    urdf.update_cfg(robot.nominal_q)
    points = np.array([urdf.get_transform(link.name, "link_0")[:3, 3] for link in urdf.robot.links])
    axis = (target - eye) / np.linalg.norm(target - eye)
    rays = (points - eye) / np.linalg.norm(points - eye, axis=1, keepdims=True)
    # meshcat's default camera has a 75° vertical field of view: keep every link well inside it
    assert np.degrees(np.arccos(np.clip(rays @ axis, -1, 1))).max() < 30
    assert np.linalg.norm(target - points.mean(axis=0)) < 0.5 * np.ptp(points, axis=0).max()
    assert eye[2] > points[:, 2].max()  # from above


def test_desired_triad_is_shown_at_the_desired_pose_and_hidden_without_one(viewer, robot, q_nominal):
    T_d = frame_pose(robot, q_nominal, "E")
    viewer.reset(desired=T_d)
    cmds = scene_commands(viewer.static_html())
    assert np.allclose(transforms(cmds)["/meshcat/markers/desired"], T_d)
    visible = [c["value"] for c in cmds if c["type"] == "set_property" and c["path"] == "/meshcat/markers/desired"]
    assert visible[-1] is True
    viewer.reset()
    cmds = scene_commands(viewer.static_html())
    visible = [c["value"] for c in cmds if c["type"] == "set_property" and c["path"] == "/meshcat/markers/desired"]
    assert visible[-1] is False


def test_animation_keyframes_follow_the_run(viewer, step_run):
    n = viewer.animate(step_run, speed=0.5, fps=20.0)
    # frame k shows the last sample at or before k × 0.5 / 20 s (samples every 3.6 ms: each frame a new one)
    t = step_run.t
    idx = [int(np.flatnonzero(t <= t[0] + k * 0.025 + 1e-9)[-1]) for k in range(int((t[-1] - t[0]) / 0.025 + 1e-9) + 1)]
    idx += [] if idx[-1] == len(t) - 1 else [len(t) - 1]
    assert n == len(idx)
    (anim,) = [c for c in scene_commands(viewer.static_html()) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert clips["/meshcat/markers/actual"]["fps"] == 20.0
    (pos,) = [tr for tr in clips["/meshcat/markers/actual"]["tracks"] if tr["name"] == ".position"]
    assert [k["time"] for k in pos["keys"]] == list(range(n))
    values = np.array([k["value"] for k in pos["keys"]])
    assert np.allclose(values, step_run.T_0_E[idx, :3, 3])
    robot_clips = [p for p in clips if p.startswith("/meshcat/robot/visuals/")]
    assert len(robot_clips) == 16


def test_replay_keeps_wall_clock_time_by_skipping_samples(viewer, robot, q_nominal, monkeypatch):
    run = pan_sweep(robot, q_nominal, duration=2.0)
    run.q[:, 0] = np.arange(len(run.t)) * 1e-5  # the track position tells which sample is drawn
    clock = _FakeClock()
    drawn = []

    def slow_draw(q, T_0_E=None):  # each frame costs 81.7 ms of wall time (never exactly on a sample)
        drawn.append(int(round(q[0] / 1e-5)))
        clock.now += 0.0817

    monkeypatch.setattr(viewer, "draw", slow_draw)
    frames = viewer.replay(run, speed=0.5, fps=30.0, clock=clock, sleep=clock.sleep)
    duration_wall = (run.t[-1] - run.t[0]) / 0.5
    assert drawn[0] == 0 and drawn[-1] == len(run.t) - 1
    assert np.all(np.diff(drawn) > 0)
    assert frames == len(drawn) <= duration_wall / 0.0817 + 2  # samples skipped to keep up
    # each frame shows the sample due when it started: sim time = 0.5 × elapsed wall time
    starts = 100.0 + 0.0817 * np.arange(len(drawn) - 1)
    assert np.allclose(run.t[drawn[:-1]], [run.t[run.t <= 0.5 * (w - 100.0)][-1] for w in starts])
    assert clock.now - 100.0 == pytest.approx(duration_wall, abs=0.1)


def _expected_live_draws(t: np.ndarray, fps: float) -> int:
    slots = np.floor((t - t[0]) * fps + 1e-9)
    firsts = np.r_[True, slots[1:] != slots[:-1]]
    return int(firsts.sum()) + (0 if firsts[-1] else 1)  # + the flushed last sample


def test_watch_draws_a_live_run_and_shows_the_simulators_desired_pose(viewer, robot, monkeypatch):
    desired = []
    real_reset = viewer.reset
    monkeypatch.setattr(viewer, "reset", lambda d=None, reference_q=None: (desired.append(d), real_reset(d))[1])
    draws = []
    real_draw = viewer.draw
    monkeypatch.setattr(viewer, "draw", lambda q, T=None: (draws.append(1), real_draw(q, T))[1])
    result = viewer.watch(X.scenario("step_10deg", duration_s=0.5), speed=None, fps=30.0)
    assert np.allclose(desired[-1], result.T_0_E_desired)
    assert len(draws) == _expected_live_draws(result.t, 30.0)


@pytest.mark.parametrize(
    "change,match",
    [
        (dict(q=np.zeros((2, 9))), "SimResult arrays"),
        (dict(T_0_E=np.zeros((3, 3, 3))), "SimResult arrays"),
        (dict(t=np.array([0.0, 0.2, 0.1])), r"times t must increase: sample 2 \(t = 0.1 s\) follows t = 0.2 s"),
        (dict(q=np.full((3, 9), np.nan)), "NaN"),
    ],
)
def test_bad_results_are_refused_with_a_clear_message(viewer, change, match):
    run = dict(t=np.array([0.0, 0.1, 0.2]), q=np.zeros((3, 9)), T_0_E=np.tile(np.eye(4), (3, 1, 1)),
               T_0_E_desired=np.eye(4))
    run.update(change)
    with pytest.raises(ShapeError, match=match):
        viewer.animate(Run(**run))


ONE_JOINT = ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
             '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
TRIANGLE_STL = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n"


def _urdf_with_mesh(folder, mesh: str):
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "r.urdf"
    path.write_text(f'<robot name="r"><link name="a"/><link name="b"><visual><geometry><mesh filename="{mesh}"/>'
                    f'</geometry></visual></link>{ONE_JOINT}</robot>')
    return load_robot(path)


@pytest.mark.parametrize("mesh", ["../../../../../../etc/passwd", "/etc/passwd", "file:///etc/passwd",
                                  "package://r/../../../../../../etc/passwd", "meshes/../../outside.stl"])
def test_a_mesh_outside_the_urdfs_folder_is_refused_before_it_is_opened(tmp_path, mesh):
    from inertial_dr.core.errors import URDFError

    before = server_children(os.getpid())
    robot = _urdf_with_mesh(tmp_path / "robot", mesh)
    with pytest.raises(URDFError, match=rf"^{re.escape(str(robot.source))}: the mesh {re.escape(mesh)} of link 'b' "
                                        r"resolves to .*, outside the URDF's folder"):
        V.Viewer(robot)
    assert server_children(os.getpid()) == before


def test_a_mesh_inside_the_urdfs_folder_is_read(tmp_path):
    from inertial_dr.robots.geometry import load_visual_model

    (tmp_path / "robot" / "meshes").mkdir(parents=True)
    (tmp_path / "robot" / "meshes" / "tri.stl").write_text(TRIANGLE_STL)
    for mesh in ("meshes/tri.stl", "package://meshes/tri.stl"):
        robot = _urdf_with_mesh(tmp_path / "robot", mesh)
        assert load_visual_model(robot).ngeoms == 1


def test_notebook_display_embeds_the_live_page(viewer):
    html = viewer._repr_html_()
    assert f'src="{viewer.url}"' in html and "<iframe" in html
    assert viewer.jupyter_cell().data == html


def test_view_command_refuses_bad_options_before_starting_a_server(tmp_path, capsys, step_run):
    before = server_children(os.getpid())
    assert cli_main(["view", "--load", str(tmp_path / "missing.npz")]) == 2
    assert "no saved run at" in capsys.readouterr().err
    text = tmp_path / "notes.npz"
    text.write_text("not an archive\n")
    assert cli_main(["view", "--load", str(text)]) == 2
    assert capsys.readouterr().err == f"inertial-dr: error: {text} is not a saved run (expected an .npz written by `simulate --save`)\n"
    for bad, message in ((["--speed", "0"], "must be a positive number"), (["--speed", "nan"], "must be a positive number"),
                         (["--fps", "-3"], "must be between 1 and 240 frames per second, got -3")):
        with pytest.raises(SystemExit) as exc:
            cli_main(["view", *bad])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err
    # A playback of centuries (or of 1e-300 speed) is refused from the numbers, before any frame is built.
    saved = step_run.save(tmp_path / "run.npz")
    for args in (["--load", str(saved), "--speed", "1e-6", "--html", str(tmp_path / "x.html")],
                 ["--load", str(saved), "--speed", "1e-300", "--no-wait"], ["--speed", "1e-6", "--no-wait"]):
        assert cli_main(["view", *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("inertial-dr: error: playing ") and "raise --speed" in err and err.count("\n") == 1
    assert not (tmp_path / "x.html").exists()
    # An address of another machine (TEST-NET-1, RFC 5737): one line, found by binding locally (no traffic).
    assert cli_main(["view", "--load", str(saved), "--host", "192.0.2.1", "--no-wait"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("inertial-dr: error: cannot listen on 192.0.2.1: ") and err.count("\n") == 1
    assert server_children(os.getpid()) == before


# ----------------------------------------------------------------- server and processes


def test_server_answers_on_loopback_only(viewer):
    port = port_of(viewer.url)
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/static/", timeout=5) as r:
        assert r.status == 200 and b"MeshCat" in r.read()
    assert listening(port) == ["127.0.0.1"]
    zmq_port = int(viewer._server.zmq_url.rsplit(":", 1)[1])
    assert listening(zmq_port) == ["127.0.0.1"]
    for address in other_addresses():
        assert not answers(address, port)


@pytest.mark.parametrize("host", ["0.0.0.0", ""])
def test_wide_host_warns_and_listens_everywhere_but_keeps_commands_local(robot, host):
    with pytest.warns(UserWarning, match="anyone who can reach"):
        v = V.Viewer(robot, host=host)
    with v:
        port = v._server.port
        assert "0.0.0.0" in listening(port)  # "" also listens on "::"
        assert listening(int(v._server.zmq_url.rsplit(":", 1)[1])) == ["127.0.0.1"]
        for address in other_addresses():
            assert answers(address, port)


def test_busy_port_gives_a_clear_error_and_leaves_no_process(robot):
    before = server_children(os.getpid())
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ViewerError, match=f"port {port} on 127.0.0.1 is already in use"):
            V.Viewer(robot, port=port)
    assert server_children(os.getpid()) == before


def test_page_url_puts_an_ipv6_address_in_brackets():
    assert V.page_url("::1", 7000) == "http://[::1]:7000/static/"
    assert V.page_url("127.0.0.1", 7001) == "http://127.0.0.1:7001/static/"
    assert V.page_url("0.0.0.0", 7002) == V.page_url("", 7002) == f"http://{socket.gethostname()}:7002/static/"


def test_ipv6_loopback_viewer_prints_a_url_that_opens(robot):
    try:
        with socket.socket(socket.AF_INET6) as s:
            s.bind(("::1", 0))
    except OSError:
        pytest.skip("no IPv6 loopback on this machine")
    with V.Viewer(robot, host="::1") as v:
        assert v.url == f"http://[::1]:{v._server.port}/static/"
        with urllib.request.urlopen(v.url, timeout=5) as r:  # the printed URL itself
            assert r.status == 200 and b"MeshCat" in r.read()
        found = listening(v._server.port)  # another viewer may hold the same port on 127.0.0.1
        assert "::1" in found and all(ipaddress.ip_address(a).is_loopback for a in found)


def test_wait_for_browser_gives_up_after_its_timeout_and_the_viewer_still_draws(viewer, q_nominal):
    assert viewer.wait_for_browser(timeout_s=0.3) is False
    viewer.draw(q_nominal)  # the command channel was renewed


def test_wait_closes_the_viewer_after_its_timeout(robot):
    v = V.Viewer(robot)
    pid = v.server_pid
    assert v.wait(timeout_s=0.2) is False
    assert v.closed and wait_gone(pid, 5.0)


def test_a_script_keeps_its_viewer_until_ctrl_c():
    code = ("import inertial_dr.viz.viewer as V; v = V.Viewer(); print(v.url, v.server_pid, flush=True); "
            "print('interrupted' if v.serve_forever() is None and v.closed else 'open', flush=True)")
    script = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url, pid = script.stdout.readline().split()
        # the script's last line is running: the page answers until Ctrl-C
        with urllib.request.urlopen(url, timeout=5) as r:
            assert r.status == 200
        assert script.poll() is None
        script.send_signal(signal.SIGINT)
        out, err = script.communicate(timeout=15)
    finally:
        if script.poll() is None:
            script.kill()
            script.wait()
    assert script.returncode == 0 and out == "interrupted\n" and "Traceback" not in err
    assert wait_gone(int(pid), 5.0)


def test_foreign_address_is_refused_in_one_line_before_starting_anything(robot):
    before = server_children(os.getpid())
    with pytest.raises(ViewerError, match=r"^cannot listen on 192\.0\.2\.1: [^\n]+$"):
        V.Viewer(robot, host="192.0.2.1")  # TEST-NET-1: no address of this machine (bound locally, no traffic)
    assert server_children(os.getpid()) == before


def test_unknown_host_is_refused_before_starting_anything(robot):
    before = server_children(os.getpid())
    with pytest.raises(ViewerError, match="unknown viewer host"):
        V.Viewer(robot, host="no-such-host.invalid")
    assert server_children(os.getpid()) == before


@pytest.mark.parametrize("how", ["close", "with", "interrupt"])
def test_no_server_outlives_the_viewer(robot, how):
    before = set(server_children(os.getpid()))
    if how == "close":
        v = V.Viewer(robot)
        pid, port = v.server_pid, port_of(v.url)
        assert alive(pid) and answers("127.0.0.1", port)
        v.close()
        v.close()  # idempotent
    else:
        with pytest.raises(KeyboardInterrupt if how == "interrupt" else RuntimeError):
            with V.Viewer(robot) as v:
                pid, port = v.server_pid, port_of(v.url)
                assert set(server_children(os.getpid())) - before == {pid}
                raise KeyboardInterrupt if how == "interrupt" else RuntimeError("boom")
    assert not alive(pid)
    assert not answers("127.0.0.1", port)
    assert set(server_children(os.getpid())) == before
    with pytest.raises(ViewerError, match="closed"):
        v.draw(np.zeros(9))


def test_server_exits_when_its_parent_is_killed():
    code = "import inertial_dr.viz.viewer as V, time; v = V.Viewer(); print(v.server_pid, flush=True); time.sleep(60)"
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(parent.stdout.readline())
        assert alive(pid)
    finally:
        parent.kill()  # SIGKILL: no Python clean-up runs in the parent
        parent.wait()
    assert wait_gone(pid), "the server outlived its killed parent"


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, 130)])
def test_view_command_stops_its_server_on_signals(tmp_path, step_run, sig, code):
    saved = step_run.save(tmp_path / "run.npz")
    cmd = [sys.executable, "-m", "inertial_dr.cli", "view", "--load", str(saved), "--no-wait", "--speed", "50"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        while "stays up until Ctrl-C" not in (lines[-1] if lines else ""):
            line = proc.stdout.readline()
            assert line, f"view exited early: {proc.stderr.read()}"
            lines.append(line)
        assert lines[0].startswith("viewer at http://127.0.0.1:")
        (server,) = server_children(proc.pid)
        proc.send_signal(sig)
        assert proc.wait(timeout=15) == code
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert wait_gone(server, 5.0)


# ---------------------------------------------------------------- real browser rendering


def _require_browser():
    """Skip only on a developer machine without Chromium; under CI a missing browser fails."""
    missing = []
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("selenium")
    if V.find_browser() is None:
        missing.append("chromium + chromedriver")
    if missing:
        message = f"real-browser test needs {', '.join(missing)}"
        if os.environ.get("CI"):
            pytest.fail(message + " (CI is set, so this is an error, not a skip)")
        pytest.skip(message)


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


#: Robots the exported page is rendered for (by ``load_robot`` name): the bundled PUMA (primitives)
#: and a meshed arm with continuous joints; INERTIAL_DR_ALL_ARMS=1 adds the other meshed arms
#: (each render takes 15-25 s of software WebGL on two cores).
ARMS = ["cart_puma", "kinova"] + (["ur5", "panda", "xarm7"] if os.environ.get("INERTIAL_DR_ALL_ARMS") else [])


@pytest.mark.parametrize("robot_name", ARMS)
def test_exported_page_renders_the_robot_in_headless_chromium(tmp_path, robot_name):
    _require_browser()
    run = turning_run(load_robot(robot_name), robot_name)
    saved = run.save(tmp_path / "run.npz")
    page = tmp_path / "run.html"
    assert cli_main(["view", "--load", str(saved), "--html", str(page)]) == 0  # the robot named in the run
    late = float(run.t[-1])  # speed 1: playback seconds = simulated seconds
    hide = "viewer.scene_tree.find(['meshcat']).object.visible = false;"
    shot0, shot0_again, shot_late = V.render_png(page, [0.0, 0.0, late], size=(640, 420))
    (background,) = V.render_png(page, [0.0], size=(640, 420), script=hide)
    a, a2, b, bg = map(_pixels, (shot0, shot0_again, shot_late, background))
    assert a.shape == (420, 640, 3)

    robot_region = np.abs(a - bg).max(axis=2) > 40  # pixels the robot and markers cover
    assert robot_region.mean() > 0.03  # the robot is there, not an empty or blank page
    assert np.abs(a[robot_region].mean(0) - bg[robot_region].mean(0)).max() > 30
    assert bg.std(axis=(0, 1)).max() > 5  # the background itself was drawn (WebGL works)

    # Same time twice: identical; after the joint turned: the robot region changed.
    assert np.abs(a - a2).max(axis=2).mean() < 1e-3
    changed = np.abs(a - b).max(axis=2) > 40
    assert changed.mean() > 0.002
    assert changed[~(robot_region | (np.abs(b - bg).max(axis=2) > 40))].mean() < 1e-3  # only where the robot is


def test_live_page_in_headless_chromium_shows_each_drawn_configuration(robot, q_nominal, tmp_path):
    _require_browser()
    import threading

    with V.Viewer(robot) as v:
        v.reset(desired=frame_pose(robot, q_nominal, "E"))
        v.draw(q_nominal)
        connected = []
        waiter = threading.Thread(target=lambda: connected.append(v.wait_for_browser(timeout_s=20)))
        waiter.start()
        driver = V.chromium((640, 420), tmp_path / "profile")
        try:
            driver.set_script_timeout(20)
            driver.get(v.url)
            waiter.join(25)
            assert connected == [True]

            def settled_shot():
                # websocket messages arrive asynchronously: wait until the count stops growing
                seen, stable = -1, 0
                while stable < 4:
                    n = driver.execute_script("return viewer.num_messages_received")
                    stable, seen = (stable + 1, n) if n == seen else (0, n)
                    time.sleep(0.05)
                V.next_frames(driver)
                return _pixels(driver.get_screenshot_as_png()), seen

            first, n_first = settled_shot()
            q = q_nominal.copy()
            q[1] = 0.6  # pan the platform; the arm stays: the whole robot above the cart turns
            v.draw(q)  # must not hang after a browser has connected
            second, n_second = settled_shot()
            v.draw(q)
            _, n_third = settled_shot()
        finally:
            driver.quit()
    assert n_first > 16 and n_second > n_first and n_third > n_second  # the drawing reached the page
    drawn = (np.abs(first - first.mean(axis=(0, 1))).max(axis=2) > 60).mean()
    assert drawn > 0.03
    assert (np.abs(first - second).max(axis=2) > 40).mean() > 0.01
