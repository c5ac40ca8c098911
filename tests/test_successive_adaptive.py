"""Successive application with friction adaptation (Kim & Singh 2005, Sec. 6; issue 4 item 6).

The controller's Coulomb friction is mis-estimated by +-10%. Each move's coast (no input, mass 1 sliding)
gives fc exactly from the measured momentum; the next move is designed from the measured, vibrating state
with it. Without adaptation the error stalls near 1 mm (tests/test_kim_singh_cosim.py says why)."""

from __future__ import annotations

from pathlib import Path

import pytest
from frictionfmu.master import Master
from frictionfmu.scenario import load

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "kim_singh_2005" / "successive_adaptive.toml"
FC_TRUE = 111.0
D = 0.1


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("fc_error", [-0.1, 0.1])
def test_adaptive_successive_application_reaches_one_micrometre(version: int, fc_error: float) -> None:
    sc = load(SCENARIO)
    m = Master(sc, fmi_version=version, parameters={"ctrl.fc": FC_TRUE * (1 + fc_error)})
    try:
        r = m.run()
    finally:
        m.close()
    moves = int(r["ctrl.moves"][-1])
    err1 = float(r["plant.x1"][-1] - D)
    err2 = float(r["plant.x2"][-1] - D)
    fc_est = float(r["ctrl.fc_est"][-1])
    print(f"fc error {fc_error:+.0%}, FMI {version}: {moves} moves, x1 - d = {err1:.3g} m, x2 - d = {err2:.3g} m, "
          f"fc estimate {fc_est}")
    # the estimate is the plant's true Coulomb friction (the plant instance's own parameter), to round-off,
    # and the first move was designed with the mis-estimated value the test set
    assert sc.fmus["plant"].parameters["fc"] == FC_TRUE
    assert abs(fc_est - FC_TRUE) <= 1e-9 * FC_TRUE
    first = r["ctrl.fc_est"][r["ctrl.moves"] == 1]
    assert first.size and first[0] == pytest.approx(FC_TRUE * (1 + fc_error), rel=1e-15)
    assert r["ctrl.done"][-1] == 1.0
    assert moves <= 3
    assert abs(err1) <= 1e-6 and abs(err2) <= 1e-6
    # the first move alone leaves a millimetre-scale error: the second move did the work
    first_stop = r["ctrl.error"][r["ctrl.moves"] == 2]
    assert first_stop.size and abs(first_stop[0]) > 1e-3
