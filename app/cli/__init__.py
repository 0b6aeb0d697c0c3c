"""The `vantage` command line: `main(argv)` for code and tests, `run()` for the console script."""

from __future__ import annotations

from vantage.app.cli.args import EXIT_BAD_INPUT, EXIT_OK
from vantage.app.cli.main import build_parser, main, run

__all__ = ["EXIT_BAD_INPUT", "EXIT_OK", "build_parser", "main", "run"]
