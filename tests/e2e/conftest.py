"""Real-browser fixtures: a Vantage server on a free port and headless chromium pages.

Headless chromium renders WebGL in software (SwiftShader); without viser's environment map and at
640x360 it stays fast enough to drive. Tests wait on conditions, never on fixed sleeps.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from dataclasses import replace

import pytest

from e2e.helpers import wait_for
from vantage.app.server import VantageApp
from vantage.core.io.demo import demo_scene
from vantage.core.model.scene import Scene

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 640, "height": 360}


def small_scene() -> Scene:
    """The demo hall with eight walks and two cameras: all of the UI at a fraction of the cost."""
    scene = demo_scene()
    return replace(scene, walks=scene.walks[:8], cameras=replace(scene.cameras, count=2))


@pytest.fixture(scope="module")
def app(request, tmp_path_factory) -> Iterator[VantageApp]:
    """One server per test module, on the module's `SCENE()` (default: the small scene)."""
    make = getattr(request.module, "SCENE", small_scene)
    save = tmp_path_factory.mktemp("serve") / "project.json"
    server = VantageApp(make(), port=0, save_path=save, env_map=False)
    # On a fresh machine the first server also compiles the numba kernels (about 2 minutes on 2
    # cores, empty cache): a generous wait on the condition, not a sleep.
    assert server.state.wait_idle(600)
    server.initial_scene = make  # type: ignore[attr-defined]
    yield server
    server.stop()


@pytest.fixture
def design(app) -> VantageApp:
    """The module's server reset to its starting design, settled."""
    if app.state.scene != app.initial_scene():
        app.state.replace_scene(app.initial_scene())
    app.state.set_live(True)
    assert app.state.wait_idle(180)
    return app


@pytest.fixture(scope="session")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    executable = shutil.which("chromium")
    if executable is None:
        pytest.skip("chromium is not installed")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def open_page(browser, design):
    """Open a page on the server; returns (page, its ClientHandle)."""
    pages = []

    def _open(viewport: dict[str, int] | None = None):
        before = set(design.server.get_clients())
        page = browser.new_page(viewport=viewport or VIEWPORT)
        pages.append(page)
        page.goto(design.url)
        page.wait_for_selector("canvas", timeout=60_000)
        page.get_by_text("Normalized observability").first.wait_for(timeout=60_000)
        client_id = wait_for(lambda: set(design.server.get_clients()) - before)
        client = design.server.get_clients()[next(iter(client_id))]
        # The server frames each page's view to its size once the page reports it; a test that
        # moves the view waits for that first, or the framing may land after its own view.
        wait_for(lambda: client.client_id in design.framed_clients)
        return page, client

    yield _open
    for page in pages:
        page.close()
