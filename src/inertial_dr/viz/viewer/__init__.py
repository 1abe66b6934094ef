"""Browser 3-D view of any robot: live, replayed, or exported to one HTML file (meshcat).

The robot is drawn from its visual geometry ([`inertial_dr.robots.geometry.load_visual_model`][inertial_dr.robots.geometry.load_visual_model])
through Pinocchio's ``MeshcatVisualizer``; markers follow the robot's frame roles (tool, base),
see [`inertial_dr.viz.viewer.scene`][inertial_dr.viz.viewer.scene]. Ways to use it::

    with Viewer(robot) as viewer:                # a meshcat server on 127.0.0.1
        print(viewer.url)                        # open it in a browser
        result = viewer.watch(scenario)          # simulate(..., on_log=viewer.live(...)), drawn live
        viewer.replay(result, speed=0.5)         # wall-clock paced, half speed
        viewer.animate(result)                   # meshcat animation (scrub in the page)
        viewer.save_html("run.html")             # one self-contained file, no server needed

    export_html(result, "run.html")              # the last two lines in one call

    result, robot = load_run("run.npz")          # a run saved by `simulate --save`, with its robot

A script ends, and with it the server, as soon as its last line has run. To keep the page up,
end the script with [`Viewer.wait`][inertial_dr.viz.viewer.scene.Viewer.wait] (or [`Viewer.serve_forever`][inertial_dr.viz.viewer.scene.Viewer.serve_forever]), which blocks until
Ctrl-C and then closes the viewer::

    from inertial_dr.studies.cirsse130 import cases
    from inertial_dr.viz.viewer import Viewer

    viewer = Viewer()
    print("open", viewer.url)
    if viewer.wait_for_browser(timeout_s=60):    # False if nobody opened the page in a minute
        viewer.watch(cases.scenario("step_30deg", duration_s=2.0))
    viewer.serve_forever()                       # until Ctrl-C

The meshcat server runs as a child process ([`server`][inertial_dr.viz.viewer.server]; started as
``python -m inertial_dr.viz.viewer --serve HOST PORT``). Its page listens on ``host``; its command
channel is always on 127.0.0.1. It ends with [`Viewer.close`][inertial_dr.viz.viewer.scene.Viewer.close] (or the ``with`` block,
[`Viewer.wait`][inertial_dr.viz.viewer.scene.Viewer.wait], interpreter exit), and by itself when this process dies, even by SIGKILL.
Headless-Chromium screenshots of an exported page: [`render_png`][inertial_dr.viz.viewer.browser.render_png]
([`browser`][inertial_dr.viz.viewer.browser]).

This package is the only part of inertial_dr that imports meshcat.
"""

from inertial_dr.viz.viewer.browser import chromium, find_browser, next_frames, render_png
from inertial_dr.viz.viewer.playback import (
    DEFAULT_FPS,
    MAX_ANIMATION_FRAMES,
    MAX_PLAYBACK_S,
    LiveDrawer,
    check_playback,
    keyframes,
)
from inertial_dr.viz.viewer.runs import check_result, load_run
from inertial_dr.viz.viewer.markers import base_marker_frame, default_camera
from inertial_dr.viz.viewer.scene import Viewer, export_html
from inertial_dr.viz.viewer.server import DEFAULT_HOST, check_host, page_url

__all__ = [
    "DEFAULT_FPS", "DEFAULT_HOST", "MAX_ANIMATION_FRAMES", "MAX_PLAYBACK_S", "LiveDrawer", "Viewer",
    "base_marker_frame", "check_host", "check_playback", "check_result", "chromium", "default_camera",
    "export_html", "find_browser", "keyframes", "load_run", "next_frames", "page_url", "render_png",
]
