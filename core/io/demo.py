"""The bundled demo scene."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from vantage.core.model.scene import Scene


def demo_scene_path() -> Path:
    return Path(str(resources.files("vantage.assets").joinpath("demo_scene.json")))


def demo_scene() -> Scene:
    from vantage.core.io import load_scene

    return load_scene(demo_scene_path())
