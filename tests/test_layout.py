"""The package layout stays the one docs/architecture.md draws (issue 13), checked from the AST.

- Dependencies between core's packages run one way: model <- floorplan <- kernels <- objective
  <- optimize, with io and video on the model only, and nothing in core imports app.
- No module imports another module's private name (a leading underscore), at module level or
  inside functions, and a package's private modules (`io/_checks.py`) serve that package only.
- Importing the CLI loads none of numba, OpenCV or viser (a warm `vantage --help` stays fast).
- app's modules import one another one way (no cycle, not even through a function-level import),
  the video session loads no viser, and only `app/viser_workarounds.py` reaches into viser's
  internals.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ROOTS = {"core": "vantage.core", "app": "vantage.app"}

# Which of core's packages each may import (besides itself). Top-level modules of core
# (`jit_cache`) are infrastructure every package may use.
ALLOWED: dict[str, set[str]] = {
    "model": set(),
    "floorplan": {"model"},
    "kernels": {"model", "floorplan"},
    "objective": {"model", "floorplan", "kernels"},
    "optimize": {"model", "floorplan", "kernels", "objective"},
    "io": {"model"},
    "video": {"model"},
    "robot": {"model", "floorplan", "io"},
    # The paper's experiment runs the whole chain (walk fits, optimizer, robot): it sits on top.
    "experiments": {
        "model",
        "floorplan",
        "kernels",
        "objective",
        "optimize",
        "io",
        "video",
        "robot",
    },
    # the drawings show evaluate's figures and the heatmap of one more camera (objective)
    "exchange": {"model", "floorplan", "io", "objective"},
}


def _modules() -> dict[str, Path]:
    out = {}
    for folder, dotted in ROOTS.items():
        for path in sorted((REPO / folder).rglob("*.py")):
            rel = path.relative_to(REPO / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([dotted, *parts])] = path
    return out


def _imports(path: Path, module: str) -> list[tuple[str, list[str], int]]:
    """(imported module, names, line) for every import in the file, relative ones resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append((alias.name, [], node.lineno))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                up = up[: len(up) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            found.append((base, [a.name for a in node.names], node.lineno))
    return found


def _core_package(module: str) -> str | None:
    parts = module.split(".")
    if parts[:2] != ["vantage", "core"] or len(parts) < 3:
        return None
    return parts[2]


MODULES = _modules()


def test_the_layout_has_the_documented_packages() -> None:
    packages = {p.name for p in (REPO / "core").iterdir() if (p / "__init__.py").exists()}
    assert {"model", "floorplan", "kernels", "objective", "optimize", "io", "video"} <= packages
    flat = sorted(p.name for p in (REPO / "core").glob("*.py") if p.name != "__init__.py")
    assert flat == ["jit_cache.py"], f"core/ should hold packages, not flat modules: {flat}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_dependencies_run_one_way(module: str) -> None:
    path = MODULES[module]
    mine = _core_package(module)
    for target, names, line in _imports(path, module):
        where = f"{path.relative_to(REPO)}:{line}"
        if module.startswith("vantage.core"):
            assert not target.startswith("vantage.app"), f"{where}: core imports the app"
        theirs = _core_package(target)
        if target == "vantage.core" and names:
            theirs = names[0] if names[0] in ALLOWED else None
        if mine is None or theirs is None or theirs == mine or theirs not in ALLOWED:
            continue
        assert theirs in ALLOWED.get(mine, set()), (
            f"{where}: vantage.core.{mine} imports vantage.core.{theirs}, against the one-way "
            f"order of docs/architecture.md"
        )


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_names_cross_modules(module: str) -> None:
    path = MODULES[module]
    for target, names, line in _imports(path, module):
        if not target.startswith("vantage."):
            continue
        where = f"{path.relative_to(REPO)}:{line}"
        private = [i for i, part in enumerate(target.split(".")) if part.startswith("_")]
        if private:
            # A private module belongs to its package: only modules inside that package use it.
            owner = ".".join(target.split(".")[: private[0]])
            assert module == owner or module.startswith(owner + "."), (
                f"{where}: imports {target}, a private module of another package"
            )
        for name in names:
            assert not (name.startswith("_") and not name.startswith("__")), (
                f"{where}: imports the private name {name} from {target}"
            )


def test_the_package_graph_has_no_cycle() -> None:
    edges: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        mine = _core_package(module)
        if mine is None:
            continue
        for target, _, _ in _imports(path, module):
            theirs = _core_package(target)
            if theirs and theirs != mine and theirs in ALLOWED:
                edges.setdefault(mine, set()).add(theirs)
    seen: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        if seen.get(node) == 1:
            raise AssertionError(f"package cycle: {' -> '.join([*trail, node])}")
        if seen.get(node) == 2:
            return
        seen[node] = 1
        for nxt in sorted(edges.get(node, ())):
            visit(nxt, [*trail, node])
        seen[node] = 2

    for node in sorted(edges):
        visit(node, [])


def test_importing_the_cli_loads_no_heavy_module() -> None:
    code = (
        "import sys, vantage.app.cli\n"
        "heavy = [m for m in ('numba', 'cv2', 'viser') if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"importing vantage.app.cli loaded {out.stdout.strip()}"


def _app_edges() -> dict[str, set[str]]:
    """Which app modules each app module imports (at module level or inside functions)."""
    edges: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        if not module.startswith("vantage.app"):
            continue
        for target, names, _ in _imports(path, module):
            found = {f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES}
            if not found and target in MODULES:
                found = {target}
            # A package importing its own modules is how its public face is built, not a cycle.
            found = {t for t in found if t != module and not t.startswith(module + ".")}
            edges.setdefault(module, set()).update(found)
    return edges


def test_app_modules_import_one_way() -> None:
    edges = _app_edges()
    seen: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        if seen.get(node) == 1:
            raise AssertionError(f"import cycle in app: {' -> '.join([*trail, node])}")
        if seen.get(node) == 2:
            return
        seen[node] = 1
        for nxt in sorted(edges.get(node, ())):
            visit(nxt, [*trail, node])
        seen[node] = 2

    for node in sorted(edges):
        visit(node, [])


def test_only_the_workarounds_module_reaches_into_viser() -> None:
    allowed = "vantage.app.viser_workarounds"
    for module, path in MODULES.items():
        if not module.startswith("vantage.app") or module == allowed:
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            where = f"{path.relative_to(REPO)}:{getattr(node, 'lineno', '?')}"
            if isinstance(node, ast.Attribute):
                assert node.attr != "_impl", f"{where}: reaches into a viser handle's _impl"
        for target, _, line in _imports(path, module):
            assert not target.startswith("viser._"), (
                f"{path.relative_to(REPO)}:{line}: imports {target}; use {allowed}"
            )


def test_the_video_session_loads_no_viser() -> None:
    code = "import sys, vantage.app.video_session\nprint('viser' in sys.modules)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", "importing vantage.app.video_session loaded viser"


def test_parallel_kernels_wait_passively_unless_told_otherwise():
    """numba's OpenMP threads spun between the optimizer's tiny parallel regions and, on a busy
    machine, took the working thread's core (the demo: 25 s instead of 1 s, issue 14)."""
    code = "import os, vantage.core\nprint(os.environ.get('OMP_WAIT_POLICY'))\n"
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.stdout.strip() == "PASSIVE", out.stderr
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.stdout.strip() == "ACTIVE"  # a user's own choice stands
