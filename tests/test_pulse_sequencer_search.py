"""The PulseSequencer FMU designs every move by one search (issue 16): in the Fig. 7 band where the paper's
iteration fails (76-81 rad/s), the FMU lands a move wherever a feasible design exists, in FMI 2.0 and 3.0.

Expected values: the independent Python formulation (``frictionfmu.analytic.kim_singh.three_pulse_designs``, every
root of Eq. 16 in its window, checked against Sec. 5) says where a feasible design exists and its Tf; landing is
measured on the exact FloatingOscillator FMU (rest at d, no residual vibration).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from frictionfmu.analytic import kim_singh as ks
from frictionfmu.scenario import load
from frictionfmu.simulation import simulate as cosimulate

SCEN = Path(__file__).resolve().parents[1] / "scenarios" / "kim_singh_2005"
MU = ks.TABLE1.m1 * ks.TABLE1.m2 / (ks.TABLE1.m1 + ks.TABLE1.m2)
D = 0.1
#: the Fig. 7 study's grid (fig7.toml: 81 points over 20-100 rad/s) inside the paper's failure band
BAND = [w for w in np.linspace(20.0, 100.0, 81) if 76.0 <= w <= 81.0]


@pytest.mark.parametrize("version", [2, 3])
def test_fig7_band_lands_a_move_wherever_a_feasible_design_exists(version: int) -> None:
    sc = load(SCEN / "fig7.toml")
    landed = 0
    for omega in BAND:
        k = float(omega * omega * MU)
        feasible = [x for x in ks.three_pulse_designs(ks.TABLE1.with_omega(float(omega)), D, ks.FIG6_TIMES)
                    if ks.pulse_bounds(x).feasible]
        run = cosimulate(sc, version, "fmpy", {"ctrl.k": k, "plant.k": k})
        if not feasible:
            assert run.refused and "(binding constraint: " in run.refused, (omega, run.refused)
            continue
        assert not run.refused, (omega, run.refused)
        res, t = run.res, run.res["time"]
        tf = float(res["ctrl.t_final"][-1])
        after = t >= tf
        e1 = float(np.max(np.abs(res["plant.x1"][after] - D)))
        e2 = float(np.max(np.abs(res["plant.x2"][after] - D)))
        print(f"\nFMI {version}, omega = {omega:g} rad/s: Tf = {tf:.9f} s (Python least feasible "
              f"{feasible[0].Tf:.9f} s), max |x1 - d| = {e1:.2e} m, max |x2 - d| = {e2:.2e} m from Tf on")
        assert abs(tf - feasible[0].Tf) <= 1e-9 * tf
        assert np.any(after) and e1 <= 1e-9 and e2 <= 1e-9
        landed += 1
    assert landed == len(BAND)  # every grid point of the band has a feasible design (Python), and each lands
