"""Experiments that run the whole chain — walks, optimizer, robot — and measure the outcome.

- `active_vision`: the paper's active-vision experiment (Section VI, Table I) on a robot
  endpoint (the simulator by default), the paper's open loop against ours.
"""

from __future__ import annotations
