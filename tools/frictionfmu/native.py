"""The master's loop in C: same FMUs, same FMI calls, same results, ~100x less overhead per step.

:class:`NativeMaster` is a :class:`~frictionfmu.master.Master` whose initialisation and fixed-step loop
run in C (``native_loop.c``). fmpy loads and instantiates the FMUs (through
:class:`~frictionfmu.fmu.Slave`, so the loggers and the errors are the usual ones) and the Python master
checks the scenario and orders the FMUs; then C calls the FMUs' own exported FMI functions --
``fmi2DoStep``/``fmi2GetReal``/``fmi2SetReal`` (and the Integer and Boolean ones), ``fmi2Reset``,
``fmi2SetupExperiment``, ``fmi2Enter/ExitInitializationMode``, or their FMI 3.0 counterparts -- through
function pointers taken from the libraries fmpy loaded, on the instances fmpy created. The call sequence
is that of :meth:`Master.run` (start values, initialisation links, then per communication point: one
variable per get/set, links in dependency order with feedback links last, record, every doStep), so the
results agree with the fmpy master to the last bit.

Any FMI 2.0 or 3.0 co-simulation FMU works (Real/Float64, Integer/Int32 and Boolean variables, as the
master). Signals (piecewise-constant time tables) are evaluated in C with the rule of
:meth:`frictionfmu.scenario.Signal.value`. A failing FMI call (status above Warning) stops and raises
the same :class:`~frictionfmu.fmu.FmuError` as the fmpy master, with what the FMU logged; a value the
master would refuse (non-finite Real, non-integral Integer) raises the same ``ValueError``.

The C source is compiled at first use with the system C compiler (``$CC`` or ``cc``) into
``build/native/<hash>/`` (or ``$FRICTIONFMU_NATIVE_CACHE``), keyed by a hash of the source and the
compiler command, and loaded with cffi (ABI mode: no Python headers needed).

Reuse for sweeps: a :class:`NativeMaster` keeps its FMU instances; :meth:`NativeMaster.run` called again
resets them (``fmi2Reset``/``fmi3Reset``) first, and :meth:`NativeMaster.rerun` does so with new
parameter overrides (and optionally a new step and stop time), without extracting or instantiating
anything again (about 10 us of FMI work per run besides the steps).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cffi
import numpy as np

from .fmu import REPO, FmuError, Slave, VarRef
from .master import Master
from .scenario import Scenario, ScenarioError

__all__ = ["NativeBuildError", "NativeMaster", "native_library", "run_scenario", "step_only"]

_HERE = Path(__file__).resolve().parent
_HEADER = _HERE / "native_loop.h"
_SOURCE = _HERE / "native_loop.c"
_CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra", "-Wpedantic",
           "-Werror"]
_TYPE_CODE = {"Real": 0, "Integer": 1, "Boolean": 2}
_FMX_NOT_FINITE, _FMX_NOT_INTEGER, _FMX_BAD_PLAN = 2, 3, 4
_AT_LINK_GET, _AT_LINK_SET, _AT_RECORD, _AT_DO_STEP = 1, 2, 3, 4
_AT_RESET, _AT_START, _AT_SETUP, _AT_ENTER_INIT, _AT_INIT_LINK, _AT_EXIT_INIT = 5, 6, 7, 8, 9, 10
_SLAVE_CALLS = {_AT_RESET: "reset", _AT_SETUP: "setupExperiment", _AT_ENTER_INIT: "enterInitializationMode",
                _AT_EXIT_INIT: "exitInitializationMode"}


class NativeBuildError(RuntimeError):
    """The C loop could not be compiled (no C compiler, or it rejected the source)."""


@dataclass(frozen=True)
class _Native:
    ffi: cffi.FFI
    lib: Any
    path: Path


def _cache_dir() -> Path:
    env = os.environ.get("FRICTIONFMU_NATIVE_CACHE")
    if env:
        return Path(env)
    if (REPO / "Makefile").exists() and os.access(REPO, os.W_OK):
        return REPO / "build" / "native"
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "frictionfmu" / "native"


def _compiler() -> list[str]:
    cc = os.environ.get("CC")
    if cc:
        return shlex.split(cc)
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    raise NativeBuildError("no C compiler found (set CC, or install cc/gcc/clang) to build the native loop")


@functools.lru_cache(maxsize=1)
def native_library() -> _Native:
    """Compile (once, cached by hash) and load the C loop; returns the cffi ``ffi`` and ``lib``."""
    header = _HEADER.read_text()
    source = _SOURCE.read_text()
    cmd = [*_compiler(), *_CFLAGS]
    key = hashlib.sha256("\0".join([header, source, *cmd, platform.machine(), sys.platform]).encode())
    out_dir = _cache_dir() / key.hexdigest()[:16]
    lib_path = out_dir / "native_loop.so"
    if not lib_path.exists():
        out_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=out_dir)  # several processes may build at once
        os.close(fd)
        try:
            res = subprocess.run([*cmd, f"-I{_HERE}", str(_SOURCE), "-o", tmp, "-lm"], capture_output=True,
                                 text=True, check=False)
            if res.returncode != 0:
                raise NativeBuildError(f"compiling {_SOURCE} failed ({shlex.join(cmd)}):\n{res.stderr}")
            os.replace(tmp, lib_path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    ffi = cffi.FFI()
    ffi.cdef("\n".join(line for line in header.splitlines() if not line.lstrip().startswith("#")))
    return _Native(ffi, ffi.dlopen(str(lib_path)), lib_path)


# --- FMI entry points of a loaded FMU -------------------------------------------------------------------

_ENTRIES = {
    2: {"reset": ("fmi2Reset", "fmx_instance_fn"), "exit_init": ("fmi2ExitInitializationMode", "fmx_instance_fn"),
        "setup2": ("fmi2SetupExperiment", "fmx2_setup_fn"),
        "enter_init2": ("fmi2EnterInitializationMode", "fmx_instance_fn"),
        "do_step2": ("fmi2DoStep", "fmx2_do_step_fn"), "get_real2": ("fmi2GetReal", "fmx2_get_real_fn"),
        "set_real2": ("fmi2SetReal", "fmx2_set_real_fn"), "get_int2": ("fmi2GetInteger", "fmx2_get_int_fn"),
        "set_int2": ("fmi2SetInteger", "fmx2_set_int_fn"), "get_bool2": ("fmi2GetBoolean", "fmx2_get_int_fn"),
        "set_bool2": ("fmi2SetBoolean", "fmx2_set_int_fn")},
    3: {"reset": ("fmi3Reset", "fmx_instance_fn"), "exit_init": ("fmi3ExitInitializationMode", "fmx_instance_fn"),
        "enter_init3": ("fmi3EnterInitializationMode", "fmx3_enter_init_fn"),
        "do_step3": ("fmi3DoStep", "fmx3_do_step_fn"), "get_f64": ("fmi3GetFloat64", "fmx3_get_f64_fn"),
        "set_f64": ("fmi3SetFloat64", "fmx3_set_f64_fn"), "get_i32": ("fmi3GetInt32", "fmx3_get_i32_fn"),
        "set_i32": ("fmi3SetInt32", "fmx3_set_i32_fn"), "get_bool3": ("fmi3GetBoolean", "fmx3_get_bool_fn"),
        "set_bool3": ("fmi3SetBoolean", "fmx3_set_bool_fn")},
}


def _fill_slave(nat: _Native, dst: Any, s: Slave) -> None:
    """Fill an ``fmx_slave`` with the instance pointer and entry points of a Slave's loaded library."""
    ffi = nat.ffi
    dst.fmi_version = s.fmi_version
    comp = s.raw.component
    if not comp:
        raise FmuError(f"{s.name} ({s.md.modelName}): the FMU is not instantiated")
    dst.component = ffi.cast("void *", int(comp))
    dll = s.raw.dll
    for field, (name, ctype) in _ENTRIES[s.fmi_version].items():
        try:
            addr = ctypes.cast(getattr(dll, name), ctypes.c_void_p).value
        except AttributeError:  # optional for our loop unless the plan uses it (checked in C)
            addr = None
        setattr(dst, field, ffi.cast(ctype, addr or 0))


def step_only(slave: Slave, t0: float, h: float, n_steps: int) -> None:
    """``n_steps`` doSteps of one initialised slave from ``t0`` with step ``h`` [s], nothing else, in C.

    For benchmarks of an FMU's own doStep cost; raises :class:`FmuError` as :meth:`Slave.do_step` would.
    """
    nat = native_library()
    cs = nat.ffi.new("fmx_slave *")
    _fill_slave(nat, cs, slave)
    err = nat.ffi.new("fmx_error *")
    n_log = len(slave.log)
    if nat.lib.fmx_step_only(cs, t0, h, n_steps, err) != 0:
        raise _slave_error(slave, n_log, f"doStep(t = {err.t:.9g}, h = {err.value:.3g})")
    slave.time = t0 + n_steps * h


def _slave_error(s: Slave, n_log: int, what: str) -> FmuError:
    """The error :meth:`Slave._call` raises, with the ERROR/FATAL messages logged since ``n_log``."""
    new = [m for st, _, m in s.log[n_log:] if st in ("ERROR", "FATAL")]
    reason = "; ".join(new) if new else s.last_errors()
    return FmuError(f"{s.name} ({s.md.modelName}, FMI {s.fmi_version}): {what} failed: {reason}")


class NativeMaster(Master):
    """A :class:`Master` whose stepping loop runs in C; reusable across runs.

    Parameters
    ----------
    scenario, fmi_version, parameters, slaves : as for :class:`Master`

    Notes
    -----
    Scenario checks and the dependency order are the fmpy master's; the initialisation and the loop over
    the communication points run in C, making the same FMI calls in the same order. ``run()`` may be
    called repeatedly: from the second call on, the FMUs are reset (FMI reset) before they are set up
    again. Instances handed in through ``slaves`` are reset before the first run.
    """

    def __init__(self, scenario: Scenario, fmi_version: int | None = None,
                 parameters: dict[str, float] | None = None, slaves: dict[str, Slave] | None = None) -> None:
        super().__init__(scenario, fmi_version=fmi_version, parameters=parameters, slaves=slaves)
        self._nat = native_library()
        self._used = bool(slaves)  # instances handed in may have run already: reset them before the first run
        self._checked: set[str] = set(self.extra)  # override names known to exist
        self._scenario_starts = [v for spec in scenario.fmus.values() for v in spec.parameters.values()]
        self._start_layouts: dict[tuple[str, ...], tuple[list[tuple[str, str]], Any, Any, Any, list[int]]] = {}
        self._slave_list = list(self.slaves.values())
        self._build_plan()

    # --- the plan: what the C loop gets and sets, fixed for a scenario and its slaves ----------------------
    def _build_plan(self) -> None:
        ffi = self._nat.ffi
        sc = self.sc
        insts = list(self.slaves)
        index = {inst: i for i, inst in enumerate(insts)}
        self._c_slaves = ffi.new("fmx_slave[]", len(insts))
        for i, inst in enumerate(insts):
            _fill_slave(self._nat, self._c_slaves[i], self.slaves[inst])

        def var(ref: str) -> tuple[int, VarRef]:
            inst, name = ref.split(".")
            return index[inst], self.slaves[inst].vars[name]

        def fill_link(cl: Any, lk: tuple[str | None, int, str]) -> None:
            src, sig, dst = lk
            cl.signal = sig
            if src is not None:
                si, sv = var(src)
                cl.src.slave, cl.src.vr, cl.src.type = si, sv.vr, _TYPE_CODE[sv.type]
            di, dv = var(dst)
            cl.dst.slave, cl.dst.vr, cl.dst.type = di, dv.vr, _TYPE_CODE[dv.type]

        # links per destination: connections in scenario order, then signals (as Master.run builds them)
        per_dst: dict[str, list[tuple[str | None, int, str]]] = {i: [] for i in self.slaves}
        for c in sc.connections:
            per_dst[c.dst.split(".")[0]].append((c.src, -1, c.dst))
        for k, sg in enumerate(sc.signals):
            per_dst[sg.dst.split(".")[0]].append((None, k, sg.dst))
        pos = {inst: i for i, inst in enumerate(self.order)}  # feedback links last, as Master._split_links

        def late(dst: str, lk: tuple[str | None, int, str]) -> bool:
            return lk[0] is not None and pos[lk[0].split(".")[0]] >= pos[dst]

        flat = [lk for inst in self.order for lk in per_dst[inst] if not late(inst, lk)]
        flat += [lk for inst in self.order for lk in per_dst[inst] if late(inst, lk)]
        self._link_refs = flat
        self._c_links = ffi.new("fmx_link[]", max(1, len(flat)))
        for i, lk in enumerate(flat):
            fill_link(self._c_links[i], lk)
        # initialisation: each FMU's links in their own order, FMU after FMU (as Master.run)
        self._init_link_refs = [lk for inst in self.order for lk in per_dst[inst]]
        self._c_init_links = ffi.new("fmx_link[]", max(1, len(self._init_link_refs)))
        for i, lk in enumerate(self._init_link_refs):
            fill_link(self._c_init_links[i], lk)
        first = [0]
        for inst in self.order:
            first.append(first[-1] + len(per_dst[inst]))
        self._c_link_first = ffi.new("int[]", first)
        self._sig_arrays = [(np.asarray(sg.times, dtype=np.float64), np.asarray(sg.values, dtype=np.float64))
                            for sg in sc.signals]
        self._c_signals = ffi.new("fmx_signal[]", max(1, len(self._sig_arrays)))
        self._sig_buffers = []
        for i, (tt, vv) in enumerate(self._sig_arrays):
            bt, bv = ffi.from_buffer("double[]", tt), ffi.from_buffer("double[]", vv)
            self._sig_buffers += [bt, bv]
            self._c_signals[i].n, self._c_signals[i].times, self._c_signals[i].values = len(tt), bt, bv
        self._names = self.record_names()
        self._c_record = ffi.new("fmx_var[]", max(1, len(self._names)))
        for i, ref in enumerate(self._names):
            si, sv = var(ref)
            cr = self._c_record[i]
            cr.slave, cr.vr, cr.type = si, sv.vr, _TYPE_CODE[sv.type]
        self._c_order = ffi.new("int[]", [index[i] for i in self.order])
        p = ffi.new("fmx_plan *")
        p.n_slaves, p.slaves = len(insts), self._c_slaves
        p.n_links, p.links = len(flat), self._c_links
        p.n_signals, p.signals = len(self._sig_arrays), self._c_signals
        p.n_record, p.record = len(self._names), self._c_record
        p.n_step, p.step_order = len(self.order), self._c_order
        self._plan = p
        self._insts = insts
        self._index = index
        ip = ffi.new("fmx_init_plan *")
        ip.n_order, ip.order = len(self.order), self._c_order
        ip.link_first, ip.links = self._c_link_first, self._c_init_links
        self._init_plan = ip
        self._dtype = np.dtype([("time", "f8"), *[(n, "f8") for n in self._names]])
        self._n_cols = 1 + len(self._names)
        self._err = ffi.new("fmx_error *")

    # --- life cycle ----------------------------------------------------------------------------------------
    def reset(self, parameters: dict[str, float] | None = None) -> None:
        """FMI-reset every FMU (back to the instantiated state); optionally replace the parameter overrides.

        Parameters
        ----------
        parameters : the new ``{"instance.name": value}`` overrides (applied after the scenario's), or
            None to keep the current ones
        """
        if parameters is not None:
            self._set_overrides(parameters)
        for inst in self.order:
            self.slaves[inst].reset()
        self._used = False

    def rerun(self, parameters: dict[str, float], stop: float | None = None, *, step: float | None = None,
              every: int = 1) -> np.ndarray:
        """Run again with new parameter overrides (the sweep form of :meth:`run`; resets the FMUs first).

        Parameters
        ----------
        parameters : ``{"instance.name": value}`` overrides, applied after the scenario's start values;
            variables not named here get the scenario's (or the FMU's) start values again
        stop, step, every : as for :meth:`run`
        """
        self._set_overrides(parameters)
        return self.run(stop, step=step, every=every)

    def _set_overrides(self, parameters: dict[str, float]) -> None:
        for ref in parameters:
            if ref not in self._checked:
                self._split(ref, f"(override {ref})")
                self._checked.add(ref)
        self.extra = dict(parameters)

    def run(self, stop: float | None = None, *, step: float | None = None, every: int = 1) -> np.ndarray:
        """Initialise, step to ``stop`` in C and return the recorded results.

        Parameters
        ----------
        stop : end time [s] (default: the scenario's)
        step : communication step [s] (default: the scenario's)
        every : record every ``every``-th communication point (and always the last one); 1 = all

        Returns
        -------
        numpy structured array, as :meth:`Master.run`: a ``time`` field [s] and one float64 field per
        recorded variable, one row per recorded communication point.
        """
        sc = self.sc
        t0 = sc.start
        h = sc.step if step is None else float(step)
        t_end = sc.stop if stop is None else stop
        if not h > 0:
            raise ScenarioError(sc.file, "scenario.step", f"step {h} must be > 0")
        if int(every) != every or every < 1:
            raise ValueError(f"every = {every!r}: must be an integer >= 1")
        n_steps = round((t_end - t0) / h)
        if abs(t0 + n_steps * h - t_end) > 1e-9 * max(1.0, abs(t_end)):
            raise ScenarioError(sc.file, "scenario.step",
                                f"step {h} does not divide stop - start = {t_end - t0}")
        every = int(every)
        rows = n_steps // every + 1 + (1 if n_steps % every else 0)  # fmx_rows
        buf = np.zeros((rows, self._n_cols), dtype=np.float64)
        p = self._plan
        p.t0, p.h, p.n_steps, p.every = t0, h, n_steps, every
        self._initialise(t0, t_end)
        n_log = self._log_lengths()
        if self._nat.lib.fmx_run(p, self._nat.ffi.from_buffer("double[]", buf), rows, self._err) < 0:
            raise self._error(self._err, n_log)
        for s in self._slave_list:
            s.time = t_end
        return buf.view(self._dtype).reshape(rows)

    def _initialise(self, t0: float, t_end: float) -> None:
        """Reset if used, set parameters, enter initialization, propagate the start outputs, exit: in C.

        The calls are those of Master.run (and of :meth:`Slave.setup` / :meth:`Slave.exit_init`), in the same
        order: per FMU in dependency order its start values (the scenario's, then the overrides) and
        setupExperiment + enterInitializationMode; then per FMU its links (a source not readable yet is
        skipped) and exitInitializationMode.
        """
        ip = self._init_plan
        layout = self._start_layouts.get(tuple(self.extra))
        if layout is None:  # the start values' order for this set of override names, built once
            layout = self._start_layout()
            self._start_layouts[tuple(self.extra)] = layout
        starts, c_starts, c_values, c_first, where = layout
        values = [*self._scenario_starts, *self.extra.values()]
        c_values[0:len(where)] = [float(values[k]) for k in where]
        ip.starts, ip.start_values, ip.start_first = c_starts, c_values, c_first
        self._start_values = (starts, where, values)  # for error messages
        ip.do_reset = 1 if self._used else 0
        ip.has_stop, ip.t_stop = 1, t_end
        self._used = True
        n_log = self._log_lengths()
        if self._nat.lib.fmx_initialise(self._plan, ip, self._err) != 0:
            raise self._error(self._err, n_log)
        for s in self._slave_list:
            s.time = t0

    def _log_lengths(self) -> dict[str, int]:
        return {inst: len(s.log) for inst, s in self.slaves.items()}

    def _start_layout(self) -> tuple[list[tuple[str, str]], Any, Any, Any, list[int]]:
        """Start values in call order (per FMU in order: the scenario's, then new override names), as cffi
        arrays, and for each the index of its value in ``[*scenario values, *override values]``."""
        ffi = self._nat.ffi
        keys: dict[str, dict[str, int]] = {}
        k = 0
        for inst, spec in self.sc.fmus.items():
            keys[inst] = {}
            for name in spec.parameters:
                keys[inst][name] = k
                k += 1
        for ref in self.extra:
            inst, name = ref.split(".")
            keys[inst][name] = k  # an override keeps the scenario's place, else comes last (dict order)
            k += 1
        starts = [(inst, name) for inst in self.order for name in keys[inst]]
        where = [keys[inst][name] for inst, name in starts]
        c_starts = ffi.new("fmx_var[]", max(1, len(starts)))
        for i, (inst, name) in enumerate(starts):
            v = self.slaves[inst].vars[name]
            cv = c_starts[i]
            cv.slave, cv.vr, cv.type = self._index[inst], v.vr, _TYPE_CODE[v.type]
        first = [0]
        for inst in self.order:
            first.append(first[-1] + len(keys[inst]))
        return starts, c_starts, ffi.new("double[]", max(1, len(starts))), ffi.new("int[]", first), where

    def _error(self, err: Any, n_log: dict[str, int]) -> Exception:
        """The exception the fmpy master raises for the same failure."""
        where, idx = int(err.where), int(err.index)
        value: Any = float(err.value)
        if err.kind == _FMX_BAD_PLAN:
            missing = ""
            if where == _AT_DO_STEP and 0 <= idx < len(self._insts):
                missing = f" (doStep of {self._insts[idx]})"
            return RuntimeError(f"native loop: inconsistent plan or a missing FMI entry point{missing}")
        if where in (_AT_LINK_GET, _AT_LINK_SET):
            src, _, dst = self._link_refs[idx]
            ref = src if where == _AT_LINK_GET else dst
            assert ref is not None
            inst, name = ref.split(".")
            what = f"get {name}" if where == _AT_LINK_GET else f"set {name} = {value}"
        elif where == _AT_RECORD:
            inst, name = self._names[idx].split(".")
            what = f"get {name}"
        elif where == _AT_START:
            starts, order, values = self._start_values
            (inst, name), val = starts[idx], values[order[idx]]
            what = f"set {name} = {val}"
            if err.kind in (_FMX_NOT_FINITE, _FMX_NOT_INTEGER):
                value = val  # as the caller wrote it
        elif where == _AT_INIT_LINK:
            inst, name = self._init_link_refs[idx][2].split(".")
            what = f"set {name} = {value}"
        elif where in _SLAVE_CALLS:
            inst, name = self._insts[idx], ""
            what = _SLAVE_CALLS[where]
        else:
            inst, name = self._insts[idx], ""
            what = f"doStep(t = {float(err.t):.9g}, h = {value:.3g})"
        s = self.slaves[inst]
        if err.kind == _FMX_NOT_FINITE:
            return ValueError(f"{s.name}.{name} = {value}: not finite")
        if err.kind == _FMX_NOT_INTEGER:
            return ValueError(f"{s.name}.{name} = {value}: must be an integer")
        s.time = float(err.t)
        return _slave_error(s, n_log[inst], what)


def run_scenario(scenario: Scenario, fmi_version: int | None = None,
                 parameters: dict[str, float] | None = None) -> np.ndarray:
    """Instantiate, run in C and free: the one-call form of :class:`NativeMaster` (as master.run_scenario)."""
    m = NativeMaster(scenario, fmi_version=fmi_version, parameters=parameters)
    try:
        return m.run()
    finally:
        m.close()
