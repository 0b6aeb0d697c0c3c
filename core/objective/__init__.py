"""The objective of given poses and of one more camera anywhere.

- `evaluate`: score camera poses and explain the result per camera and per walk;
- `surface`: the objective surface (the paper's heatmap), best single camera per floor cell;
- `simulated_installs`: what a layout still scores once installed within a tolerance.
"""

from __future__ import annotations

from vantage.core.objective.evaluate import evaluate
from vantage.core.objective.simulated_installs import (
    InstallCheck,
    installation_check,
    with_tolerance_report,
)
from vantage.core.objective.surface import (
    Surface,
    objective_surface,
    residual_weight,
    surface_grid,
)

__all__ = [
    "InstallCheck",
    "Surface",
    "evaluate",
    "installation_check",
    "objective_surface",
    "residual_weight",
    "surface_grid",
    "with_tolerance_report",
]
