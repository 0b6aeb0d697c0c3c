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
