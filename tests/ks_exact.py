"""An independent formulation of a Kim & Singh (2005) three-pulse move, for tests: the floating oscillator
(Eq. 1-2) under the input levels of Eq. 11, integrated exactly by the matrix exponential of the linear
system with the Coulomb friction fc of mass 1 sliding forward (no code of frictionfmu.analytic)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.linalg import expm


def three_pulse_end(m1: float, m2: float, k: float, fc: float, A: Sequence[float], T: Sequence[float],
                    tf: float, samples: int = 200) -> tuple[np.ndarray, float]:
    """State ``(x1, v1, x2, v2)`` at ``tf`` from rest at 0, and the least v1 on (0, tf] (sampled)."""
    levels = [A[0], A[0] - A[1], A[0] - A[1] + A[2], A[0] - A[1] + A[2] - A[3]]  # steps at T1, T2, T3
    z = np.array([0.0, 0.0, 0.0, 0.0, 1.0])  # (x1, v1, x2, v2, 1)
    v1_min = np.inf
    for t0, t1, u in zip((0.0, *T), (*T, tf), levels, strict=True):
        M = np.zeros((5, 5))
        M[0, 1] = M[2, 3] = 1.0
        M[1, 0], M[1, 2], M[1, 4] = -k / m1, k / m1, (u - fc) / m1
        M[3, 0], M[3, 2] = k / m2, -k / m2
        for s in np.linspace(0.0, t1 - t0, samples)[1:]:
            v1_min = min(v1_min, float((expm(M * s) @ z)[1]))
        z = expm(M * (t1 - t0)) @ z
    return z[:4], v1_min
