"""First run on an empty numba cache: the app and the set-up say that the optimizer compiles.

Compiling the kernels takes minutes on two cores; without a word the page would look hung.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numba
import pytest

from vantage.app.panels.design import COMPILING_NOTE
from vantage.app.state import Engine
from vantage.core import jit_cache
from vantage.core.model.placements import CameraReport, Placements
from vantage.core.model.scene import CameraPose, CameraRules, Scene, Sensor, Walk

if TYPE_CHECKING:
    from vantage.app.server import VantageApp
    from vantage.app.state import Snapshot


def test_is_warm_only_once_a_kernel_is_cached(tmp_path, monkeypatch):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    assert not jit_cache.is_warm()  # no directory yet
    ours = tmp_path / "cache" / jit_cache.numba_subdirectory(jit_cache._ROOT / "kernels")
    ours.mkdir(parents=True)
    assert not jit_cache.is_warm()  # a directory, no compiled kernel
    (ours / "kernels.best_yaw-416.py311.nbi").write_bytes(b"")
    assert jit_cache.is_warm()


def test_another_checkouts_kernels_do_not_make_this_one_warm(tmp_path, monkeypatch):
    """Two clones of one source share the cache directory; numba files each clone's kernels
    under its own path, so the second clone still compiles (and must say so)."""
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    other = tmp_path / "cache" / jit_cache.numba_subdirectory(tmp_path / "clone2" / "kernels")
    other.mkdir(parents=True)
    (other / "kernels.best_yaw-416.py311.nbi").write_bytes(b"")
    assert not jit_cache.is_warm()


def test_the_subdirectory_is_where_numba_caches(tmp_path, monkeypatch):
    """Our copy of numba's folder rule against numba itself (a numba upgrade that changes it
    would make every install look cold: this fails first)."""
    from numba.core.caching import _CacheLocator

    py_file = jit_cache._ROOT / "kernels" / "__init__.py"
    assert jit_cache.numba_subdirectory(py_file.parent) == (
        _CacheLocator.get_suitable_cache_subpath(str(py_file))
    )


def _blocking_engine(release: threading.Event) -> Engine:
    """Quick results at once; the global one waits for `release` (a compile in progress)."""

    def placements(scene: Scene, poses) -> Placements:
        reports = tuple(CameraReport(p, scene.sensor, 60.0, 40.0, 0.1, ()) for p in poses)
        return Placements(scene.name, "best", 0.0, 0.0, reports, ())

    def optimize(scene, *, quick=False, should_cancel=None, initial=None, seed=0, progress=None):
        if not quick:
            assert release.wait(60)
        return placements(scene, [CameraPose("cam1", (0.0, 0.0, 2.7), 0.0)])

    return Engine(optimize=optimize, evaluate=placements, surface=None)


ONE_WALK = Scene(sensor=Sensor(), walks=(Walk("w1", (0.0, 0.0), (4.0, 0.0)),),
                 cameras=CameraRules(count=1))  # fmt: skip


@contextlib.contextmanager
def _held_app(*, cold: bool) -> Iterator[tuple[VantageApp, threading.Event]]:
    """A server on ONE_WALK whose global search waits for the returned event; stopped after."""
    from vantage.app.server import VantageApp

    release = threading.Event()
    app = VantageApp(ONE_WALK, port=0, env_map=False, engine=_blocking_engine(release),
                     cold_start=cold)  # fmt: skip
    try:
        yield app, release
    finally:
        release.set()
        app.stop()


@pytest.mark.parametrize("cold", [True, False])
def test_the_page_says_it_compiles_until_the_first_optimised_result(cold):
    with _held_app(cold=cold) as (app, release):
        status = app.ctx.handles["status"]
        assert status.content == (COMPILING_NOTE if cold else "")
        release.set()
        assert app.state.wait_idle(60)
        assert app.state.shown().stage == "global"
        assert status.content == ""


def test_the_design_is_drawn_before_its_first_result():
    """With no camera on screen the first result is a global search (minutes while the kernels
    compile): the floor, walls and walks are drawn at once, and the summary says it optimises."""
    scene = ONE_WALK
    with _held_app(cold=True) as (app, release):
        shown = app.state.shown()
        assert shown is not None and shown.stage == "waiting"
        assert shown.scene.walks == scene.walks and shown.placements.cameras == ()
        assert app.view._floor_key is not None  # drawn before any result
        assert app.view._walks_key == (scene.walks, None)
        summary = app.ctx.handles["summary"].content
        assert "optimising" in summary and "0.000" not in summary
        release.set()
        assert app.state.wait_idle(60)
        assert app.state.shown().stage == "global"
        assert "Normalized observability: 0.000" in app.ctx.handles["summary"].content


def test_the_page_says_a_first_planar_design_compiles(monkeypatch):
    """Set-up warms the mounted kernels only; a design switched to the planar model compiles
    its own when it is first optimised, and the status line says so until the result."""
    import viser

    from vantage.app.panels import design

    warm: set[str] = set()  # what the fake cache holds beyond the mounted kernels
    monkeypatch.setattr(
        jit_cache, "is_warm", lambda kernels=(): all(name in warm for name in kernels)
    )
    planar = Scene(sensor=Sensor(), walks=ONE_WALK.walks, view_check="path",
                   cameras=CameraRules(count=1, mount_height_m=1.0))  # fmt: skip
    assert design.kernels_note(ONE_WALK) == ""
    assert design.kernels_note(planar) == design.PLANAR_COMPILING_NOTE
    scene = [ONE_WALK]
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        status = design.StatusLine(
            server.gui, cold_start=False, note_for_design=lambda: design.kernels_note(scene[0])
        )
        status.show_busy(True)  # a mounted design: nothing to say
        assert status.text.content == ""
        status.show_busy(False)
        scene[0] = planar
        status.show_busy(True)
        assert status.text.content == design.PLANAR_COMPILING_NOTE
        status.show_progress("placing camera 1 of 1")  # phases do not hide it
        assert status.text.content == design.PLANAR_COMPILING_NOTE
        status.follow(_snapshot(planar, "quick"))
        assert status.text.content == design.PLANAR_COMPILING_NOTE
        warm.update(jit_cache.PLANAR_APP)
        status.follow(_snapshot(planar, "global"))  # the optimised result: compiled
        assert status.text.content == ""
        status.show_busy(True)
        assert status.text.content == ""
    finally:
        server.stop()


def _snapshot(scene: Scene, stage) -> Snapshot:
    from vantage.app.state import Snapshot

    empty = Placements(scene.name, "best", 0.0, 0.0, (), ())
    return Snapshot(scene, empty, None, stage, generation=1, selected_walk=None)
