"""FloatingOscillator FMU with viscous friction b1 on mass 1 (FMI 2 and 3): the parameter reaches the plant.

Expected values are independent of the FMU: the frictionless plant (fs = fc = 0) is a linear 4-state system,
solved here by scipy's matrix exponential; an invalid b1 is refused with a message that names it.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import VERSIONS, fmu_file
from frictionfmu.fmu import FmuError, Slave
from scipy.linalg import expm

P = {"m1": 80.0, "m2": 100.0, "k": 111111.11111111111, "c": 40.0, "fc": 0.0, "fs": 0.0, "b1": 700.0}


@pytest.mark.parametrize("version", VERSIONS)
def test_viscous_mass_1_against_matrix_exponential(version):
    s = Slave(fmu_file("FloatingOscillator", version), "osc")
    s.setup(0.0, None, {**P, "v1_0": 0.2, "x2_0": 2e-3, "u": 50.0})
    s.exit_init()
    m1, m2, k, c, b1 = P["m1"], P["m2"], P["k"], P["c"], P["b1"]
    A = np.zeros((5, 5))  # z = (x1, v1, x2, v2, u), u held
    A[0, 1] = A[2, 3] = 1.0
    A[1, :5] = [-k / m1, -(b1 + c) / m1, k / m1, c / m1, 1.0 / m1]
    A[3, :4] = [k / m2, c / m2, -k / m2, -c / m2]
    z0 = np.array([0.0, 0.2, 2e-3, 0.0, 50.0])
    h = 1e-3
    for i in range(300):
        s.do_step(i * h, h)
    z = expm(A * 0.3) @ z0
    got = [s.get(n) for n in ("x1", "v1", "x2", "v2")]
    s.terminate()
    s.free()
    assert np.allclose(got, z[:4], rtol=1e-12, atol=1e-15), (got, z[:4])


@pytest.mark.parametrize("version", VERSIONS)
def test_negative_b1_is_refused_with_its_name(version):
    """The set itself fails (min = 0 in the variable table), naming b1, its value and the range."""
    s = Slave(fmu_file("FloatingOscillator", version), "osc")
    with pytest.raises(FmuError, match=r"b1 = -3 is out of range: allowed \[0, inf\]"):
        s.setup(0.0, None, {"b1": -3.0})
    s.free()
