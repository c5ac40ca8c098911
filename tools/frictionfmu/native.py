"""The master's loop in C: same FMUs, same FMI calls, same results, ~100x less overhead per step.

:class:`NativeMaster` is a :class:`~frictionfmu.master.Master` whose initialisation and loop run in C
(``native_loop.c``). fmpy loads and instantiates the FMUs (through :class:`~frictionfmu.fmu.Slave`, so the
loggers and the errors are the usual ones) and :mod:`frictionfmu.plan` decides everything about the run;
this module marshals that plan to C, which calls the FMUs' own exported FMI functions --
``fmi2DoStep``/``fmi2GetReal``/``fmi2SetReal`` (and the Integer and Boolean ones), ``fmi2Reset``,
``fmi2SetupExperiment``, ``fmi2Enter/ExitInitializationMode``, or their FMI 3.0 counterparts -- through
function pointers taken from the libraries fmpy loaded, on the instances fmpy created. The call sequence
is the plan's (see :mod:`frictionfmu.plan`), that of :meth:`Master.run`, so the results agree with the
fmpy master to the last bit, in either coupling.

Any FMI 2.0 or 3.0 co-simulation FMU works (Real/Float64, Integer/Int32 and Boolean variables, as the
master). Signal values come tabulated in the plan; the C loop only indexes them. Error kinds, places,
variable types and couplings are the enum constants of ``native_loop.h`` as cffi reads them. A failing
FMI call (status above Warning) stops and raises the same :class:`~frictionfmu.fmu.FmuError` as the fmpy
master, with what the FMU logged; a value the master would refuse (:func:`frictionfmu.fmu.refusal`) raises
the same ``ValueError``.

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

from .fmu import FmuError, Slave, refusal, refused, unsettled
from .master import Master
from .plan import EVENT_TOL, Link, Plan, Start, Var
from .resources import layout
from .scenario import Scenario

__all__ = ["NativeBuildError", "NativeMaster", "native_cflags", "native_library", "step_only"]

_HERE = Path(__file__).resolve().parent
_HEADER = _HERE / "native_loop.h"
_SOURCE = _HERE / "native_loop.c"
_CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra", "-Wpedantic",
           "-Werror"]


def native_cflags() -> list[str]:
    """The compiler flags the C loop is built with (the benchmarks' floor program builds it the same way)."""
    return list(_CFLAGS)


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
    root = layout().root
    if root is not None and os.access(root, os.W_OK):
        return root / "build" / "native"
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
        "set_bool3": ("fmi3SetBoolean", "fmx3_set_bool_fn"), "enter_event3": ("fmi3EnterEventMode", "fmx_instance_fn"),
        "update3": ("fmi3UpdateDiscreteStates", "fmx3_update_fn"),
        "enter_step3": ("fmi3EnterStepMode", "fmx_instance_fn")},
}


def _fill_slave(nat: _Native, dst: Any, s: Slave) -> None:
    """Fill an ``fmx_slave`` with the instance pointer and entry points of a Slave's loaded library."""
    ffi = nat.ffi
    dst.fmi_version = s.fmi_version
    dst.event_mode = 1 if s.event_mode else 0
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
    """A :class:`Master` whose initialisation and loop run in C; reusable across runs.

    Parameters
    ----------
    scenario, fmi_version, parameters, slaves, coupling, plan : as for :class:`Master`

    Notes
    -----
    The plan (:mod:`frictionfmu.plan`) is marshalled to C as it is: the C loop makes the calls the plan
    prescribes, the same FMI calls in the same order as :class:`Master`. ``run()`` may be called
    repeatedly: from the second call on, the FMUs are reset (FMI reset) before they are set up again.
    Instances handed in through ``slaves`` are reset before the first run.
    """

    def __init__(self, scenario: Scenario, fmi_version: int | None = None,
                 parameters: dict[str, float] | None = None, slaves: dict[str, Slave] | None = None, *,
                 coupling: str = "gauss-seidel", plan: Plan | None = None) -> None:
        super().__init__(scenario, fmi_version=fmi_version, parameters=parameters, slaves=slaves,
                         coupling=coupling, plan=plan)
        self._nat = native_library()
        self._marshal_structure(self.plan)

    # --- marshalling: the structure once (links, record, order), the run's arrays per run ---------------------
    def _marshal_structure(self, p: Plan) -> None:
        ffi = self._nat.ffi
        self._c_slaves = ffi.new("fmx_slave[]", len(self._list))
        for i, s in enumerate(self._list):
            _fill_slave(self._nat, self._c_slaves[i], s)

        def fill_var(cv: Any, v: Var) -> None:
            cv.slave, cv.vr, cv.type = v.slave, v.vr, _type_code(self._nat, v.type)

        def fill_links(links: tuple[Link, ...]) -> Any:
            arr = ffi.new("fmx_link[]", max(1, len(links)))
            for cl, ln in zip(arr, links, strict=False):
                cl.signal = ln.signal
                if ln.src is not None:
                    fill_var(cl.src, ln.src)
                fill_var(cl.dst, ln.dst)
            return arr

        self._c_links = fill_links(p.links)
        self._c_scratch = ffi.new("double[]", max(1, len(p.links)))
        self._init_link_list = [ln for links in p.init_links for ln in links]
        self._c_init_links = fill_links(tuple(self._init_link_list))
        first = [0]
        for links in p.init_links:
            first.append(first[-1] + len(links))
        self._c_link_first = ffi.new("int[]", first)
        self._c_record = ffi.new("fmx_var[]", max(1, len(p.record)))
        for cr, v in zip(self._c_record, p.record, strict=False):
            fill_var(cr, v)
        self._c_order = ffi.new("int[]", list(p.order))
        c = ffi.new("fmx_plan *")
        c.n_slaves, c.slaves = len(self._list), self._c_slaves
        c.n_links, c.links, c.scratch = len(p.links), self._c_links, self._c_scratch
        c.coupling = self._nat.lib.FMX_JACOBI if p.coupling == "jacobi" else self._nat.lib.FMX_GAUSS_SEIDEL
        c.n_record, c.record = len(p.record), self._c_record
        c.n_step, c.step_order = len(p.order), self._c_order
        c.n_signals = len(p.signal_rows)
        self._c_events = ffi.new("int[]", list(p.event_slaves) or [0])
        self._c_next_event = ffi.new("double[]", len(self._list))
        c.cut, c.n_event, c.event_slaves = int(p.cut), len(p.event_slaves), self._c_events
        c.next_event, c.event_tol = self._c_next_event, EVENT_TOL
        self._c_plan = c
        ip = ffi.new("fmx_init_plan *")
        ip.n_order, ip.order = len(p.order), self._c_order
        ip.link_first, ip.links = self._c_link_first, self._c_init_links
        self._c_init = ip
        self._starts_of: tuple[tuple[Start, ...], ...] | None = None
        self._err = ffi.new("fmx_error *")

    def _marshal_starts(self, p: Plan) -> None:
        if p.starts is self._starts_of:
            return
        ffi = self._nat.ffi
        flat = [st for starts in p.starts for st in starts]
        c_vars = ffi.new("fmx_var[]", max(1, len(flat)))
        for cv, st in zip(c_vars, flat, strict=False):
            cv.slave, cv.vr, cv.type = st.var.slave, st.var.vr, _type_code(self._nat, st.var.type)
        first = [0]
        for starts in p.starts:
            first.append(first[-1] + len(starts))
        c_values = ffi.new("double[]", [st.value for st in flat] or [0.0])
        c_first = ffi.new("int[]", first)
        self._c_starts = (c_vars, c_values, c_first)
        self._c_init.starts, self._c_init.start_values, self._c_init.start_first = c_vars, c_values, c_first
        self._start_list = flat
        self._starts_of = p.starts

    def _run(self, p: Plan, cap: int = 0) -> np.ndarray:
        """Initialise and run the plan in C (the calls of :meth:`Master._run`, in the same order); with
        ``record_events``, room for ``cap`` rows (run again with twice as many if they do not suffice)."""
        ffi, lib = self._nat.ffi, self._nat.lib
        rows = max(cap, 2 * len(p.record_at) + 64) if p.record_events else len(p.record_at)
        self._marshal_starts(p)
        c = self._c_plan
        keep = [ffi.from_buffer("double[]", p.times), ffi.from_buffer("double[]", p.steps),
                ffi.from_buffer("double[]", np.ascontiguousarray(p.signal_values)),
                ffi.from_buffer("int64_t[]", p.record_at),
                ffi.from_buffer("double[]", np.ascontiguousarray(p.signal_slopes))]
        c.times, c.steps, c.signal_values, c.record_at, c.signal_slopes = keep
        c.n_steps, c.n_rows = p.n_steps, len(p.record_at)
        c.record_events, c.n_cap = int(p.record_events), rows
        ip = self._c_init
        ip.do_reset = 1 if self._must_reset() else 0
        ip.has_stop, ip.t_stop = 1, p.stop
        for s in self._list:
            s.used = True
        self._p = p
        n_log = self._log_lengths()
        if lib.fmx_initialise(c, ip, self._err) != 0:
            raise self._error(self._err, n_log)
        for s in self._list:
            s.time = p.start
        # the rows themselves, written by C and returned as they are (np.empty: no calloc'd pages to fault in
        # while the loop runs, no copy after it)
        buf = np.empty(rows, dtype=p.dtype)
        n_log = self._log_lengths()
        got = lib.fmx_run(c, ffi.from_buffer("double[]", buf), self._err)
        if got == -2:  # more event rows than room: again, with twice the room (the FMUs are reset first)
            return self._run(p, 2 * rows)
        if got < 0:
            raise self._error(self._err, n_log)
        for s in self._list:
            s.time = p.stop
        return buf if got == rows else buf[:got].copy()

    def _log_lengths(self) -> dict[str, int]:
        return {inst: len(s.log) for inst, s in self.slaves.items()}

    def _error(self, err: Any, n_log: dict[str, int]) -> Exception:
        """The exception the fmpy master raises for the same failure."""
        lib = self._nat.lib
        where, idx, kind = int(err.where), int(err.index), int(err.kind)
        value: Any = float(err.value)
        insts = self.plan.instances
        if where == lib.FMX_AT_EVENT and kind == lib.FMX_BAD_PLAN:
            if value == 4.0:  # settle() gave up: the message of fmu.settle, the fmpy master's
                return FmuError(unsettled(self.slaves[insts[idx]].label if 0 <= idx < len(insts) else None,
                                          float(err.t)))
            why = {5.0: f"{insts[idx] if 0 <= idx < len(insts) else '?'} asked to terminate"}
            return FmuError(f"event mode at t = {float(err.t):.17g} s: "
                            + why.get(value, "inconsistent plan or a missing FMI 3 event-mode entry point"))
        if kind == lib.FMX_BAD_PLAN:
            missing = ""
            if where == lib.FMX_AT_DO_STEP and 0 <= idx < len(insts):
                missing = f" (doStep of {insts[idx]})"
            return RuntimeError(f"native loop: inconsistent plan or a missing FMI entry point{missing}")
        slave_calls = {lib.FMX_AT_RESET: "reset", lib.FMX_AT_SETUP: "setupExperiment",
                       lib.FMX_AT_ENTER_INIT: "enterInitializationMode",
                       lib.FMX_AT_EXIT_INIT: "exitInitializationMode"}
        if where in (lib.FMX_AT_LINK_GET, lib.FMX_AT_LINK_SET):
            ln = self._p.links[idx]
            var = ln.src if where == lib.FMX_AT_LINK_GET else ln.dst
            assert var is not None
            inst, name = var.inst, var.name
            what = f"get {name}" if where == lib.FMX_AT_LINK_GET else f"set {name} = {value}"
        elif where == lib.FMX_AT_RECORD:
            inst, name = self._p.record[idx].inst, self._p.record[idx].name
            what = f"get {name}"
        elif where == lib.FMX_AT_START:
            st = self._start_list[idx]
            inst, name, value = st.var.inst, st.var.name, st.value
            what = f"set {name} = {value}"
        elif where == lib.FMX_AT_INIT_LINK:
            dst = self._init_link_list[idx].dst
            inst, name = dst.inst, dst.name
            what = f"set {name} = {value}"
        elif where == lib.FMX_AT_INIT_GET:
            src = self._init_link_list[idx].src
            assert src is not None
            inst, name = src.inst, src.name
            what = f"get {name}"
        elif where in slave_calls:
            inst, name = insts[idx], ""
            what = slave_calls[where]
        elif where == lib.FMX_AT_EVENT:
            inst, name = insts[idx], ""
            what = {1.0: "enterEventMode", 2.0: "updateDiscreteStates", 3.0: "enterStepMode"}[value]
        else:
            inst, name = insts[idx], ""
            what = f"doStep(t = {float(err.t):.9g}, h = {value:.3g})"
        s = self.slaves[inst]
        if kind == lib.FMX_NOT_FINITE:
            return refused(s.name, name, value, refusal("Real", value))
        if kind == lib.FMX_NOT_INTEGER:
            return refused(s.name, name, value, refusal("Integer", value))
        s.time = float(err.t)
        return _slave_error(s, n_log[inst], what)


def _type_code(nat: _Native, type_: str) -> int:
    return {"Real": nat.lib.FMX_REAL, "Integer": nat.lib.FMX_INTEGER, "Boolean": nat.lib.FMX_BOOLEAN}[type_]
