"""Browser-test helpers: waiting on conditions and finding viser's controls by label."""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from pathlib import Path

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"


def wait_for(condition: Callable[[], object], timeout: float = 60.0, interval: float = 0.05):
    """Poll `condition` until it returns something truthy; fail with a clear message on timeout."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout} s")
        time.sleep(interval)


CLOSE_ALL_NOTIFICATIONS = """() => {
    const buttons = document.querySelectorAll(".mantine-Notification-closeButton");
    buttons.forEach((button) => button.click());
    return buttons.length;
}"""


def close_notifications(page, timeout: float = 60.0) -> None:
    """Close every toast: they stack over the top left of the page, where the tests click.

    The close buttons are clicked in the page (a DOM click, what the button's handler hears):
    playwright's click waits for a button to stop moving, and a stack of toasts sliding in and
    out on a loaded machine kept one moving for 30 s, until it was detached (a CI-like run).
    """
    buttons = page.locator(".mantine-Notification-closeButton")

    def closed() -> bool:
        if buttons.count() == 0:
            return True
        page.evaluate(CLOSE_ALL_NOTIFICATIONS)
        return False

    wait_for(closed, timeout=timeout, interval=0.2)


def click_canvas(page, x: float, y: float) -> None:
    """Click the 3D canvas at page pixel (x, y), once nothing (a toast sliding in) covers it.

    Notifications are closed first; a click that lands on one never reaches the scene (the
    add-walk test's second click was lost that way about one run in three).
    """
    close_notifications(page)
    wait_for(
        lambda: page.evaluate(
            "([x, y]) => document.elementFromPoint(x, y)?.tagName === 'CANVAS'", [x, y]
        ),
        timeout=20,
    )
    page.mouse.click(x, y)


SUMMARY = re.compile(r"Normalized observability: \d\.\d{3}")


def control_input(page, label: str):
    """The visible text input of the control labelled `label` (a slider's number box)."""
    return page.locator(
        f"xpath=//label[normalize-space()='{label}']"
        "/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
        "//input[not(@type='hidden') and not(@type='checkbox')]"
    ).first


def set_control(page, label: str, value: object) -> None:
    box = control_input(page, label)
    box.fill(str(value))
    box.press("Enter")


def click_button(page, name: str) -> None:
    """Click a GUI button even when the panel has it scrolled out of a small viewport."""
    page.get_by_role("button", name=name).first.dispatch_event("click")


def open_folder(page, title: str, shows) -> None:
    """Open the GUI folder (or tab) titled `title` until `shows` (a locator inside it) is visible.

    A click can land while viser is still re-rendering the panel (the folder then stays shut or
    is rebuilt shut), so the click is repeated, each time waiting on the content, not a clock."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    deadline = time.monotonic() + 60.0
    while not shows.is_visible():
        if time.monotonic() > deadline:
            raise AssertionError(f"folder {title!r} did not open within 60 s")
        page.get_by_text(title, exact=True).first.click()
        try:
            shows.wait_for(state="visible", timeout=5_000)
        except PlaywrightTimeout:
            continue


def summary(page) -> str:
    return page.get_by_text(SUMMARY).first.inner_text()


def camera_labels(page) -> list[str]:
    """Camera ids in the results' camera table (3D labels are canvas text, not DOM)."""
    rows = page.locator("xpath=//table[.//th[contains(., 'Yaw')]]//tbody/tr/td[1]")
    return rows.all_inner_texts()


def settled_screenshot(page, path: Path, timeout: float = 30.0) -> None:
    """Screenshot once two consecutive frames agree: objects fade in for a few seconds."""
    path.parent.mkdir(parents=True, exist_ok=True)
    last = [b""]

    def stable() -> bool:
        shot = page.screenshot()
        same = shot == last[0]
        last[0] = shot
        return same

    wait_for(stable, timeout=timeout, interval=0.5)
    path.write_bytes(last[0])


def choose(page, label: str, option: str) -> None:
    """Pick `option` in the dropdown labelled `label`."""
    control_input(page, label).click()
    page.get_by_role("option", name=option, exact=True).first.click()


def set_view(client, position, look_at, timeout: float = 30.0) -> None:
    """Move a browser's 3D view and wait until the browser reports both the position and the
    look-at point (a click while only one has arrived casts its ray from a half-moved view)."""
    import threading

    import numpy as np

    applied = threading.Event()
    target_pos, target_look = np.asarray(position, float), np.asarray(look_at, float)
    cam = client.camera
    if np.allclose(cam.position, target_pos, atol=0.01) and np.allclose(
        cam.look_at, target_look, atol=0.01
    ):
        return  # already there (the browser would report nothing new)

    def check(cam) -> None:
        if np.allclose(cam.position, target_pos, atol=0.01) and np.allclose(
            cam.look_at, target_look, atol=0.01
        ):
            applied.set()

    client.camera.on_update(check)
    # Position first: a look-at sent before it was seen to be undone by the position update.
    client.camera.position = tuple(target_pos)
    client.camera.look_at = tuple(target_look)
    if not applied.wait(timeout):
        raise AssertionError("the browser did not report the new view")


def _view_axes(client, viewport: dict[str, int]):
    import numpy as np

    cam = client.camera
    eye, target = np.asarray(cam.position, float), np.asarray(cam.look_at, float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = np.tan(float(cam.fov) / 2.0)
    tan_h = tan_v * viewport["width"] / viewport["height"]
    return eye, forward, right, up, tan_h, tan_v


def floor_at(client, viewport: dict[str, int], px: float, py: float) -> tuple[float, float]:
    """Where the pixel (px, py) of the page's canvas looks on the floor (z = 0), by the pinhole
    model of the browser's reported view (vertical field of view `fov`)."""
    eye, forward, right, up, tan_h, tan_v = _view_axes(client, viewport)
    nx = 2.0 * px / viewport["width"] - 1.0
    ny = 1.0 - 2.0 * py / viewport["height"]
    ray = forward + nx * tan_h * right + ny * tan_v * up
    t = -eye[2] / ray[2]
    hit = eye + t * ray
    return float(hit[0]), float(hit[1])


def pixel_of(client, viewport: dict[str, int], point) -> tuple[float, float]:
    """The canvas pixel at which a 3D point appears (the inverse of `floor_at`)."""
    import numpy as np

    eye, forward, right, up, tan_h, tan_v = _view_axes(client, viewport)
    d = np.asarray(point, float) - eye
    depth = float(d @ forward)
    nx = float(d @ right) / depth / tan_h
    ny = float(d @ up) / depth / tan_v
    return ((nx + 1.0) / 2.0 * viewport["width"], (1.0 - ny) / 2.0 * viewport["height"])
