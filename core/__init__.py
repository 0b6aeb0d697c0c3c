"""Vantage: the model, optimizer, video analysis and file formats (no UI imports)."""

from vantage.core.jit_cache import configure as _configure_jit_cache

_configure_jit_cache()
