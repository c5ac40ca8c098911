"""Scenario checks: compare co-simulated results with expected (analytic) values.

Kinds (``[[checks]]`` in a scenario file; numbers may be replaced by ``"instance.variable"``, meaning that
recorded variable's final value, e.g. the final time ``ctrl.Tf`` a controller designed):

- ``at_time``: |variable(time) - expected| <= tol, at the first communication point at or after ``time``;
- ``final``: |variable(end) - expected| <= tol;
- ``max_abs``: max |variable - reference| over [t0, t1] <= bound (reference: a number or a variable);
- ``min``: min variable over (t0, t1) > bound; ``max``: max variable over [t0, t1] <= bound;
- ``equal``: max |variable - other| <= tol over the whole run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .scenario import Check, Scenario


@dataclass(frozen=True)
class CheckResult:
    """One evaluated check: what was expected, what we got, the tolerance, pass or fail."""

    name: str
    kind: str
    expected: str
    got: float
    tolerance: str
    passed: bool

    def row(self) -> str:
        mark = "PASS" if self.passed else "FAIL"
        return f"[{mark}] {self.name}: expected {self.expected}, got {self.got:.6g} ({self.tolerance})"


def _value(res: np.ndarray, x: Any) -> float:
    if isinstance(x, str):
        return float(res[x][-1])
    return float(x)


def _window(res: np.ndarray, opts: dict[str, Any], open_left: bool = False) -> np.ndarray:
    t = res["time"]
    t0 = _value(res, opts.get("t0", float(t[0])))
    t1 = _value(res, opts.get("t1", float(t[-1])))
    tol = 1e-12 * max(1.0, abs(t1))
    mask = (t > t0 + tol) if open_left else (t >= t0 - tol)
    mask &= t <= t1 + tol
    return mask


def evaluate(check: Check, res: np.ndarray) -> CheckResult:
    """Evaluate one check against a result array of :class:`frictionfmu.master.Master`."""
    o = check.options
    y = res[check.variable]
    if check.kind == "at_time":
        t_at = _value(res, o["time"])
        idx = int(np.searchsorted(res["time"], t_at - 1e-12 * max(1.0, abs(t_at))))
        idx = min(idx, len(y) - 1)
        exp = _value(res, o["expected"])
        got = float(y[idx])
        tol = float(o.get("tol", 0.0))
        return CheckResult(check.name, check.kind, f"{exp:.9g} at t = {res['time'][idx]:.6g} s", got,
                           f"|error| = {abs(got - exp):.3g} <= {tol:g}", abs(got - exp) <= tol)
    if check.kind == "final":
        exp = _value(res, o["expected"])
        got = float(y[-1])
        tol = float(o.get("tol", 0.0))
        return CheckResult(check.name, check.kind, f"{exp:.9g}", got, f"|error| = {abs(got - exp):.3g} <= {tol:g}",
                           abs(got - exp) <= tol)
    if check.kind == "max_abs":
        m = _window(res, o)
        ref = res[o["reference"]][m] if isinstance(o.get("reference"), str) else float(o.get("reference", 0.0))
        got = float(np.max(np.abs(y[m] - ref))) if m.any() else 0.0
        bound = _value(res, o["bound"])
        return CheckResult(check.name, check.kind, f"max |{check.variable} - ref| <= {bound:g}", got,
                           f"bound {bound:g}", got <= bound)
    if check.kind in ("min", "max"):
        m = _window(res, o, open_left=check.kind == "min")
        bound = _value(res, o["bound"])
        if check.kind == "min":
            got = float(np.min(y[m])) if m.any() else float("inf")
            return CheckResult(check.name, check.kind, f"min > {bound:g}", got, "strict lower bound", got > bound)
        got = float(np.max(y[m])) if m.any() else float("-inf")
        return CheckResult(check.name, check.kind, f"max <= {bound:g}", got, "upper bound", got <= bound)
    if check.kind == "equal":
        other = res[o["other"]]
        got = float(np.max(np.abs(y - other)))
        tol = float(o.get("tol", 0.0))
        return CheckResult(check.name, check.kind, f"{check.variable} == {o['other']}", got, f"<= {tol:g}",
                           got <= tol)
    raise ValueError(f"unknown check kind {check.kind!r}")


def evaluate_all(scenario: Scenario, res: np.ndarray) -> list[CheckResult]:
    """Every check of a scenario."""
    return [evaluate(c, res) for c in scenario.checks]
