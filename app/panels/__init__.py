"""The GUI panels: controls that edit the design and views of its results.

Each panel is a function `build(ctx)` in `PANELS`, one module each (`history`, `design`,
`walks`, `cameras`, `results`, `files`, `video`, `floor_plan`, `robot`); it adds its controls to
the shared GUI (every browser sees and edits the same ones) and registers how it follows the
state with `ctx.on_snapshot`. A later panel is one more function in the list.

Callbacks ignore events without a client: those are the panels' own programmatic updates when
the state changes elsewhere (another browser, an uploaded file), not user edits (`user_event`,
in `context`).
"""

from __future__ import annotations

from collections.abc import Callable

from vantage.app.panels.cameras import cameras_panel
from vantage.app.panels.context import AppContext, user_event
from vantage.app.panels.design import design_panel
from vantage.app.panels.files import file_panel
from vantage.app.panels.floor_plan import floor_plan_panel
from vantage.app.panels.history import history_panel
from vantage.app.panels.results import results_panel
from vantage.app.panels.robot import robot_panel
from vantage.app.panels.video import video_panel
from vantage.app.panels.walks import walks_panel

PANELS: list[Callable[[AppContext], None]] = [
    history_panel,
    design_panel,
    walks_panel,
    cameras_panel,
    results_panel,
    file_panel,
    video_panel,
    floor_plan_panel,
    robot_panel,
]
"""Built in this order; add a panel by appending its builder."""

__all__ = ["PANELS", "AppContext", "user_event"]
