"""Vantage's versioned file formats: read with validation, write deterministically and atomically.

Every reader raises `VantageInputError` (one line: file, field, problem, hint) on bad input; every
writer replaces its target atomically. Formats and fields: DESIGN.md section 4.
"""

from __future__ import annotations

from vantage.core.io._checks import unknown_field_notes
from vantage.core.io._jsonfile import (
    MAX_FILE_BYTES,
    read_json_file,
    write_bytes_atomic,
    write_json_atomic,
)
from vantage.core.io.errors import VantageInputError
from vantage.core.io.paths_file import (
    PATHS_FORMAT,
    PATHS_VERSION,
    load_paths,
    paths_from_dict,
    paths_to_dict,
    save_paths,
)
from vantage.core.io.placements_file import (
    PLACEMENTS_FORMAT,
    PLACEMENTS_VERSION,
    camera_poses_from_dict,
    load_camera_poses,
    load_placements_input,
    placements_to_dict,
    save_placements,
)
from vantage.core.io.robot_settings import RobotSettings, robot_settings
from vantage.core.io.scene_file import (
    SCENE_FORMAT,
    SCENE_VERSION,
    check_scene,
    load_scene,
    save_scene,
    scene_from_dict,
    scene_to_dict,
)
from vantage.core.io.schema import SCHEMA_NAMES, load_schema, validate_against_schema

__all__ = [
    "read_json_file",
    "write_bytes_atomic",
    "write_json_atomic",
    "MAX_FILE_BYTES",
    "PATHS_FORMAT",
    "PATHS_VERSION",
    "PLACEMENTS_FORMAT",
    "PLACEMENTS_VERSION",
    "SCENE_FORMAT",
    "SCENE_VERSION",
    "SCHEMA_NAMES",
    "RobotSettings",
    "VantageInputError",
    "camera_poses_from_dict",
    "check_scene",
    "load_camera_poses",
    "load_paths",
    "load_placements_input",
    "load_scene",
    "load_schema",
    "paths_from_dict",
    "paths_to_dict",
    "placements_to_dict",
    "robot_settings",
    "save_paths",
    "save_placements",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
    "unknown_field_notes",
    "validate_against_schema",
]
