"""Test-wide settings.

Hypothesis draws the same examples on every run ("repeatable", the default): a property that
fails must fail on every run, so a red CI run names a change, not the luck of the day's draw.
`VANTAGE_HYPOTHESIS=explore` draws new examples each run, to look for cases the fixed draw
misses (a case found that way becomes a worked example or a fix, see docs/decisions.md).
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("VANTAGE_HYPOTHESIS", "repeatable"))
