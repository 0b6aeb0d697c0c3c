"""Where numba keeps compiled kernels: a directory named after the source of the packages that
compile (and the model they read), so no kernel ever runs stale machine code.

Numba's own cache checks only the file that defines a cached function. A kernel that calls (or
inlines) code from another module - `kernels.best_yaw` uses `arc_search` and `view_arcs` - would
keep running the old machine code after an edit or upgrade that touches only that other module.
Keying the cache directory by a hash of those packages' modules makes any change there start a
fresh cache (older directories are removed); file formats, video, robots and drawings hold no
compiled code and are left out, so editing them keeps the cache. `VANTAGE_NUMBA_CACHE` sets the
parent directory (default `~/.cache/vantage/numba`, or the temporary directory when that is not
writable).

numba itself is not imported here: when it is not loaded yet the directory goes to numba through
`NUMBA_CACHE_DIR`, which it reads on import, so that the model, the file formats and the CLI's
parser load without numba's half a second.

The same goes for how numba's parallel kernels wait: `OMP_WAIT_POLICY=PASSIVE` unless the
environment says otherwise (read once, when the OpenMP runtime loads at the first parallel
kernel). numba's OpenMP threads otherwise spin between parallel regions, and the optimizer
launches thousands of tiny ones (the compass search's two halves of a probe set): on a machine
whose cores are taken by other work the spinning thread stole the working one's core and the
demo's optimisation took 25 s instead of about 1 s (issue 14), four cameras on the walled
benchmark floor 80-90 s instead of 4.5 s beside two busy processes (`docs/benchmarks.md`).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = ["configure", "is_warm", "numba_subdirectory", "source_digest"]

_ROOT = Path(__file__).resolve().parent


# The packages holding compiled kernels, and the model whose constants they may freeze in:
# editing the file formats, video, robots or drawings must not throw away minutes of compile.
COMPILED_PACKAGES = ("model", "floorplan", "kernels", "optimize")


def source_digest() -> str:
    """A short hash of every Python file of the compiled packages (path and content)."""
    h = hashlib.sha256()
    files = [_ROOT / "__init__.py", _ROOT / "jit_cache.py"]
    for package in COMPILED_PACKAGES:
        files += sorted((_ROOT / package).rglob("*.py"))
    for path in files:
        h.update(path.relative_to(_ROOT).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _parent() -> Path:
    env = os.environ.get("VANTAGE_NUMBA_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "vantage" / "numba"


def configure() -> Path:
    """Point numba's cache at this source's directory (before any kernel module is imported),
    and let its parallel threads sleep rather than spin while they wait."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    digest = source_digest()
    for parent in (_parent(), Path(tempfile.gettempdir()) / f"vantage-numba-{os.getuid()}"):
        target = parent / digest
        try:
            target.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        for old in parent.iterdir():
            if old.is_dir() and old.name != digest and len(old.name) == len(digest):
                shutil.rmtree(old, ignore_errors=True)  # another source's kernels: stale
        _use(target)
        return target
    return cache_dir()


def _use(target: Path) -> None:
    global _CACHE_DIR
    _CACHE_DIR = target
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = str(target)
    else:
        os.environ["NUMBA_CACHE_DIR"] = str(target)


_CACHE_DIR: Path | None = None


def cache_dir() -> Path:
    """The directory numba caches this source's kernels in (numba's own setting once loaded)."""
    numba = sys.modules.get("numba")
    if numba is not None and numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR)
    return _CACHE_DIR if _CACHE_DIR is not None else Path("")


# Kernels only the planar model compiles (set-up warms the mounted ones): their index files say
# that its first optimisation, and the app's first planar heatmap, have run.
PLANAR_OPTIMIZER = ("planar.level_best_yaw",)
PLANAR_APP = (*PLANAR_OPTIMIZER, "planar.level_surface_kernel")


def numba_subdirectory(package_dir: Path) -> str:
    """The folder, inside the cache directory, where numba keeps the kernels of the modules in
    `package_dir`: the folder's name and a SHA-1 of its absolute path (numba's
    `_CacheLocator.get_suitable_cache_subpath`, computed here so that numba is not imported)."""
    path = os.path.abspath(package_dir)
    digest = hashlib.sha1(path.encode()).hexdigest()
    return f"{os.path.basename(path)}_{digest}"


def is_warm(kernels: Sequence[str] = ()) -> bool:
    """True once this install's kernels have been compiled into the cache at least once, and
    each of `kernels` ("module.function") too: e.g. `PLANAR_OPTIMIZER`, the paper's planar
    model's level kernels, which set-up does not compile (docs/benchmarks.md "CI time": a first
    planar design compiles them for one to two minutes).

    False means the next optimisation compiles them (minutes on two cores), which the app and
    the set-up script say so that a first run does not look hung. Two checkouts of the same
    source share the cache directory (it is named after the source), but numba files each
    checkout's kernels under its own path: a second clone found the first one's kernels, was
    called warm, skipped the warm-up and then compiled for 4 minutes in the app's first
    optimisation without a word (2026-12-25). So the kernels package's own folder is checked.
    """
    folder = cache_dir() / numba_subdirectory(_ROOT / "kernels")
    if not (folder.is_dir() and any(folder.glob("*.nbi"))):
        return False
    return all(any(folder.glob(f"{name}-*.nbi")) for name in kernels)
