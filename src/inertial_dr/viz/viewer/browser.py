"""Headless Chromium on software WebGL: screenshots of exported pages ([`render_png`][inertial_dr.viz.viewer.browser.render_png]) and a
selenium driver for the live page ([`chromium`][inertial_dr.viz.viewer.browser.chromium])."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

from inertial_dr.core.errors import ViewerError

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
    """Paths of a Chromium binary and its chromedriver, or None when either is missing.

    Returns
    -------
    tuple of str or None
        ``(browser, chromedriver)`` found on PATH.
    """
    browser = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


def chromium(size: tuple[int, int] = (960, 640), profile_dir: str | Path | None = None):
    """A selenium driver for headless Chromium on software WebGL, with a fixed viewport.

    Parameters
    ----------
    size : (int, int)
        Viewport width and height (px).
    profile_dir : path, optional
        A fresh folder for the browser profile.

    Returns
    -------
    selenium.webdriver.Chrome
        The driver; the caller quits it.

    Raises
    ------
    ViewerError
        selenium, Chromium or chromedriver is missing.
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

    The page is loaded from a copy that counts meshcat's applied commands, so each shot
    waits until the whole scene is in place and two frames have been drawn.

    Parameters
    ----------
    html_path : path
        A page written by [`Viewer.save_html`][inertial_dr.viz.viewer.scene.Viewer.save_html] or [`export_html`][inertial_dr.viz.viewer.scene.export_html].
    times_s : sequence of float
        Seconds of the page's animation (simulated time / speed), one shot each.
    size : (int, int)
        Viewport width and height (px).
    script : str, optional
        JavaScript run once the scene is loaded (``viewer`` is meshcat's viewer object).
    timeout_s : float
        Longest wait for the page to load its scene (s).

    Returns
    -------
    list of bytes
        One PNG per time.

    Raises
    ------
    ViewerError
        The file is not a meshcat page, the scene did not load in time, or no browser is found.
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
