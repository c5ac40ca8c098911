"""Kim & Singh (2005) Sec. 6 (``kim_singh_successive``): successive application of the three-pulse move with
the Coulomb friction mis-estimated."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analytic import kim_singh as ks
from ..scenario import Scenario
from ..simulation import simulate
from ..tables import write_rows
from . import AnalysisContext, AnalysisResult, register
from . import ks_plots as plots
from .ks_common import at_most, final, holds, need, oscillator, switching_times
from .ks_runs import parameter, settle
from .options import Opt, Options, Spec

# relative errors of the controller's fc (> -1: a positive estimate); absent: the scenario's own ctrl.fc
OPTIONS: Spec = {"fc_errors": Opt(list, None, lo=-1.0, lo_open=True, item=float, min_len=1)}


def _moves(res: np.ndarray, k: float, m2: float) -> list[dict[str, float]]:
    """Every move the sequencer made: start time, error and design at the start, and the residual vibration
    of mass 2 it starts with (``sqrt((x2 - x1)^2 + (v2/omega_s)^2)``, mass 1 at rest) [m]."""
    mv = res["ctrl.moves"]
    ws = math.sqrt(k / m2)
    out = []
    for n in np.unique(mv):
        i = int(np.argmax(mv == n))
        x1, x2, v2 = (float(res[f"plant.{v}"][i]) for v in ("x1", "x2", "v2"))
        out.append({"move": float(n), "t_start": float(res["time"][i]), "error": float(res["ctrl.error"][i]),
                    "Tf": float(res["ctrl.Tf"][i]), "A0": float(res["ctrl.A0"][i]),
                    "vibration_at_start": math.hypot(x2 - x1, v2 / ws)})
    return out


def _replay_move(res: np.ndarray, i0: int, i1: int, plant: ks.FloatingOscillator, t_end: float) -> tuple:
    """State ``t_end`` after sample ``i0`` when the recorded input of samples ``i0 .. i1 - 1`` (each held over
    its step, zero from sample ``i1`` on) drives ``plant`` from the recorded state at ``i0`` (exact
    stick/slip simulation)."""
    t = res["time"][i0:i1 + 1] - res["time"][i0]
    u = np.r_[res["ctrl.u"][i0:i1], 0.0]
    keep = np.r_[True, np.diff(u) != 0.0]
    x0 = tuple(float(res[f"plant.{n}"][i0]) for n in ("x1", "v1", "x2", "v2"))
    prof = ks.PiecewiseConstantInput(tuple(float(x) for x in t[keep]), tuple(float(x) for x in u[keep]))
    return ks.simulate(plant, prof, t_end, x0).state(t_end)


@register("kim_singh_successive", OPTIONS)
def successive(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Successive application of the three-pulse move (Sec. 6) with a mis-estimated Coulomb friction.

    Option ``fc_errors`` (list of relative errors of the controller's fc; default the scenario's own).
    For each: the moves the sequencer made, the error and the vibration of mass 2 before each, why it
    stopped. Checks: the first move's error equals the exact Python simulation of the FMU's amplitudes
    (1e-12 m); every later move starts from rest and was designed from the measured state (its recorded
    input, replayed from that state on the controller's own plant model, ends at the target with no
    vibration, 1e-9); the error shrinks; the outcome against ``tol``.
    """
    errs = Options(sc, OPTIONS)["fc_errors"]
    out = AnalysisResult()
    plant = oscillator(sc, "plant")
    fc_true = plant.fc
    if errs is None:
        errs = [parameter(sc, "ctrl.fc") / fc_true - 1.0]
    tol = parameter(sc, "ctrl.tol")
    T = switching_times(sc)
    rows: list[dict[str, Any]] = []
    for e in errs:
        run = simulate(sc, ctx.fmi_version, ctx.engine, {"ctrl.fc": fc_true * (1.0 + e)})
        res = need(run, f"successive application, fc error {e:+g}")
        target = final(res, "ctrl.target")
        mv = _moves(res, plant.k, plant.m2)
        # first move, exactly: the FMU's first-move amplitudes on the exact Python simulator
        A0, A1, A2 = mv[0]["A0"], float(res["ctrl.A1"][0]), float(res["ctrl.A2"][0])
        u = ks.PiecewiseConstantInput((0.0, *T), (A0, A0 - A1, A0 - A1 + A2, 0.0))
        t1 = mv[1]["t_start"] if len(mv) > 1 else sc.stop
        x1_ref = ks.simulate(plant, u, t1).state(t1)[0]
        first_err = target - x1_ref
        final_err = target - final(res, "plant.x1")
        label = f"fc estimate {100 * e:+.0f}%"
        if len(mv) > 1:
            out.checks.append(at_most(f"{label}: error after move 1, co-simulation vs exact Python simulation",
                                      abs(mv[1]["error"] - first_err), 1e-12, "|d error| [m]"))
            at_rest = all(float(res["plant.v1"][int(np.argmax(res["time"] >= m["t_start"]))]) == 0.0 for m in mv[1:])
            out.checks.append(holds(f"{label}: every later move starts with mass 1 at rest", at_rest, "v1 == 0"))
            model = oscillator(sc, "ctrl", {"ctrl.fc": fc_true * (1.0 + e)})
            starts = [int(np.argmax(res["time"] >= m["t_start"])) for m in mv]
            miss = 0.0
            for i0, i1 in zip(starts[1:], [*starts[2:], len(res) - 1], strict=True):
                xm = _replay_move(res, i0, i1, model, float(res["time"][i1] - res["time"][i0]) + 1.0)
                miss = max(miss, abs(xm[0] - target), abs(xm[2] - target), abs(xm[1]), abs(xm[3]))
            out.checks.append(at_most(f"{label}: moves 2.. designed from the measured state (replayed on the "
                                      "controller's model they end at the target, at rest)", miss, 1e-9,
                                      "max |x - target|, |v| [m, m/s]"))
        out.checks.append(holds(f"{label}: successive application reduces the error", abs(final_err) < abs(first_err),
                                "|final error| < |error after move 1|", abs(final_err)))
        status = int(final(res, "ctrl.status"))
        warn = [m for m in run.messages.get("ctrl", []) if "no feasible move" in m]
        # The paper's claim is met only with the adaptation it suggests (adapt_fc, below); without it the moves
        # stall near 1 mm for the reasons in the notes (tests/test_kim_singh_cosim.py keeps a strict xfail).
        out.notes.append(f"{label}, no adaptation: the paper's |error| <= {tol:g} m is NOT reached: final error "
                         f"{abs(final_err):.3g} m")
        adapt = simulate(sc, ctx.fmi_version, ctx.engine, {"ctrl.fc": fc_true * (1.0 + e), "ctrl.adapt_fc": 1.0})
        ares = need(adapt, f"successive application with adapt_fc, fc error {e:+g}")
        a_err = target - final(ares, "plant.x1")
        a_moves = int(final(ares, "ctrl.moves"))
        out.checks.append(holds(f"{label}, with adapt_fc: paper (Sec. 6): successive application removes the error, "
                                f"|error| <= tol = {tol:g} m", abs(a_err) <= tol, "|target - x1| <= tol", abs(a_err)))
        out.checks.append(holds(f"{label}, with adapt_fc: within a few moves", a_moves <= 3, "moves <= 3", a_moves))
        out.notes.append(f"{label}, with adapt_fc (fc re-estimated from each coast's momentum rate): {a_moves} moves, "
                         f"final error {a_err:.3g} m")
        if status != 0:
            out.checks.append(holds(f"{label}: the sequencer stopped with a logged reason (no feasible move from the "
                                    f"measured state for the remaining {abs(final_err):.3g} m)", bool(warn),
                                    "warning logged", abs(final_err)))
        for m in mv:
            rows.append({"fc_error": e, **m})
        rows.append({"fc_error": e, "move": math.nan, "t_start": sc.stop, "error": final_err, "Tf": math.nan,
                     "A0": math.nan, "vibration_at_start": settle(res, target, plant.k, plant.m2,
                                                                  plant.fs).residual_vibration})
        out.plots.append(plots.moves(ctx.out_dir / f"successive_fc{100 * e:+.0f}.png",
                                     f"Successive application, {label}", res, target,
                                     [m["error"] for m in mv] + [final_err], tol))
        before = ", ".join(f"{m['error']:.3g}" for m in mv)
        vib = ", ".join(f"{m['vibration_at_start']:.3g}" for m in mv[1:])
        out.notes.append(f"Successive application, {label}: {len(mv)} moves, errors before each {before} m, "
                         f"final {final_err:.3g} m, status {status}; residual vibration of mass 2 at the start of "
                         f"moves 2.. = {vib or '-'} m (undamped, c = 0; each move is designed from it)"
                         + (f"; stopped: {warn[-1][9:300]}" if warn else ""))
    out.tables += write_rows(rows, ["fc_error", "move", "t_start", "error", "Tf", "A0", "vibration_at_start"],
                             ctx.out_dir / "successive_moves.csv")
    return out
