"""The Results panel's tables (issue 14: the walk table's columns ran together and cut walk
names off): every column has a header with a width and a tooltip, names are whole and escaped,
locked and idle cameras are marked."""

from __future__ import annotations

import html
import re
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vantage.app.panels.results import (
    CAMERA_COLUMNS,
    MAX_WALK_ROWS,
    WALK_COLUMNS,
    camera_table,
    summary_markdown,
    walk_chart_html,
    walk_table,
)
from vantage.app.state import Snapshot
from vantage.core.model.placements import CameraReport, Placements, WalkReport
from vantage.core.model.scene import CameraPose, CameraRules, Scene, Sensor, Walk

LONG = "concourse-north-entrance-to-platform-7 <b>&"


def _snapshot() -> Snapshot:
    sensor = Sensor(focal_length_mm=4.0)
    walks = (Walk(LONG, (0.0, 0.0), (5.0, 0.0)), Walk("w2", (0.0, 4.0), (5.0, 4.0)))
    fixed = CameraPose("cam1", (1.0, 1.0, 3.0), 10.0, -30.0)
    scene = Scene(sensor=sensor, walks=walks, cameras=CameraRules(count=2, fixed=(fixed,)))
    cameras = (
        CameraReport(fixed, sensor, 60.0, 45.0, 0.4, (LONG,), locked=True),
        CameraReport(
            CameraPose("cam2", (9.0, 1.0, 3.0), 170.0, -30.0), sensor, 60.0, 45.0, 0.0, (),
            adds_nothing=True,
        ),
    )  # fmt: skip
    reports = (
        WalkReport(LONG, "cam1", 0.4, 4.2, 12.0, 8.0, True, 150.0, "observe", 0.75),
        WalkReport("w2", None, 0.0, float("nan"), float("nan"), float("nan"), False, 0.0, "none"),
    )
    placements = Placements("s", "best", 0.4, 0.4, cameras, reports)
    return Snapshot(scene, placements, None, "global", 1, None)


def _headers(table: str) -> list[str]:
    return re.findall(r"<th[^>]*>([^<]*)</th>", table)


def test_every_column_has_a_header_a_width_and_a_tooltip():
    snap = _snapshot()
    for table, columns in ((walk_table(snap), WALK_COLUMNS), (camera_table(snap), CAMERA_COLUMNS)):
        assert _headers(table) == [name.replace("&", "&amp;") for name, _, _ in columns]
        assert len(re.findall(r"<col style=\"width:\d+%\">", table)) == len(columns)
        assert all(f'title="{html.escape(tip)}"' in table for _, tip, _ in columns)
        widths = sum(float(w.rstrip("%")) for _, _, w in columns)
        assert widths <= 100.0
        assert "table-layout:fixed" in table  # the widths hold, whatever the content
        # Each row has one cell per column.
        for row in re.findall(r"<tr>(.*?)</tr>", table.split("<tbody>")[1]):
            assert row.count("<td") == len(columns)


def test_walk_names_are_whole_and_escaped():
    table = walk_table(_snapshot())
    assert "concourse-north-entrance-to-platform-7 &lt;b&gt;&amp;" in table  # not cut
    assert "<b>" not in table
    assert "overflow-wrap:anywhere" in table  # a long name wraps instead of overflowing
    assert "75 %" in table and "–" in table  # the seen share; nothing to say for an unseen walk


def test_a_walk_no_camera_sees_shows_no_camera_figures():
    # A review saw an unseen walk with a distance, angles, px/m and "Seen 100 %": whose?
    snap = _snapshot()
    unseen = replace(snap.placements.walks[1], distance_m=7.5, theta_deg=20.0, phi_deg=10.0,
                     pixels_per_m=40.0, visible_share=1.0)  # fmt: skip
    snap = replace(snap, placements=replace(snap.placements,
                                            walks=(snap.placements.walks[0], unseen)))  # fmt: skip
    rows = re.findall(r"<tr>(.*?)</tr>", walk_table(snap).split("<tbody>")[1])
    cells = re.findall(r"<td>([^<]*)</td>", rows[1])
    assert cells == ["w2", "–", "0.000", "–", "–", "–", "–", "–", "–"]
    seen = re.findall(r"<td>([^<]*)</td>", rows[0])
    assert seen[1:5] == ["cam1", "0.400", "75 %", "4.2"]


def test_headers_and_numbers_do_not_break_inside_a_word():
    table = walk_table(_snapshot())
    css = table.split("<style>", 1)[1].split("</style>", 1)[0]
    # Every cell keeps its text on one line, except the name column, which wraps anywhere.
    assert ".vantage-table th,.vantage-table td{" in css and "white-space:nowrap" in css
    assert "td:first-child{text-align:left;white-space:normal;overflow-wrap:anywhere}" in css


def test_the_chart_shows_whole_names_on_hover_and_ends_long_ones_with_an_ellipsis():
    chart = walk_chart_html(_snapshot())
    assert f'title="{html.escape(LONG)}"' in chart and "text-overflow:ellipsis" in chart


def test_locked_and_idle_cameras_are_marked():
    snap = _snapshot()
    table = camera_table(snap)
    assert "cam1 (locked)" in table and "cam2 (adds nothing)" in table
    assert "cam2 adds nothing" in summary_markdown(snap)
    assert "adds nothing" not in summary_markdown(
        replace(snap, placements=replace(snap.placements, cameras=snap.placements.cameras[:1]))
    )


def test_hundreds_of_walks_show_the_first_rows_and_say_how_many_more():
    snap = _snapshot()
    one = snap.placements.walks[0]
    many = tuple(replace(one, walk_id=f"v{k}") for k in range(MAX_WALK_ROWS + 25))
    snap = replace(snap, placements=replace(snap.placements, walks=many))
    table, chart = walk_table(snap), walk_chart_html(snap)
    assert len(re.findall(r"<tr>", table.split("<tbody>")[1])) == MAX_WALK_ROWS
    assert chart.count('title="v') == MAX_WALK_ROWS
    for html_text in (table, chart):
        assert "and 25 more walks (Download placements has them all)" in html_text
    few = replace(snap, placements=replace(snap.placements, walks=many[:MAX_WALK_ROWS]))
    assert "more walks" not in walk_table(few) + walk_chart_html(few)


def test_the_heatmap_legend_says_which_cameras_it_holds_fixed():
    from vantage.app.render import legend_html

    assert "one camera placed there alone" in legend_html(0.5, locked=0)
    one = legend_html(0.5, locked=1)
    assert "at most what a camera placed there adds to the 1 locked camera" in one
    assert "(the optimised ones not counted)" in one
    assert "2 locked cameras" in legend_html(0.5, locked=2)
    assert "<span>0.50</span>" in one  # scaled to the map's peak


def test_every_camera_a_design_may_hold_has_its_own_colour():
    from vantage.core.exchange.palette import CAMERA_COLORS, camera_color
    from vantage.core.model import limits

    count = int(limits.CAMERA_COUNT.high)
    colours = [camera_color(i) for i in range(count)]
    assert len(set(colours)) == count == len(CAMERA_COLORS)
    # Apart from each other: no two closer than 60 in RGB (a pale and a dark blue are apart).
    worst = min(
        sum((a - b) ** 2 for a, b in zip(p, q, strict=True)) ** 0.5
        for i, p in enumerate(colours)
        for q in colours[i + 1 :]
    )
    assert worst >= 60.0, worst


def test_a_refusal_is_cleared_by_the_next_edit_not_by_the_answer_to_the_one_before():
    """Under load the 15 m edit's first snapshot came after the 25 m refusal that followed it,
    and cleared it (a CI run, 2026-12-25): notes are stamped with the design's generation."""
    from types import SimpleNamespace

    from vantage.app.panels.context import ProblemNote, clear_problem_notes, track_problem_notes

    class Gui:  # what ProblemNote uses of viser's GUI
        def add_html(self, content, visible):
            return SimpleNamespace(content=content, visible=visible)

    gui, generation = Gui(), [7]
    track_problem_notes(gui, lambda: generation[0])  # type: ignore[arg-type]
    note = ProblemNote(gui)  # type: ignore[arg-type]
    generation[0] = 8  # the 15 m edit is taken: generation 8, its snapshots still to come
    note.show("Not applied: must be a number from 0.1 to 20 m, got 25.0. Kept 15 m.")
    clear_problem_notes(gui, 8)  # ... the 15 m answer arrives after the refusal
    assert note.text and note._html.visible
    clear_problem_notes(gui, 9)  # the next edit
    assert not note.text and not note._html.visible


@settings(deadline=None)  # pure Python, but a loaded CI machine stalls it
@given(st.floats(1e-4, 50.0))
def test_the_colour_bar_ticks_keep_two_figures_of_small_peaks(peak):
    """A peak of 0.012 read "0 / 0.01 / 0.01" (a review): the ticks keep the digits it needs."""
    from vantage.app.render import tick_label

    half, top = tick_label(peak / 2, peak), tick_label(peak, peak)
    assert half != top
    assert float(top) == pytest.approx(peak, rel=0.06)
    assert float(half) == pytest.approx(peak / 2, rel=0.11)
