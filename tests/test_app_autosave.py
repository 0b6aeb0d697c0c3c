"""A failed autosave reaches the user (a review found it only in the server's log: the page
said nothing, and a restart lost the design)."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace

from test_app_view import ROOM, _engine

from vantage.app.server import VantageApp


def test_a_failing_autosave_is_shown_on_the_page_until_it_works_again(tmp_path) -> None:
    folder = tmp_path / "project"
    folder.mkdir()
    save = folder / "design.json"
    app = VantageApp(ROOM, port=0, env_map=False, engine=_engine(), save_path=save)
    try:
        assert app.state.wait_idle(60)
        note = app.ctx.handles["Autosave problem"]
        app.state.edit(lambda sc: replace(sc, name="first edit"))
        assert json.loads(save.read_text())["name"] == "first edit"
        assert app.state.save_problem is None and note.visible is False
        shutil.rmtree(folder)  # the disk unmounted, the folder deleted
        app.state.edit(lambda sc: replace(sc, name="second edit"))
        problem = app.state.save_problem
        assert problem is not None and str(save) in problem and "failed" in problem
        assert note.visible is True
        assert "Not saved" in note.content and "Download scene" in note.content
        folder.mkdir()
        app.state.edit(lambda sc: replace(sc, name="third edit"))
        assert app.state.save_problem is None and note.visible is False
        assert json.loads(save.read_text())["name"] == "third edit"
    finally:
        app.stop()
