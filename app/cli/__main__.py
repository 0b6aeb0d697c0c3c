"""`python -m vantage.app.cli`: the same as the `vantage` console script."""

from vantage.app.cli.main import run

run()
