"""The array type of the analytic modules (one definition for every paper package)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]  # float64 arrays of any shape
