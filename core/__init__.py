"""Vantage: the model, optimizer, video analysis and file formats (no UI imports)."""

from vantage.core.jit_cache import configure as _configure_jit_cache
from vantage.core.jit_cache import configure_threads as _configure_threads

_configure_jit_cache()
_configure_threads()
