"""Budai & Kovács (2017) studies: the points of Table 2, the analytic charts, the stability map.

* ``bk_point``: co-simulate a Table 2 point with Coulomb friction and with the effective viscous damping
  (the two loops of one scenario), classify each trajectory (exact extrema from the communication points,
  :mod:`frictionfmu.analyses.bk_events`; rules of :func:`~frictionfmu.analytic.budai_kovacs.classify_run`),
  compare with Sec. 4 / Figs. 5-6 and with the exact reference simulator, measure the envelope
  (successive peak amplitudes, their differences and ratios) and draw it like Figs. 5 and 6.
* ``bk_charts``: Figs. 1, 3 and 4 from :mod:`frictionfmu.analytic.budai_kovacs`.
* ``bk_stability_map``: Fig. 4 by brute force, a co-simulation per ``(tau, kp)`` grid point (Dask), each
  classified, drawn with the analytic boundaries; agreement of Eq. 24 (and of the frictionless and
  describing-function criteria) with the simulation, which the exact reference simulator double-checks.

One module per study (``bk_point_study``, ``bk_chart_study``, ``bk_map_study``; shared pieces in ``bk_common``);
this module names them all.
"""

from __future__ import annotations

from .bk_chart_study import bk_charts, boundary_crossing
from .bk_map_study import analytic_predictions, bk_stability_map, map_grid, refine_limit
from .bk_point_study import bk_point, compare_with_reference

__all__ = ["analytic_predictions", "bk_charts", "bk_point", "bk_stability_map", "boundary_crossing",
           "compare_with_reference", "map_grid", "refine_limit"]
