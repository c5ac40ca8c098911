"""What the Kim & Singh (2005) studies share: the oscillator a scenario describes, its switching times, the
checks they report, the Dask sweep of :func:`~frictionfmu.analyses.ks_runs.cosim_point` (and its ``workers``
option) and the design status an FMU refusal names. Each study declares its ``[analysis]`` options
(:mod:`frictionfmu.analyses.options`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import bundle
from ..analytic import kim_singh as ks
from ..checks import CheckResult
from ..parallel import run_sweep
from ..scenario import Scenario
from ..simulation import Run
from . import AnalysisContext
from .ks_runs import cosim_point, parameter
from .options import at_least

PLANT_KEYS = ("m1", "m2", "k", "fc", "fs")
WORKERS = at_least(0, 2)  # option ``workers`` of a sweeping study: local Dask processes (0: in this process)


def at_most(name: str, got: float, bound: float, what: str) -> CheckResult:
    """``got <= bound`` (NaN fails)."""
    return CheckResult(name, "analysis", f"{what} <= {bound:g}", float(got), f"bound {bound:g}",
                       bool(got <= bound))


def holds(name: str, ok: bool, what: str, got: float = math.nan) -> CheckResult:
    """A condition that must hold (``got``: a number to show beside it)."""
    return CheckResult(name, "analysis", what, float(got), "condition", bool(ok))


def oscillator(sc: Scenario, inst: str, overrides: dict[str, float] | None = None) -> ks.FloatingOscillator:
    """The floating oscillator an instance describes: the controller's model (``ctrl``) or the plant."""
    p = {n: parameter(sc, f"{inst}.{n}", overrides) for n in PLANT_KEYS}
    u_max = parameter(sc, "ctrl.u_max", overrides)
    return ks.FloatingOscillator(p["m1"], p["m2"], p["k"], p["fc"], p["fs"], u_max)


def switching_times(sc: Scenario, n: int = 3) -> tuple[float, ...]:
    """The controller's ``T1 .. Tn`` [s]."""
    return tuple(parameter(sc, f"ctrl.T{i}") for i in range(1, n + 1))


def final(res: np.ndarray, name: str) -> float:
    return float(res[name][-1])


def need(run: Run, what: str) -> np.ndarray:
    """The recorded array of ``run``; a co-simulation the FMUs refused is an error of the study ``what``."""
    if run.refused:
        raise RuntimeError(f"{what}: the co-simulation failed: {run.refused}")
    return run.res


def sweep(sc: Scenario, tasks: list[dict[str, Any]], ctx: AnalysisContext, workers: int) -> list[dict[str, Any]]:
    """Run :func:`cosim_point` over ``tasks`` on Dask (``workers`` local processes, or ``ctx.scheduler``); the
    tasks carry ``sc`` as content (its bundle's digest; the bundle goes to each worker once), not a path."""
    digest, payload = bundle.shipped(sc, int(ctx.fmi_version or sc.fmi_version))
    return run_sweep([{**t, "bundle": digest} for t in tasks], cosim_point, scheduler=ctx.scheduler,
                     workers=workers, progress=False, payloads=[payload])


def failure(row: dict[str, Any]) -> str:
    """Why a point of :func:`sweep` has no result: the FMU's refusal, else the task's error (``""``: it has one)."""
    return row.get("refused") or row.get("error", "")


def refusal_reason(text: str) -> str:
    """The design status named in an FMU refusal (``PD_...`` / ``stiction design status``)."""
    for tok in ("PD_ILL_CONDITIONED", "PD_NO_COAST_SOLUTION", "PD_NO_CONVERGENCE", "PD_A0_BELOW_STATIC",
                "PD_AMPLITUDE_ABOVE_MAX", "PD_VELOCITY_NOT_POSITIVE", "PD_BAD_INPUT"):
        if tok in text:
            return tok
    return text[:80]
