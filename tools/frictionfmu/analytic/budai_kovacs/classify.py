"""Envelope analysis and the stable / unstable / undecided verdict of a simulated sampled loop
(the reference for the stability map of Budai & Kovacs 2017, Fig. 4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..arrays import FloatArray
from .simulation import EventKind, SampledRun


@dataclass(frozen=True)
class Envelope:
    """Successive extrema of ``x(t)`` (located exactly at the events ``v = 0``).

    Attributes
    ----------
    t : ndarray, shape (k,)
        Times of the extrema, s (includes the start if it is at rest).
    peaks : ndarray, shape (k,)
        Signed positions at the extrema, rad.
    amplitudes : ndarray, shape (k,)
        ``|peaks|``, rad.
    differences : ndarray, shape (k-1,)
        ``amplitudes[i] - amplitudes[i+1]`` (positive when decaying); nearly constant for a Coulomb-damped
        oscillator whose sampling effect is neutral (linear envelope), growing in ``i`` when Coulomb
        friction defeats a sampling-induced negative damping (concave envelope).
    ratios : ndarray, shape (k-1,)
        ``amplitudes[i+1] / amplitudes[i]``; nearly constant for a linear (viscous) oscillator.
    ends_stuck : bool
        The last extremum is a stick event (its half-cycle was cut short by friction).
    """

    t: FloatArray
    peaks: FloatArray
    amplitudes: FloatArray
    differences: FloatArray
    ratios: FloatArray
    ends_stuck: bool = False

    def shape(self, rel_tol: float = 0.05) -> str:
        """Qualitative envelope shape: ``exponential``, ``linear``, ``concave``, ``convex`` or ``n/a``.

        Only full swings are used (a final stick event ends a partial half-cycle and is dropped).
        ``'exponential'`` if the ratios vary by less than ``rel_tol`` (relative spread), else
        ``'linear'`` if the differences do, else ``'concave'`` if the differences grow along the sequence
        (the amplitude sequence has negative second differences: a decay that accelerates, the
        signature of Coulomb friction defeating sampling-induced negative damping) and ``'convex'`` if
        they shrink (e.g. an accelerating growth).
        """
        r, d = self.ratios, self.differences
        if self.ends_stuck:
            r, d = r[:-1], d[:-1]
        if r.size < 3:
            return "n/a"
        if np.ptp(r) <= rel_tol * abs(np.mean(r)):
            return "exponential"
        if np.ptp(d) <= rel_tol * abs(np.mean(d)):
            return "linear"
        slope = np.polyfit(np.arange(d.size), d, 1)[0]  # d_n = a_n - a_{n+1}: concave iff d_n grows
        return "concave" if slope > 0 else "convex"


def envelope(run: SampledRun) -> Envelope:
    """Peak sequence of a run: the positions at the velocity zeros (reversal and stick events).

    A start at rest counts as the first extremum; stop-and-go events are not extrema and are skipped.

    Parameters
    ----------
    run : SampledRun

    Returns
    -------
    Envelope
    """
    sel = [
        i
        for i, k in enumerate(run.event_kind)
        if k in (EventKind.REVERSAL, EventKind.STICK) or (k is EventKind.BREAKAWAY and i == 0)
    ]
    t = run.event_t[sel] if sel else np.empty(0)
    peaks = run.event_x[sel] if sel else np.empty(0)
    amp = np.abs(peaks)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = amp[1:] / amp[:-1]
    ends_stuck = bool(sel) and run.event_kind[sel[-1]] is EventKind.STICK
    return Envelope(
        t=t, peaks=peaks, amplitudes=amp, differences=amp[:-1] - amp[1:], ratios=ratios, ends_stuck=ends_stuck
    )


class Verdict(StrEnum):
    """Outcome of :func:`classify_run`."""

    STABLE = "stable"
    UNSTABLE = "unstable"
    UNDECIDED = "undecided"


@dataclass(frozen=True)
class StabilityVerdict:
    """Classification of a run with the reason for it.

    Attributes
    ----------
    verdict : Verdict
    reason : str
    envelope : Envelope
    """

    verdict: Verdict
    reason: str
    envelope: Envelope = field(repr=False)


def classify_run(run: SampledRun, growth_factor: float = 2.0, decay_factor: float = 0.5) -> StabilityVerdict:
    """Classify a run as stable or unstable over its horizon.

    Rules, in order:

    1. stuck forever (at rest at a sampling instant with ``|x| <= fc/kp``): **stable**;
    2. fewer than 3 extrema: **undecided**;
    3. amplitude of the last extremum above ``growth_factor`` times the first, or the run stopped at
       ``x_limit``: **unstable**; below ``decay_factor`` times the first: **stable**;
    4. otherwise the trend of the last few half-cycle ratios decides: all above 1 -> unstable, all
       below 1 -> stable, else undecided.

    Parameters
    ----------
    run : SampledRun
    growth_factor, decay_factor : float, optional
        Thresholds of rule 3 on ``amplitudes[-1] / amplitudes[0]``.

    Returns
    -------
    StabilityVerdict
    """
    env = envelope(run)
    if run.stuck_forever_at is not None:
        t_stick = run.stuck_forever_at * run.tau
        return StabilityVerdict(
            Verdict.STABLE,
            f"stuck forever at x = {run.x[-1]:.6g} rad (|x| <= fc/kp = {run.sticking_zone:.6g} rad) "
            f"from t = {t_stick:.6g} s after {env.amplitudes.size} extrema",
            env,
        )
    if env.amplitudes.size < 3:
        return StabilityVerdict(Verdict.UNDECIDED, "fewer than 3 extrema over the horizon", env)
    growth = env.amplitudes[-1] / env.amplitudes[0]
    horizon = run.t[-1]
    if growth > growth_factor or (run.x.size and not np.all(np.isfinite(run.x))):
        return StabilityVerdict(Verdict.UNSTABLE, f"amplitude grew by {growth:.4g} over {horizon:.4g} s", env)
    if growth < decay_factor:
        return StabilityVerdict(
            Verdict.STABLE, f"amplitude decayed by {growth:.4g} over {horizon:.4g} s", env
        )
    tail = env.ratios[-6:]
    if np.all(tail > 1.0):
        return StabilityVerdict(
            Verdict.UNSTABLE, f"amplitude growing (last ratios {tail.min():.6f}..{tail.max():.6f})", env
        )
    if np.all(tail < 1.0):
        return StabilityVerdict(
            Verdict.STABLE, f"amplitude decaying (last ratios {tail.min():.6f}..{tail.max():.6f})", env
        )
    return StabilityVerdict(Verdict.UNDECIDED, f"amplitude ratio {growth:.4g}, no clear trend", env)
