"""Walking a parsed JSON document with a location, so every complaint names its field.

Readers wrap the document in a `Node` and ask it for typed values; each check raises
`VantageInputError` carrying the file and a JSON-path-like field such as `paths[3].start[1]`.
"""

from __future__ import annotations

import contextlib
import copy
import difflib
import math
import re
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any

from vantage.core.io.errors import VantageInputError
from vantage.core.model.limits import Range

TOP_LEVEL = "(top level)"

# Walks shorter than this have no direction and a d0 of zero: they would divide by zero downstream.
MIN_WALK_LENGTH_M = 1e-6
# Polygons with less area than this (m²) are degenerate: a line or a point drawn by mistake.
MIN_POLYGON_AREA_M2 = 1e-12

KNOWN_FORMATS = ("vantage-scene", "vantage-placements", "vantage-paths", "vantage-calibration")


def describe(value: Any) -> str:
    """A short, user-facing name of a JSON value's type (bool before int: bool is an int)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"a boolean ({'true' if value else 'false'})"
    if isinstance(value, int | float):
        return f"a number ({value!r})"
    if isinstance(value, str):
        shown = value if len(value) <= 30 else value[:27] + "..."
        return f"a string ({shown!r})"
    if isinstance(value, list | tuple):
        return f"a list of {len(value)}" if value else "an empty list"
    if isinstance(value, Mapping):
        return "an object"
    return type(value).__name__


@dataclass(frozen=True)
class Node:
    """A JSON value together with where it sits (file and field path)."""

    value: Any
    field: str
    file: str | None

    def error(self, problem: str, hint: str | None = None) -> VantageInputError:
        return VantageInputError(self.file, self.field, problem, hint)

    def key_path(self, name: str) -> str:
        return name if self.field == TOP_LEVEL else f"{self.field}.{name}"

    def key(self, name: str) -> Node:
        return Node(self.value[name], self.key_path(name), self.file)

    def items(self) -> Iterator[Node]:
        """The elements of a list node, each with its index in the field path."""
        for i, item in enumerate(as_list(self)):
            yield Node(item, f"{self.field}[{i}]", self.file)


def root(data: Any, file: str | None) -> Node:
    return Node(data, TOP_LEVEL, file)


def as_object(node: Node) -> Mapping[str, Any]:
    if not isinstance(node.value, Mapping):
        raise node.error(f"expected an object, got {describe(node.value)}")
    return node.value


def as_list(node: Node) -> list[Any] | tuple[Any, ...]:
    if not isinstance(node.value, list | tuple):
        raise node.error(f"expected a list, got {describe(node.value)}")
    return node.value


def required(node: Node, name: str, hint: str | None = None) -> Node:
    if name not in as_object(node):
        raise VantageInputError(node.file, node.key_path(name), "missing required field", hint)
    return node.key(name)


def optional(node: Node, name: str) -> Node | None:
    """The child node, or None when the key is absent (explicit null counts as present)."""
    return node.key(name) if name in as_object(node) else None


def extras(
    node: Node, known: frozenset[str] | set[str], *, also_known: frozenset[str] = frozenset()
) -> dict[str, Any]:
    """Unknown keys of an object, copied, so they survive a round trip untouched.

    Inside `unknown_field_notes()` each one is also noted, except those in `also_known`: kept
    here as extra data, but Vantage itself writes or reads them elsewhere (a scene's robot
    block, an import's provenance, a video walk's tracks)."""
    found = {k: copy.deepcopy(v) for k, v in as_object(node).items() if k not in known}
    seen = _UNKNOWN.get()
    if seen is not None:
        for key in found:
            if key not in also_known:
                seen.append((node, key, known))
    return found


_UNKNOWN: ContextVar[list[tuple[Node, str, frozenset[str] | set[str]]] | None] = ContextVar(
    "vantage_unknown_fields", default=None
)
CLOSE_MATCH = 0.75  # difflib ratio from which an unknown key is taken for a misspelt known one


@contextlib.contextmanager
def unknown_field_notes() -> Iterator[list[str]]:
    """Collect a note per unknown key the readers meet while open (filled when it closes).

    Unknown keys are kept on a round trip (the file contract), so they are not errors; but a
    misspelt field (`focal_lenght_mm`) silently left the default lens in the design. The
    caller shows the notes: the CLI as warnings, the app beside "Scene opened". One note per
    key and place: `paths[*].colour` on 300 walks is one note that counts them.
    """
    seen: list[tuple[Node, str, frozenset[str] | set[str]]] = []
    notes: list[str] = []
    token = _UNKNOWN.set(seen)
    try:
        yield notes
    finally:
        _UNKNOWN.reset(token)
        notes.extend(_unknown_notes(seen))


def _unknown_notes(seen: list[tuple[Node, str, frozenset[str] | set[str]]]) -> list[str]:
    groups: dict[tuple[str | None, str], list[str]] = {}
    close: dict[tuple[str | None, str], list[str]] = {}
    for node, key, known in seen:
        field = node.key_path(key)
        place = (node.file, re.sub(r"\[\d+\]", "[*]", field))
        groups.setdefault(place, []).append(field)
        close[place] = difflib.get_close_matches(key, sorted(known), n=1, cutoff=CLOSE_MATCH)
    notes = []
    for place, fields in groups.items():
        file = place[0]
        where = f"{file}: " if file else ""
        more = f" (and {len(fields) - 1} more like it)" if len(fields) > 1 else ""
        match = close[place]
        if match:
            what = (
                f"not a field Vantage reads: did you mean {match[0]!r}? Its value is kept in "
                "the file but not used; rename the key to use it"
            )
        else:
            what = "not a field Vantage reads: kept in the file, not used"
        notes.append(f"{where}{fields[0]}{more}: {what}")
    return notes


def as_number(
    node: Node, *, minimum: float | None = None, positive: bool = False, hint: str | None = None
) -> float:
    """A finite number as float; `minimum` is inclusive, `positive` means strictly above zero."""
    value = node.value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise node.error(f"expected a number, got {describe(value)}", hint)
    try:
        number = float(value)
    except OverflowError:
        raise node.error("number is too large", hint) from None
    if not math.isfinite(number):
        raise node.error(
            f"expected a finite number, got {value!r}", "NaN and Infinity are not allowed"
        )
    if abs(number) > MAX_MAGNITUDE:
        # A weight of 1e308 overflows the weights' sum, a coordinate of 1e300 every squared
        # distance. (Unknown keys are not read through here: a foreign tool's big numbers stay.)
        raise node.error(
            f"number {number:.6g} is out of range",
            f"Vantage takes numbers up to {MAX_MAGNITUDE:g} (metres, degrees, weights)",
        )
    if positive and not number > 0:
        raise node.error(f"must be greater than 0, got {value!r}", hint)
    if minimum is not None and number < minimum:
        raise node.error(f"must be at least {minimum:g}, got {value!r}", hint)
    return number


def as_int(node: Node, *, minimum: int | None = None, maximum: int | None = None) -> int:
    value = node.value
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        # Many JSON writers print 3 as 3.0; the file contract keeps counts integers.
        raise node.error(
            f"expected a whole number, got {value!r}", f"write {int(value)}, without the '.0'"
        )
    if isinstance(value, bool) or not isinstance(value, int):
        raise node.error(f"expected a whole number, got {describe(value)}")
    if minimum is not None and value < minimum:
        raise node.error(f"must be at least {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise node.error(f"must be at most {maximum}, got {value}")
    return value


def as_ranged(node: Node, allowed: Range, hint: str | None = None) -> float:
    """A number within one of `vantage.core.model.limits`' ranges (the app's controls use the
    same ones); an int for a whole-number range."""
    value = as_int(node) if allowed.whole else as_number(node, hint=hint)
    problem = allowed.problem(value)
    if problem is not None:
        raise node.error(problem, hint)
    return value


def as_bool(node: Node) -> bool:
    if not isinstance(node.value, bool):
        raise node.error(f"expected true or false, got {describe(node.value)}")
    return node.value


def as_string(node: Node, *, nonempty: bool = False) -> str:
    if not isinstance(node.value, str):
        raise node.error(f"expected a string, got {describe(node.value)}")
    if nonempty and not node.value.strip():
        raise node.error("must not be empty")
    return node.value


def as_choice(node: Node, choices: tuple[str, ...]) -> str:
    value = as_string(node)
    if value not in choices:
        listed = " or ".join(f'"{c}"' for c in choices)
        raise node.error(f"unknown value {value!r}", f"expected {listed}")
    return value


def as_point(
    node: Node, dims: int, hint: str | None = None, *, names: str | None = None
) -> tuple[float, ...]:
    items = as_list(node)
    if len(items) != dims:
        names = names or ("[x, y]" if dims == 2 else "[x, y, z]")
        raise node.error(f"expected {names} ({dims} numbers), got {describe(items)}", hint)
    return tuple(as_number(item) for item in node.items())


def as_point2(node: Node) -> tuple[float, float]:
    x, y = as_point(node, 2)
    return (x, y)


def polygon_area(points: tuple[tuple[float, float], ...]) -> float:
    """Signed shoelace area, taken about the first point.

    Far from the origin (map coordinates) the textbook sum cancels catastrophically; relative
    coordinates keep a small room's area exact.
    """
    x0, y0 = points[0]
    rel = [(x - x0, y - y0) for x, y in points]
    twice = sum(rel[i][0] * rel[i + 1][1] - rel[i + 1][0] * rel[i][1] for i in range(len(rel) - 1))
    return twice / 2.0


MAX_CROSSING_CHECK = 5000  # corners; beyond, the O(n^2) self-crossing test is skipped


def first_crossing(points) -> tuple[int, int, tuple[float, float]] | None:
    """The first pair of non-adjacent edges (i from point i to i + 1, closing edge last) that
    cross properly, with the crossing point; None for a simple polygon. Touching corners and
    collinear overlaps are not crossings."""
    import numpy as np

    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if n < 4 or n > MAX_CROSSING_CHECK:
        return None
    p = p - p[0]  # relative coordinates: exact orientation signs far from the origin
    a = p
    b = np.roll(p, -1, axis=0)
    d = b - a
    for i in range(n - 2):
        j = np.arange(i + 2, n if i > 0 else n - 1)  # skip the neighbours of edge i
        if j.size == 0:
            continue
        c, e = a[j], b[j]

        def side(o, dv, q):
            return dv[..., 0] * (q[..., 1] - o[..., 1]) - dv[..., 1] * (q[..., 0] - o[..., 0])

        s1 = side(a[i], d[i], c)
        s2 = side(a[i], d[i], e)
        s3 = side(c, d[j], a[i])
        s4 = side(c, d[j], b[i])
        hit = (s1 * s2 < 0) & (s3 * s4 < 0)
        if hit.any():
            k = int(np.argmax(hit))
            t = s3[k] / (s3[k] - s4[k])
            x, y = a[i] + t * d[i] + np.asarray(points[0], dtype=np.float64)
            return i, int(j[k]), (float(x), float(y))
    return None


def as_polygon(node: Node) -> tuple[tuple[float, float], ...]:
    """At least three points enclosing some area (orientation and closure are free)."""
    items = as_list(node)
    if len(items) < 3:
        raise node.error(
            f"a polygon needs at least 3 points, got {len(items)}", "list corners as [[x, y], ...]"
        )
    points = tuple(as_point2(item) for item in node.items())
    crossing = first_crossing(points)
    if crossing is not None:
        i, j, (x, y) = crossing
        raise node.error(
            f"edges {i} and {j} cross at ({x:.6g}, {y:.6g})",
            "list the corners in order around the polygon; it must not cross itself",
        )
    if not abs(polygon_area(points)) > MIN_POLYGON_AREA_M2:
        raise node.error("polygon has zero area", "its points must not all lie on one line")
    return points


MAX_MAGNITUDE = 1e9  # no field of a scene or placements needs more (map coordinates are < 1e8)
MAX_DEPTH = 64  # nesting levels; real documents use under 10


def reject_non_finite(node: Node, depth: int = 0) -> None:
    """Reject, anywhere in the document (extras included), what no downstream code can carry:

    - NaN and Infinity: Python's json accepts the tokens NaN, Infinity and -Infinity and turns
      1e999 into inf, though JSON has none of them, so we never write them;
    - strings with unpaired surrogates (\\ud800 escapes): they cannot be written as UTF-8;
    - nesting deeper than 64 levels: copying such extras would exhaust the stack.
    """
    value = node.value
    if isinstance(value, float) and not math.isfinite(value):
        raise node.error(
            f"expected a finite number, got {value!r}", "NaN and Infinity are not allowed"
        )
    if isinstance(value, str):
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise node.error(
                "text contains an unpaired surrogate (an invalid \\u escape)",
                "use real characters or escape pairs",
            ) from None
        return
    if isinstance(value, Mapping | list | tuple) and depth >= MAX_DEPTH:
        raise node.error(f"nested more than {MAX_DEPTH} levels deep", "flatten this value")
    if isinstance(value, Mapping):
        for name in value:
            key = Node(name, node.key_path(str(name)), node.file)
            reject_non_finite(key, depth + 1)
            reject_non_finite(node.key(name), depth + 1)
    elif isinstance(value, list | tuple):
        for item in node.items():
            reject_non_finite(item, depth + 1)


def check_header(node: Node, expected_format: str, supported_version: int) -> int:
    """Check `format` and `version` first: on a wrong file every later message would mislead."""
    as_object(node)
    fmt_node = required(
        node, "format", f'a {expected_format} file has "format": "{expected_format}"'
    )
    fmt = as_string(fmt_node)
    if fmt != expected_format:
        if fmt in KNOWN_FORMATS:
            raise fmt_node.error(
                f"this is a {fmt} file, not a {expected_format} file",
                f"pass a {expected_format} file here",
            )
        raise fmt_node.error(f"unknown format {fmt!r}", f'expected "{expected_format}"')
    version_node = required(node, "version", f'add "version": {supported_version}')
    version = as_int(version_node, minimum=1)
    if version > supported_version:
        raise version_node.error(
            f"version {version} is from a newer Vantage; this one reads up to version "
            f"{supported_version}",
            "upgrade Vantage to open this file",
        )
    return version


def check_unique_ids(nodes: list[Node], ids: list[str], what: str) -> None:
    seen: dict[str, str] = {}
    for node, ident in zip(nodes, ids, strict=True):
        if ident in seen:
            raise node.error(f"duplicate {what} id {ident!r}", f"{seen[ident]} has the same id")
        seen[ident] = node.field
