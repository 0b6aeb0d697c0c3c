"""Warnings for placements read against a scene: made for another design, or off its floor.

`evaluate` and `export` score or draw whatever poses they are given, which is right for a
what-if; but a placements file of one design given with another scene gave a figure near zero
(or a drawing) without a word, and a camera 500 m away from the floor scored 0 silently (found
by a review, 2026-12-25). Said, not refused: both can be what the user means.
"""

from __future__ import annotations

from collections.abc import Sequence

from vantage.app.cli.output import log, unknown_fields_warned
from vantage.core.model.scene import CameraPose, InstallTolerance, Scene

FLOOR_SLACK_M = 0.05  # a camera on the outline (the walls-mount rule) is on the floor


def placement_warnings(
    scene: Scene, poses: Sequence[CameraPose], made_for: str | None, *, placements_file: str
) -> list[str]:
    """What a user should check before trusting the figures: one line each."""
    warnings = []
    if made_for is not None and made_for != scene.name:
        warnings.append(
            f"{placements_file}: scene: these placements were made for {made_for!r}, the scene "
            f"given is {scene.name!r} (check the two files belong together)"
        )
    if scene.floor.outline is not None:
        import shapely
        from shapely.geometry import Polygon

        region = Polygon(scene.floor.outline).buffer(FLOOR_SLACK_M)
        off = [p.id for p in poses if not shapely.contains_xy(region, *p.position[:2])]
        if off:
            shown = ", ".join(off[:12]) + (f" and {len(off) - 12} more" if len(off) > 12 else "")
            warnings.append(
                f"{placements_file}: camera(s) outside the scene's floor: {shown} (they see "
                "the walks from outside the building, if at all)"
            )
    return warnings


def read_scene_and_placements(
    scene_file: str, placements_file: str
) -> tuple[Scene, tuple[CameraPose, ...], str | None, InstallTolerance | None]:
    """What `evaluate` and `export` read: the scene, the poses (lens defaulting to the scene's),
    the objective kind and tolerance they were scored with; warns about fields not read and
    about placements that do not belong to the scene."""
    from vantage.core.io import load_placements_input, load_scene

    with unknown_fields_warned():
        scene = load_scene(scene_file)
        poses, kind, tolerance, made_for = load_placements_input(
            placements_file, default_sensor=scene.sensor
        )
    from vantage.core.exchange.floor_swap import off_floor_warnings

    for warning in off_floor_warnings(scene):
        log(f"warning: {scene_file}: {warning}")
    for warning in placement_warnings(scene, poses, made_for, placements_file=placements_file):
        log(f"warning: {warning}")
    return scene, poses, kind, tolerance
