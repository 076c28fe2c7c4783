"""The default time budget and quality target of the tet improvement pipeline (no kernels: cheap to
import, so the filters can show them in their tooltips)."""

from __future__ import annotations

#: The default time budget (:func:`default_time_limit`), seconds: a base, a share per input tet
#: and a larger share per input sliver (a tet below the first stage's threshold): the work grows
#: with both. MMG's ``-optim -nosurf`` took 0.3 s + 0.016-0.027 ms per tet on fair TetGen meshes
#: (icosphere, torus, bob, blub) and about 0.8 ms more per such sliver on bad ones (annulus,
#: capsule: benchmarks/bench_tet_improvement.py); this budget is about twice that, leaving room
#: for the last chunk and the output within 3x.
BUDGET_BASE = 0.5
BUDGET_PER_TET = 3.5e-5
BUDGET_PER_SLIVER = 2e-3


def default_time_limit(n_tets: int, n_slivers: int) -> float:
    """The default time budget of :func:`improve_tet_mesh`, seconds: :data:`BUDGET_BASE` plus
    :data:`BUDGET_PER_TET` per input tet plus :data:`BUDGET_PER_SLIVER` per input tet below the
    first stage's quality threshold (:data:`meshlab_smooth.tet.improve.pipeline.STAGES`)."""
    return BUDGET_BASE + BUDGET_PER_TET * n_tets + BUDGET_PER_SLIVER * n_slivers


#: Default quality below which a tet is worked on (combined measure: about 35 deg of dihedral /
#: 0.29 of normalized solid angle); the run ends when no tet is below it. Within the default budget
#: a queue this narrow reaches a better worst quality than a wider one; with time, 0.6 goes on to
#: about 41 deg on the benchmark's icosphere (README, "Beyond the default target").
DEFAULT_THRESHOLD = 0.5
