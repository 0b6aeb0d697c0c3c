"""The shipped JSON Schemas (draft 2020-12) of Vantage's file formats.

The readers in this package do the real validation with friendlier messages; the schemas are the
contract for other tools and a check in the tests that the writers' output matches it.
"""

from __future__ import annotations

import functools
import json
from importlib import resources
from typing import Any

from vantage.core.io.errors import VantageInputError

__all__ = ["SCHEMA_NAMES", "load_schema", "validate_against_schema"]

SCHEMA_NAMES = ("vantage-scene", "vantage-placements", "vantage-paths", "vantage-calibration")


def _schema_name(name: str) -> str:
    base = name.removesuffix(".json").removesuffix(".schema")
    if base not in SCHEMA_NAMES:
        raise ValueError(f"no schema named {name!r}; known: {', '.join(SCHEMA_NAMES)}")
    return base


@functools.cache
def _schema_text(name: str) -> str:
    package = resources.files("vantage.core.io") / "schemas" / f"{name}.schema.json"
    return package.read_text(encoding="utf-8")


def load_schema(name: str) -> dict[str, Any]:
    """The schema of format `name` (e.g. "vantage-scene"), as a fresh dict the caller may edit."""
    return json.loads(_schema_text(_schema_name(name)))


@functools.cache
def _validator(name: str) -> Any:  # jsonschema.Draft202012Validator
    # Imported here: jsonschema costs ~50 ms at import, and most commands never validate a schema.
    import jsonschema

    return jsonschema.Draft202012Validator(load_schema(name))


def _field(path: Any) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def validate_against_schema(data: Any, name: str, *, file: str | None = None) -> None:
    """Raise `VantageInputError` at the most relevant schema violation in `data`, if any."""
    from jsonschema.exceptions import best_match

    error = best_match(_validator(_schema_name(name)).iter_errors(data))
    if error is not None:
        raise VantageInputError(
            file, _field(error.absolute_path), error.message, f"see the {name} schema"
        )
