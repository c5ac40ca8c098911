"""``frictionfmu``: the command line of the project (``frictionfmu <command> --help`` explains each).

Exit codes: 0 success (every check passed); 1 a check or a sweep run failed; 2 the input is invalid (a
scenario file with an error or naming an FMU that is not built, a bad option: the message names the
file, the key and the problem); 3 a simulation or tool failed (an FMU error); 130 a sweep interrupted
with Ctrl-C (its finished rows kept for --resume).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from . import design_text
from .analytic.kim_singh import DesignError
from .charts import all_charts
from .container import export_fmu
from .report import collect, write_report
from .resources import layout
from .runner import Outcome, check_row, run_to_dir, write_outcome
from .scenario import Scenario, ScenarioError, discover, load
from .simulation import resolve_engine
from .ssp import export_ssp
from .ssp_import import load_ssp
from .streaming import NoWorkersError
from .sweep_study import summary_lines, sweep_to_dir
from .validation import built_fmus, validate

EXIT_OK, EXIT_FAIL, EXIT_INVALID, EXIT_ERROR = 0, 1, 2, 3
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT), as a shell reports it
SCENARIOS = layout().scenarios


def _err(msg: str) -> None:
    print(f"error: {msg}", file=sys.stderr)


def out_dir(path: str | Path, option: str = "--out", given: str | Path | None = None) -> Path:
    """``path`` as a folder to write into, created if missing; a usage error (exit code 2, before any work)
    naming the option, its value (``given``, default ``path``) and the reason when it cannot be: the one rule for
    every ``--out`` folder."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        blocker = next((a for a in (p, *p.parents) if a.exists()), None)
        why = (f"{str(blocker)!r} is a file, not a folder" if blocker is not None and not blocker.is_dir()
               else f"cannot be created ({exc.strerror})")
        raise _UsageError(f"{option} {given or path}: {why}") from None
    if not os.access(p, os.W_OK):
        raise _UsageError(f"{option} {given or path}: the folder {str(p)!r} is not writable")
    return p


def out_file(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a file to write (its folder created if missing, :func:`out_dir`); an existing folder there is a
    usage error."""
    p = Path(path)
    if p.is_dir():
        raise _UsageError(f"{option} {path}: is a folder; give the file to write")
    out_dir(p.parent, option, given=path)
    return p


def resolve_scenario(arg: str) -> Path:
    """A scenario file: the path itself, or the file under ``scenarios/`` whose stem or name is ``arg``."""
    p = Path(arg)
    if p.exists() or p.suffix == ".toml":
        return p
    for f in discover(SCENARIOS):
        if f.stem == arg:
            return f
    for f in discover(SCENARIOS):
        try:
            if load(f).name == arg:
                return f
        except ScenarioError:
            continue
    names = sorted(f.stem for f in discover(SCENARIOS))
    raise ScenarioError(arg, "(file)", f"no such file, and no scenario of that name under {SCENARIOS} (a .toml "
                                       f"or .ssp path, or a scenario.name or the name of a file there: "
                                       f"{', '.join(names)})")


def _load(arg: str) -> Scenario:
    if arg.endswith(".ssp"):  # an SSP archive, ours or another tool's (frictionfmu.ssp_import)

        return load_ssp(arg)
    return load(resolve_scenario(arg))


# --------------------------------------------------------------------------------------------------
# run
# --------------------------------------------------------------------------------------------------
def cmd_run(a: argparse.Namespace) -> int:
    sc = _load(a.scenario)
    if a.scenario.endswith(".ssp") and a.fmi not in (None, sc.fmi_version):
        raise ScenarioError(a.scenario, "--fmi", f"{a.fmi}: the archive's FMUs are FMI {sc.fmi_version}")
    oc = run_to_dir(sc, out_dir(a.out), fmi_version=a.fmi, engine=a.engine, scheduler=a.scheduler,
                    quick=a.quick)
    folder = Path(a.out) / sc.name
    print(f"{sc.name} ({sc.file}): FMI {oc.fmi_version}, engine {oc.engine}, "
          f"{'co-simulated' if oc.simulated else 'study only'}, {oc.elapsed_s:.2f} s")
    for c in oc.checks:
        print("  " + check_row(c))
    for n in oc.notes:
        print(f"  note: {n}")
    if oc.error:
        _err(oc.error)
    print(f"  -> {folder}/ ({', '.join(oc.tables + oc.plots + ['checks.json'])})")
    print(f"{oc.status}: {len(oc.checks) - len(oc.failed)} of {len(oc.checks)} checks pass")
    if oc.error_kind == "scenario":
        return EXIT_INVALID
    if oc.error:
        return EXIT_ERROR
    return EXIT_FAIL if oc.failed else EXIT_OK


# --------------------------------------------------------------------------------------------------
# sweep
# --------------------------------------------------------------------------------------------------
def cmd_sweep(a: argparse.Namespace) -> int:
    sc = _load(a.scenario)
    if sc.sweep_spec is None:
        raise ScenarioError(sc.file, "sweep",
                            "the scenario has no [sweep] table (see 'frictionfmu sweep --help')")
    engine, msg = resolve_engine(a.engine)
    if msg:
        print(msg)
    try:
        so, _ = sweep_to_dir(sc, out_dir(a.out), fmi_version=a.fmi, scheduler=a.scheduler, workers=a.workers,
                                progress=not a.no_progress, engine=engine, resume=a.resume,
                                points_per_task=a.points_per_task)
    except KeyboardInterrupt:
        _err(f"interrupted: every finished point is in {Path(a.out) / sc.name}/; "
             f"'frictionfmu sweep {a.scenario} --resume' runs only the missing ones")
        return EXIT_INTERRUPTED
    except NoWorkersError as exc:
        _err(f"{exc} in {Path(a.out) / sc.name}/; 'frictionfmu sweep {a.scenario} --resume' runs only the "
             f"missing ones")
        return EXIT_ERROR
    for line in summary_lines(so):
        print(line)
    print(f"  -> {Path(a.out) / sc.name}/")
    return EXIT_FAIL if so.failed else EXIT_OK


# --------------------------------------------------------------------------------------------------
# design
# --------------------------------------------------------------------------------------------------
def cmd_design(a: argparse.Namespace) -> int:
    if a.k is not None and a.omega is not None:
        raise _UsageError("give one of --k (spring constant, N/m) and --omega (flexible frequency, rad/s)")
    if a.k is None and a.omega is None:
        a.omega = 50.0
    if len(a.T) != 3:
        raise _UsageError(f"--T takes three switching times T1 T2 T3 [s], got {len(a.T)}")
    try:
        if a.T4 is None:
            lines, ok = design_text.three_pulse(a.m1, a.m2, a.k, a.omega, a.fc, a.fs, a.u_max, a.d,
                                                (a.T[0], a.T[1], a.T[2]), feasible_only=a.feasible_only)
        else:
            lines, ok = design_text.stiction(a.m1, a.m2, a.k, a.omega, a.fc, a.fs, a.u_max, a.d,
                                             (a.T[0], a.T[1], a.T[2], a.T4))
    except ImportError as exc:
        _err(f"the pulse designer is not available: {exc}")
        return EXIT_ERROR
    except DesignError as exc:  # valid input, no design: the move is infeasible
        _err(str(exc))
        return EXIT_FAIL
    except ValueError as exc:  # an invalid plant, move or times: the message names it, its value and its range
        _err(str(exc))
        return EXIT_INVALID
    print("\n".join(lines))
    return EXIT_OK if ok else EXIT_FAIL


# --------------------------------------------------------------------------------------------------
# chart, validate, report, export-ssp
# --------------------------------------------------------------------------------------------------
def cmd_chart(a: argparse.Namespace) -> int:
    for p in all_charts(out_dir(a.out) / "charts"):
        print(p)
    return EXIT_OK


def cmd_validate(a: argparse.Namespace) -> int:
    paths = [Path(p) for p in a.fmus] if a.fmus else built_fmus()
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise _UsageError(f"FMU {', '.join(missing)}: no such file")
    if not paths:
        _err(f"no FMU found under {layout().fmus} ({layout().how_to_build()})")
        return EXIT_ERROR
    bad = 0
    for p, problems in validate(paths).items():
        print(f"[{'PASS' if not problems else 'FAIL'}] {p}")
        for pr in problems:
            print(f"    {pr}")
        bad += bool(problems)
    print(f"{len(paths) - bad} of {len(paths)} FMUs valid")
    return EXIT_FAIL if bad else EXIT_OK


def cmd_report(a: argparse.Namespace) -> int:
    if not Path(a.out).is_dir():
        raise _UsageError(f"--out {a.out}: no such folder (the results of 'run', 'sweep', 'chart' or 'demo' go "
                          f"there: the report is made of them)")
    path = write_report(out_dir(a.out))
    entries = collect(Path(a.out))
    print(f"{path}: {len(entries)} scenarios, {sum(e.status == 'PASS' for e in entries)} pass")
    return EXIT_OK


def cmd_export_fmu(a: argparse.Namespace) -> int:
    sc = _load(a.scenario)
    ex = export_fmu(sc, out_file(a.out))
    print(f"{ex.path}: {len(ex.order)} FMUs stepped in the order {' -> '.join(ex.order)}; outputs "
          f"{', '.join(ex.outputs)}")
    print(f"  equal to our master: max relative difference of the plants' outputs {ex.max_rel_diff:.3g}")
    return EXIT_OK


def cmd_export_ssp(a: argparse.Namespace) -> int:
    sc = _load(a.scenario)
    out = Path(a.out)
    path = out_file(out if out.suffix == ".ssp" else out_dir(out) / sc.name / f"{sc.name}.ssp")
    ex = export_ssp(sc, path, fmi_version=a.fmi, bindings=a.bindings, system_connectors=a.system_connectors)
    print(f"{ex.path}: components {', '.join(f'{i} ({s})' for i, s in ex.components.items())}")
    for inst, ps in ex.parameters.items():
        print(f"  {inst}: {', '.join(f'{k} = {v}' for k, v in ps.items()) or 'no parameters'}")
    if a.system_connectors:
        print(f"  system outputs: {', '.join(ex.outputs) or '-'}; system inputs: {', '.join(ex.inputs) or '-'}")
    for n in ex.notes:
        print(f"  note: {n}")
    for w in ex.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return EXIT_OK


# --------------------------------------------------------------------------------------------------
# demo
# --------------------------------------------------------------------------------------------------
def cmd_demo(a: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    out = out_dir(a.out)
    a.engine, msg = resolve_engine(a.engine)
    if msg:
        print(msg)
    print(f"engine: {a.engine}")
    files = discover(Path(a.scenarios))
    if not files:
        _err(f"no scenario files under {a.scenarios}")
        return EXIT_INVALID
    rows: list[tuple[str, str, str, float]] = []
    seen: dict[str, Path] = {}
    for f in files:
        t1 = time.perf_counter()
        try:
            sc = load(f)
        except ScenarioError as exc:
            name = f.stem
            (out / name).mkdir(parents=True, exist_ok=True)
            oc = Outcome(scenario=name, file=str(f), status="ERROR", error=str(exc), error_kind="scenario")
            write_outcome(oc, out / name / "checks.json")
            rows.append((name, "ERROR", str(exc), 0.0))
            print(f"[ERROR] {name}: {exc}")
            continue
        if sc.name in seen:
            msg = f"{f}: scenario.name: {sc.name!r} is already the name of {seen[sc.name]}"
            rows.append((f.stem, "ERROR", msg, 0.0))
            print(f"[ERROR] {f.stem}: {msg}")
            continue
        seen[sc.name] = f
        oc = run_to_dir(sc, out, fmi_version=a.fmi, engine=a.engine, quick=a.quick, say=lambda m: None)
        status, detail = oc.status, f"{len(oc.checks) - len(oc.failed)}/{len(oc.checks)} checks"
        if oc.error:
            detail += f"; {oc.error.splitlines()[0][:160]}"
        if sc.sweep_spec is not None and not a.no_sweeps:
            try:
                so, _ = sweep_to_dir(sc, out, fmi_version=a.fmi, workers=a.workers, progress=False,
                                     engine=oc.engine)
                detail += f"; sweep {so.points - so.failed}/{so.points} runs"
                if so.failed and status == "PASS":
                    status = "FAIL"
            except Exception as exc:
                status, detail = "ERROR", detail + f"; sweep: {type(exc).__name__}: {exc}"
        rows.append((sc.name, status, detail, time.perf_counter() - t1))
        print(f"[{status}] {sc.name}: {detail} ({rows[-1][3]:.1f} s)", flush=True)
    all_charts(out / "charts")
    path = write_report(out)
    n_ok = sum(r[1] == "PASS" for r in rows)
    print(f"\nsummary: {n_ok} of {len(rows)} scenarios pass, {time.perf_counter() - t0:.1f} s; "
          f"report: {path}")
    for name, status, _, _ in rows:
        if status != "PASS":
            print(f"  {status}: {name}")
    return EXIT_OK if n_ok == len(rows) else EXIT_FAIL


# --------------------------------------------------------------------------------------------------
# parser
# --------------------------------------------------------------------------------------------------
class _UsageError(Exception):
    """A usage error found after parsing (exit code 2, no traceback)."""


class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


def _sub(subs: argparse._SubParsersAction, name: str, help_: str, description: str, example: str, *,
         fn: Callable[[argparse.Namespace], int]) -> argparse.ArgumentParser:
    """A subcommand ``name`` run by ``fn``, with its help, description and one example."""
    p = subs.add_parser(name, help=help_, description=description, epilog=f"example:\n  {example}",
                        formatter_class=_Formatter)
    p.set_defaults(parser=p, fn=fn)
    return p


def _at_least(low: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``low`` (argparse then names the option, the value and the range)."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if n < low:
            raise argparse.ArgumentTypeError(f"{n} is out of range: must be >= {low}")
        return n

    return parse


def _out_option(p: argparse.ArgumentParser, help_: str = "results root (default: results)") -> None:
    """``--out``: where results go, ``results/`` unless given (one default for every command)."""
    p.add_argument("--out", default="results", help=help_)


def _fmi_option(p: argparse.ArgumentParser, help_: str = "FMI version (default: the scenario's)") -> None:
    """``--fmi 2|3``; ``None`` (each scenario's own ``fmi_version``) unless given."""
    p.add_argument("--fmi", type=int, choices=(2, 3), default=None, help=help_)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="frictionfmu", formatter_class=_Formatter, description=__doc__)
    subs = ap.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = _sub(subs, "run", "co-simulate one scenario, check it, write CSV, plots and checks.json",
             "Co-simulate SCENARIO (a .toml file, the name of one under scenarios/, or an SSP archive\n"
             "FILE.ssp, ours or another tool's) with the Master,\n"
             "write results/<name>/results.csv and one PNG per FMU instance, evaluate the [[checks]],\n"
             "run the scenario's [analysis] study if it has one, and write results/<name>/checks.json.\n"
             "Each check is printed with what was expected, what was got, the tolerance and PASS/FAIL.\n"
             "Exit code 1 when a check fails (CI gates on it), 2 for an invalid scenario, 3 for a\n"
             "failed run.",
             "frictionfmu run scenarios/budai_kovacs_2017/point_A.toml --fmi 3 --out results", fn=cmd_run)
    p.add_argument("scenario", metavar="SCENARIO")
    _fmi_option(p)
    p.add_argument("--engine", choices=("fmpy", "native"), default="fmpy",
                   help="fmpy: the Python master; native: the C stepping loop (frictionfmu.native), "
                        "falling back to fmpy with a message when it is not built")
    _out_option(p)
    p.add_argument("--scheduler", default=None, help="Dask scheduler address for studies that sweep")
    p.add_argument("--quick", action="store_true", help="smaller grids in [analysis] studies")

    p = _sub(subs, "sweep", "run the scenario's [sweep] parameter grid or Monte Carlo sample on Dask",
             "Run every point of SCENARIO's [sweep] table (schema: frictionfmu.scenario; mode = \"grid\" or\n"
             "\"monte_carlo\", [sweep.parameters.\"inst.var\"] tables, metrics = [\"final(plant.x)\", ...])\n"
             "on a Dask cluster: an in-process LocalCluster with one worker per core, or --scheduler ADDR.\n"
             "Tasks carry the scenario and the FMU files' bytes (workers need only the installed package).\n"
             "Rows stream to disk as points finish: results/<name>/sweep.csv (+ sweep.parquet, sweep_map.png)\n"
             "up to 10000 points, else a Parquet folder results/<name>/sweep.parquet/; and sweep.json.\n"
             "A failed run keeps its row with its error; exit code 1 then. Ctrl-C keeps every finished row\n"
             "(exit code 130); --resume then runs only the missing points.",
             "frictionfmu sweep scenarios/budai_kovacs_2017/kp_tau_sweep.toml --workers 2", fn=cmd_sweep)
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="existing Dask scheduler, tcp://host:8786")
    p.add_argument("--workers", type=_at_least(0), default=None,
                   help="local cluster size (default: the machine's cores; 0: serial, no Dask)")
    _fmi_option(p)
    _out_option(p)
    p.add_argument("--engine", choices=("fmpy", "native"), default="fmpy", help="as for 'run'")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--resume", action="store_true",
                   help="keep the rows of an interrupted run in --out and run only the missing points")
    p.add_argument("--points-per-task", type=_at_least(1), default=None, metavar="N",
                   help="points per Dask task (default: about 50 tasks per worker, at most 2000 points)")

    p = _sub(subs, "design", "print a Kim & Singh (2005) pulse design and its feasibility checks",
             "Design the pulse profile that moves the floating oscillator (m1 with friction, spring k, m2)\n"
             "by d without residual vibration: three switching times give the three-pulse design\n"
             "(Sec. 3-5: amplitudes A0..A3, coast time Tc, final time Tf); --T4 adds the fourth switching\n"
             "time of the stiction-aware profile (Sec. 7). Prints every feasibility check (A0 > fs,\n"
             "|u| <= u_max, v1 > 0, mass ratio, Eq. 26 regularity); exit code 1 if one fails.",
             "frictionfmu design --m1 80 --m2 100 --omega 50 --fc 111 --fs 137 --u-max 1000 --d 0.1 "
             "--T 0.1 0.2 0.3", fn=cmd_design)
    p.add_argument("--m1", type=float, default=80.0, help="mass 1 [kg] (default 80, Table 1)")
    p.add_argument("--m2", type=float, default=100.0, help="mass 2 [kg] (default 100)")
    p.add_argument("--k", type=float, default=None, help="spring constant [N/m]")
    p.add_argument("--omega", type=float, default=None,
                   help="flexible-mode frequency [rad/s] instead of --k (default 50 when neither is given)")
    p.add_argument("--fc", type=float, default=111.0, help="Coulomb friction [N] (default 111)")
    p.add_argument("--fs", type=float, default=137.0, help="static friction [N] (default 137)")
    p.add_argument("--u-max", dest="u_max", type=float, default=1000.0, help="peak input [N] (default 1000)")
    p.add_argument("--d", type=float, required=True, help="displacement [m]")
    p.add_argument("--T", type=float, nargs="+", required=True, metavar="T",
                   help="switching times T1 T2 T3 [s]")
    p.add_argument("--T4", type=float, default=None, help="fourth switching time [s]: stiction-aware profile")
    p.add_argument("--feasible-only", action="store_true", help="least-Tc design among the feasible ones")

    p = _sub(subs, "chart", "draw the analytic stability charts of the sampled P controller",
             "Draw Budai & Kovacs (2017) Figs. 1, 3 and 4 from the analytic module (no co-simulation)\n"
             "into <out>/charts/budai_kovacs_fig{1,3,4}.png; 'report' shows them.",
             "frictionfmu chart --out results", fn=cmd_chart)
    _out_option(p)

    p = _sub(subs, "validate", "run fmpy's validation on every built FMU",
             "Run fmpy.validation.validate_fmu on every built FMU, FMI 2 and 3 (a checkout's build/fmus or\n"
             "the installed package's; or the FMU files given), print each problem, exit code 1 if any FMU has one.",
             "frictionfmu validate", fn=cmd_validate)
    p.add_argument("fmus", nargs="*", metavar="FMU", help="FMU files (default: every built one)")

    p = _sub(subs, "report", "write results/index.html from what run, sweep and chart left",
             "Write <out>/index.html: an overview table, then per paper and scenario the check table\n"
             "(analytic expectation against co-simulated value, PASS/FAIL), the plots and the sweep\n"
             "maps, and the analytic charts. Relative links, no external assets: open it offline.",
             "frictionfmu report --out results", fn=cmd_report)
    _out_option(p)

    p = _sub(subs, "export-ssp", "write an SSP 1.0 archive of a scenario (SSD, SSV, FMUs)",
             "Write SCENARIO as an SSP 1.0 archive that SSP engines load as it is: SystemStructure.ssd\n"
             "(components, their connectors, connections between them, the step in the OSP annotation\n"
             "libcosim reads), resources/<instance>.ssv (each instance's parameters, bound in its\n"
             "Component) and one copy of each FMU under resources/. A connection into a direct-\n"
             "feedthrough input is reported: Jacobi engines give it the value one step late.\n"
             "'frictionfmu run FILE.ssp' runs an archive through our master. Default output:\n"
             "<out>/<name>/<name>.ssp; give --out file.ssp to choose the file.",
             "frictionfmu export-ssp scenarios/budai_kovacs_2017/point_A.toml --out point_A.ssp", fn=cmd_export_ssp)
    p.add_argument("scenario", metavar="SCENARIO")
    _fmi_option(p, "FMI version of the FMUs")
    p.add_argument("--bindings", choices=("component", "system"), default="component",
                   help="component: a ParameterBinding in each Component (libcosim reads these); system: the "
                        "same .ssv files bound at the System with prefix '<instance>.'")
    p.add_argument("--system-connectors", action="store_true",
                   help="also System connectors for recorded outputs and signal-driven inputs (connections "
                        "with one open end: fmpy accepts them, libcosim refuses the SSD)")
    _out_option(p, "results root or .ssp file (default: results)")

    p = _sub(subs, "export-fmu", "write a scenario's closed loop as one FMI 2.0 FMU (a container of its FMUs)",
             "Write SCENARIO's FMUs, parameters and connections as ONE co-simulation FMU (fmu-manipulation-\n"
             "toolbox's FMU Container, sequential mode) that steps them in an order reproducing our\n"
             "Gauss-Seidel master, so that an importer coupling FMUs by Jacobi (libcosim, fmpy's SSP runner)\n"
             "runs the loop exactly. The container is simulated once and compared with our master; the\n"
             "export fails if no order reproduces it. Outputs: the scenario's recorded outputs.",
             "frictionfmu export-fmu scenarios/budai_kovacs_2017/point_A.toml --out loop.fmu", fn=cmd_export_fmu)
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("--out", required=True, help="the .fmu file to write")

    p = _sub(subs, "demo", "run every scenario under scenarios/, their sweeps, the charts, then report",
             "Run every scenario file under scenarios/ (as 'run' does, and its [sweep] if it has one), draw\n"
             "the analytic charts, write the report and print a summary. This is what 'make demo' does.\n"
             "Exit code 1 unless every scenario passes.",
             "frictionfmu demo --out results", fn=cmd_demo)
    _out_option(p)
    p.add_argument("--scenarios", default=str(SCENARIOS), help="where the scenario files are")
    _fmi_option(p, "FMI version (default: each scenario's)")
    p.add_argument("--engine", choices=("fmpy", "native"), default="native",
                   help="as for 'run'; default native (the C loop, which agrees with the fmpy master row for "
                        "row), falling back to fmpy with a message when it cannot be built")
    p.add_argument("--workers", type=_at_least(0), default=None,
                   help="Dask workers for sweeps (default: cores; 0: serial, no Dask)")
    p.add_argument("--quick", action="store_true", help="smaller grids in [analysis] studies")
    p.add_argument("--no-sweeps", action="store_true", help="skip the [sweep] tables")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``frictionfmu`` console script; returns the exit code."""
    parser = build_parser()
    a = parser.parse_args(argv)
    try:
        return int(a.fn(a))
    except ScenarioError as exc:
        _err(str(exc))
        return EXIT_INVALID
    except _UsageError as exc:
        getattr(a, "parser", parser).print_usage(sys.stderr)
        _err(str(exc))
        return EXIT_INVALID
    except KeyboardInterrupt:
        _err("interrupted")
        return 130
    except Exception as exc:  # a failed tool: one line, no traceback
        _err(f"{type(exc).__name__}: {exc}")
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
