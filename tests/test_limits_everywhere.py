"""One set of limits (issue 14: the CLI allowed 1-16 cameras, the app 1-8, a mount height of
15 m went past the app's slider): the CLI's options, the app's controls and the scene reader
take their ranges from `vantage.core.model.limits`."""

from __future__ import annotations

import pytest

from vantage.app.cli import main
from vantage.app.panels import design, walks
from vantage.core.model import limits


def test_the_apps_controls_offer_the_readers_ranges():
    assert (limits.CAMERA_COUNT.low, limits.CAMERA_COUNT.high) == design.CAMERA_COUNT_RANGE
    assert limits.FOCAL_LENGTH_MM.bounds == design.FOCAL_RANGE_MM
    assert limits.SENSOR_DIAGONAL_MM.bounds == design.DIAGONAL_RANGE_MM
    assert limits.MOUNT_HEIGHT_M.bounds == design.MOUNT_RANGE_M
    assert limits.TOLERANCE_POSITION_M.bounds == design.TOLERANCE_RANGE_M
    assert limits.TOLERANCE_ANGLE_DEG.bounds == design.TOLERANCE_RANGE_DEG
    assert limits.WALK_WEIGHT.bounds == walks.WEIGHT_RANGE


@pytest.mark.parametrize(
    ("option", "value", "ok"),
    [
        ("--cameras", str(int(limits.CAMERA_COUNT.high)), True),
        ("--cameras", str(int(limits.CAMERA_COUNT.high) + 1), False),
        ("--cameras", "0", False),
        ("--tolerance-m", str(limits.TOLERANCE_POSITION_M.high), True),
        ("--tolerance-m", str(limits.TOLERANCE_POSITION_M.high + 0.1), False),
        ("--tolerance-deg", str(limits.TOLERANCE_ANGLE_DEG.high), True),
        ("--tolerance-deg", str(limits.TOLERANCE_ANGLE_DEG.high + 1), False),
    ],
)
def test_the_cli_takes_the_readers_ranges(monkeypatch, capsys, option, value, ok):
    """Only the argument parsing runs: a value in range reaches the command (stubbed here)."""
    from vantage.app.cli import optimize

    reached: list[object] = []
    monkeypatch.setattr(optimize, "run", lambda args: reached.append(args) or 0)
    try:
        code = main(["optimize", "scene.json", option, value])
    except SystemExit as exc:
        code = exc.code
    assert (code == 0 and len(reached) == 1) is ok, capsys.readouterr().err
