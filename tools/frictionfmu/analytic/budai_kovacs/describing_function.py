"""Budai & Kovacs (2017) Sec. 3.2 (Eqs. 5-13): the describing function of Coulomb friction."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..arrays import FloatArray


def coulomb_effective_damping(fc: ArrayLike, V: ArrayLike) -> FloatArray:
    """Describing function of Coulomb friction as a viscous coefficient, ``b_C = N(V) = 4 fc/(pi V)``, Eq. 10.

    Parameters
    ----------
    fc : array_like
        Coulomb friction, N m.
    V : array_like
        Velocity amplitude, rad/s (Eq. 13: ``V = v0``).

    Returns
    -------
    ndarray
        ``b_C`` in N m s. Table 1: ``fc = 10.5 mNm``, ``V = 32.4593 rad/s`` gives 0.41187 mNm s.
    """
    return 4.0 * np.asarray(fc, dtype=float) / (np.pi * np.asarray(V, dtype=float))


