"""Kim & Singh (2005) studies: the paper's figures from co-simulations PulseSequencer -> FloatingOscillator.

Every study co-simulates through :mod:`frictionfmu.analyses.ks_runs` (the fmpy master or the native loop;
sweeps on Dask through :func:`frictionfmu.parallel.run_sweep`), compares with the analytic designs and
responses of :mod:`frictionfmu.analytic.kim_singh` (three_pulse, bounds, stiction, simulation),
and writes PNG figures and CSV tables:

``kim_singh_fig3_5``
    Three-pulse move (Sec. 6, d = 0.1 m): input (Fig. 3), response (Fig. 4), decoupled states (Fig. 5).
``kim_singh_fig6`` / ``kim_singh_fig7``
    Amplitudes versus displacement (Fig. 6) and versus the flexible frequency (Fig. 7), one
    co-simulation per point; the FMU's refusals beside the analytic bounds (Eq. 27-41, Eq. 43).
``kim_singh_fig8_9``
    Final error of mass 1 (Fig. 8) and residual energy (Fig. 9) over the errors of the controller's
    spring constant and Coulomb friction estimates (the plant keeps the true values).
``kim_singh_sec8``
    Stiction-aware profile (Sec. 7-8): d = 0.01 m with and without spring-force compensation
    (Figs. 13-16), d = 0.001 m without (Figs. 17-19).
``kim_singh_successive``
    Successive application (Sec. 6) with the Coulomb friction mis-estimated.

Options of each study are the keys of the scenario's ``[analysis]`` table (documented per study). One module
per figure family (``ks_fig3_5``, ``ks_fig6_7``, ``ks_fig8_9``, ``ks_sec8``, ``ks_successive``; shared pieces in
``ks_common``); this module names them all.
"""

from __future__ import annotations

from .ks_fig3_5 import fig3_5
from .ks_fig6_7 import fig6, fig7
from .ks_fig8_9 import fig8_9, map_grid
from .ks_sec8 import sec8, uncompensated_scenario
from .ks_successive import successive

__all__ = ["fig3_5", "fig6", "fig7", "fig8_9", "map_grid", "sec8", "successive", "uncompensated_scenario"]
