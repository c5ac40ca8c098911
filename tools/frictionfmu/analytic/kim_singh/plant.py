"""The plant of Kim & Singh (2005), the floating oscillator with friction on mass 1 (Eq. 1-8, Table 1),
and the three-pulse design's data (switch times, amplitudes, final time)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..arrays import FloatArray


@dataclass(frozen=True)
class FloatingOscillator:
    """Floating oscillator with static/Coulomb friction on mass 1 (Fig. 1, Eq. 1-8; Table 1).

    Parameters
    ----------
    m1, m2 : float
        Masses [kg]; mass 1 carries the input and the friction.
    k : float
        Spring constant [N/m].
    fc, fs : float
        Coulomb and static friction [N], ``0 < fc <= fs``.
    u_max : float
        Peak input ``u_p`` of Eq. 27 [N], ``> 0`` (``inf``: no limit).
    """

    m1: float
    m2: float
    k: float
    fc: float
    fs: float
    u_max: float = math.inf

    def __post_init__(self) -> None:
        for name in ("m1", "m2", "k", "fc"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r}, allowed 0 < {name} < inf")
        if not (math.isfinite(self.fs) and self.fs >= self.fc):
            raise ValueError(f"fs = {self.fs!r} N, allowed fc = {self.fc} N <= fs < inf")
        if not self.u_max > 0.0:
            raise ValueError(f"u_max = {self.u_max!r} N, allowed 0 < u_max <= inf")

    @classmethod
    def from_omega(
        cls, omega: float, m1: float = 80.0, m2: float = 100.0, fc: float = 111.0, fs: float = 137.0,
        u_max: float = 1000.0,
    ) -> FloatingOscillator:
        """Plant with natural frequency ``omega`` [rad/s]: ``k = omega^2 m1 m2 / (m1 + m2)`` (Eq. 8)."""
        return cls(m1, m2, omega * omega * m1 * m2 / (m1 + m2), fc, fs, u_max)

    def with_omega(self, omega: float) -> FloatingOscillator:
        """The same masses and friction with the spring retuned to ``omega`` [rad/s] (Fig. 7)."""
        return FloatingOscillator.from_omega(omega, self.m1, self.m2, self.fc, self.fs, self.u_max)

    @property
    def total_mass(self) -> float:
        """``M = m1 + m2`` [kg]."""
        return self.m1 + self.m2

    @property
    def omega(self) -> float:
        """Flexible-mode frequency ``sqrt(k (m1 + m2) / (m1 m2))`` [rad/s] (Eq. 8)."""
        return math.sqrt(self.k * self.total_mass / (self.m1 * self.m2))

    @property
    def omega_s(self) -> float:
        """Frequency of mass 2 while mass 1 is stuck, ``sqrt(k / m2)`` [rad/s] (Eq. 57)."""
        return math.sqrt(self.k / self.m2)


#: Table 1 of the paper: m1 = 80 kg, m2 = 100 kg, omega = 50 rad/s, u_p = 1000 N, fs = 137 N, fc = 111 N.
TABLE1 = FloatingOscillator.from_omega(50.0)


class DesignError(ValueError):
    """No three-pulse design exists (in the search window) for the requested move."""




class PulseTimes(NamedTuple):
    """Switching times of the three-pulse profile, ``0 < T1 < T2 < T3`` [s] (Fig. 2)."""

    T1: float
    T2: float
    T3: float




#: Switching times of the main case (Sec. 6, Eq. 42, Fig. 3-5) [s].
MAIN_TIMES = PulseTimes(0.1, 0.2, 0.3)
#: Switching times of Fig. 6 (and, by Eq. 43, of Fig. 7) [s].
FIG6_TIMES = PulseTimes(0.04, 0.08, 0.12)


def _check_times(times: Sequence[float]) -> PulseTimes:
    T1, T2, T3 = (float(x) for x in times)
    if not (all(math.isfinite(x) for x in (T1, T2, T3)) and 0.0 < T1 < T2 < T3):
        raise ValueError(f"T1 = {T1}, T2 = {T2}, T3 = {T3} s, allowed 0 < T1 < T2 < T3 < inf")
    return PulseTimes(T1, T2, T3)


@dataclass(frozen=True)
class ThreePulseDesign:
    """A three-pulse design: amplitudes and final time for the move ``0 -> d``.

    Attributes
    ----------
    plant : FloatingOscillator
    d : float
        Commanded displacement [m].
    times : PulseTimes
        Switching times [s].
    A : tuple of float
        ``(A0, A1, A2, A3)`` [N] (Eq. 11).
    Tf : float
        Final time [s] (Eq. 19).
    """

    plant: FloatingOscillator
    d: float
    times: PulseTimes
    A: tuple[float, float, float, float]
    Tf: float

    @property
    def Tc(self) -> float:
        """Coast time ``Tf - T3`` [s]."""
        return self.Tf - self.times.T3

    @property
    def levels(self) -> tuple[float, float, float]:
        """Applied input on ``[0, T1)``, ``[T1, T2)``, ``[T2, T3)`` [N] (Fig. 2(a))."""
        A0, A1, A2, _ = self.A
        return (A0, A0 - A1, A0 - A1 + A2)

    @property
    def peak_input(self) -> float:
        """``max |u|`` over the profile [N] (Eq. 27)."""
        return max(abs(x) for x in self.levels)

    def steps(self) -> tuple[FloatArray, FloatArray]:
        """Friction-biased input of Eq. 11 as steps: amplitudes ``a_j`` [N] at times ``tau_j`` [s]."""
        A0, A1, A2, A3 = self.A
        fc = self.plant.fc
        T1, T2, T3 = self.times
        return np.array([A0 - fc, -A1, A2, -A3, fc]), np.array([0.0, T1, T2, T3, self.Tf])

    def u(self, t: ArrayLike) -> FloatArray:
        """Input ``u(t)`` [N] of the profile (Fig. 2(a)); 0 before 0 and from ``T3`` on."""
        t = np.asarray(t, dtype=float)
        T1, T2, T3 = self.times
        lv = self.levels
        return np.select([t < 0.0, t < T1, t < T2, t < T3], [0.0, lv[0], lv[1], lv[2]], 0.0)


