"""How the compiled kernels' worker threads wait between parallel regions: passively.

numba's OpenMP layer (GNU libgomp here) lets an idle worker spin for a while before it sleeps.
The optimizer enters thousands of short parallel regions (every compass-search iteration spreads
its probes over both cores). When another program takes the cores - in the app, the browser
rendering the scene does - the spinning workers steal the time slices the working thread
needs: four cameras on the walled benchmark floor took 80-90 s with two busy processes beside
it, against 4.5 s with passive waiting (and 10-15 s serial). On a quiet machine passive waiting
costs little (docs/benchmarks.md, "Threads"). A user's own `OMP_WAIT_POLICY` is kept.

Like `jit_cache`, this must run before numba loads its threading layer, so `vantage.core`
calls it on import; libgomp reads the variable once, when it is loaded.
"""

from __future__ import annotations

import os

__all__ = ["configure"]


def configure() -> None:
    """Ask for passive waiting unless the user chose a policy."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
