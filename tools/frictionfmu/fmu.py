"""One co-simulation FMU, FMI 2.0 or 3.0, behind one small interface (a thin layer over fmpy's slaves).

Any CS FMU works, not only ours. Values travel by name; value references and types come from the
modelDescription. Messages the FMU logs are kept, so a failed call raises :class:`FmuError` with the
FMU's own explanation.
"""

from __future__ import annotations

import ctypes
import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave

from . import scratch
from .resources import layout
from .scenario import ScenarioError

REPO = Path(__file__).resolve().parents[2]  # the checkout's root when run from one (see resources.layout)
STATUS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


class FmuError(RuntimeError):
    """An FMI call failed; the message holds the call, the time and what the FMU logged."""


class FmuNotBuiltError(ScenarioError):
    """An FMU file that does not exist (ours not built yet, or a wrong path): the one such error.

    ``file`` and ``key`` name the scenario entry that asked for it, when one did.
    """

    def __init__(self, path: Path, file: str | Path = "", key: str = "") -> None:
        self.path = Path(path)
        problem = f"{self.path} does not exist ({layout().how_to_build()})"
        super().__init__(file or self.path, key or "fmu", problem)


def fmu_path(ref: str, fmi_version: int) -> Path:
    """Resolve an FMU reference: a path to a ``.fmu`` file, or the name of one of ours.

    Ours are where :func:`frictionfmu.resources.layout` says: ``fmi2|fmi3/<Name>.fmu`` inside the installed
    package, or under a checkout's ``build/fmus/``. A scenario's ``.fmu`` paths arrive absolute (the scenario
    reader resolves them from the scenario file's folder); any other relative one starts at the current
    directory.
    """
    p = Path(ref)
    if p.suffix == ".fmu":
        return p if p.is_absolute() else Path.cwd() / p
    return layout().fmu(ref, fmi_version)


@dataclass(frozen=True)
class VarRef:
    name: str
    vr: int
    type: str  # "Real", "Integer", "Boolean"
    causality: str
    variability: str | None
    unit: str | None


def unit_of(v: Any) -> str | None:
    """Unit of an fmpy model variable: its own ``unit`` or, as our FMUs declare it, its declaredType's."""
    unit = getattr(v, "unit", None)
    if unit is None and getattr(v, "declaredType", None) is not None:
        unit = getattr(v.declaredType, "unit", None)
    return unit


_TYPE_MAP = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer", "Boolean": "Boolean"}
INT32_MIN, INT32_MAX = -2147483648, 2147483647  # fmi2Integer / fmi3Int32


def refusal(type_: str, value: float) -> str:
    """Why a master refuses to set ``value`` on a variable of ``type_``, before any FMI call ("" = it may).

    A Real must be finite; an Integer integral and within Int32; a Boolean takes any number (value != 0).
    The C loop applies the same rule (``set_value`` in ``native_loop.c``; tests/test_native.py holds the two
    to the same boundary values).
    """
    if type_ == "Real":
        return "" if math.isfinite(value) else "not finite"
    if type_ == "Integer":
        ok = math.isfinite(value) and value == math.floor(value) and INT32_MIN <= value <= INT32_MAX
        return "" if ok else "must be an integer"
    return ""


def refused(instance: str, name: str, value: float, why: str) -> ValueError:
    """The error for a value :func:`refusal` refuses (the same text from both engines)."""
    return ValueError(f"{instance}.{name} = {value}: {why}")


@dataclass(frozen=True)
class ModelInfo:
    """What a master needs of a modelDescription: the variables by name and the direct feedthrough."""

    path: Path
    md: Any  # fmpy's ModelDescription
    fmi_version: int
    model_name: str
    vars: dict[str, VarRef]
    feedthrough: dict[str, frozenset[str]]  # output -> the inputs it depends on directly


_INFO: dict[tuple[str, int], ModelInfo] = {}


def model_info(path: str | Path) -> ModelInfo:
    """The :class:`ModelInfo` of an FMU file, read once per file version (path and mtime) per process."""
    p = Path(path)
    key = (str(p.resolve()), p.stat().st_mtime_ns)
    info = _INFO.get(key)
    if info is None:
        md = read_model_description(str(p))
        vs = {v.name: VarRef(v.name, v.valueReference, _TYPE_MAP[v.type], v.causality, v.variability, unit_of(v))
              for v in md.modelVariables if v.type in _TYPE_MAP}
        feed = {k: frozenset(v) for k, v in outputs_with_feedthrough(md).items()}
        info = ModelInfo(p, md, int(md.fmiVersion[0]), md.modelName, vs, feed)
        _INFO[key] = info
    return info


MAX_EVENT_ITERATIONS = 100  # updateDiscreteStates calls per event instant before a master gives up


def uses_event_mode(md: Any) -> bool:
    """Whether our masters drive an FMU in FMI 3.0 Event Mode (eventModeUsed = true): an FMI 3.0 co-simulation
    FMU that declares ``hasEventMode``. Its announced time events (nextEventTime) then cut the steps. The
    one rule for :class:`Slave`, the plan and the C loop."""
    return str(md.fmiVersion).startswith("3") and bool(getattr(md.coSimulation, "hasEventMode", False))


class Slave:
    """An instantiated co-simulation FMU with name-based get/set.

    Parameters
    ----------
    path : path of the ``.fmu`` archive (or of an unpacked FMU directory)
    instance_name : name given to the instance (appears in its log messages)
    unzipdir : an already unpacked copy to reuse (workers extract once; its owner removes it), or None: the
        slave then extracts the archive into a :mod:`frictionfmu.scratch` directory (``frictionfmu-fmu-*``) that
        it owns and :meth:`free` removes (or the garbage collector, for a slave never freed)
    logging_on : pass loggingOn = true to the FMU (debug categories)
    event_mode : instantiate with eventModeUsed (FMI 3.0 only; default :func:`uses_event_mode`). Such a
        slave leaves :meth:`exit_init` in Step Mode all the same, having settled its discrete states
        (``next_event`` [s] is then its first time event, ``inf`` if none)
    """

    def __init__(self, path: str | Path, instance_name: str = "fmu", unzipdir: str | None = None,
                 logging_on: bool = False, event_mode: bool | None = None) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise FmuNotBuiltError(self.path)
        self.info = model_info(self.path)
        self.md = self.info.md
        if self.md.coSimulation is None:
            raise FmuError(f"{self.path}: not a co-simulation FMU")
        self.fmi_version = self.info.fmi_version
        self.name = instance_name
        self.vars: dict[str, VarRef] = self.info.vars
        self.log: list[tuple[str, str, str]] = []  # (status, category, message)
        owned = ""  # the extraction this slave makes: removed in free(), or when the slave is garbage (never freed)
        if unzipdir:
            self.unzipdir = unzipdir
        elif self.path.is_dir():
            self.unzipdir = str(self.path)
        else:
            self.unzipdir = owned = str(scratch.unzip(self.path, "fmu"))
        self._remove_own = weakref.finalize(self, scratch.remove, owned)
        try:
            self._instantiate(logging_on, event_mode)
        except BaseException:
            self._remove_own()
            raise
        self.next_event = math.inf
        self._h_ok = True
        self.time = 0.0
        self.used = False  # set up since instantiation or the last reset: a master resets it before a run

    def _instantiate(self, logging_on: bool, event_mode: bool | None) -> None:
        kwargs: dict[str, Any] = dict(guid=self.md.guid, unzipDirectory=self.unzipdir,
                                      modelIdentifier=self.md.coSimulation.modelIdentifier,
                                      instanceName=self.name)
        if self.fmi_version == 2:
            self.event_mode = False
            self._fmu: Any = FMU2Slave(**kwargs)
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
            libc = ctypes.CDLL(None)
            libc.calloc.restype = ctypes.c_void_p
            libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
            libc.free.argtypes = [ctypes.c_void_p]
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
            # fmpy's addLoggerProxy keeps ONE process-wide pointer to the Python logger, so installing it for
            # a second callback struct leaves fmpy's defaults calling a freed callback (a crash). FMI 2
            # messages therefore arrive unformatted here; ours escape '%' as '%%' (undone in _log2).
            self._call(lambda: self._fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on),
                       "instantiate")
        else:
            self._fmu = FMU3Slave(**kwargs)
            self.event_mode = uses_event_mode(self.md) if event_mode is None else bool(event_mode)
            self._call(lambda: self._fmu.instantiate(loggingOn=logging_on, eventModeUsed=self.event_mode,
                                                     logMessage=self._log3), "instantiate")

    # --- logging ---
    def _log2(self, env: Any, name: bytes, status: int, category: bytes, message: bytes) -> None:
        text = (message or b"").decode(errors="replace")
        if self.fmi_version == 2:
            text = text.replace("%%", "%")
        self.log.append((STATUS[status] if 0 <= status < 6 else str(status),
                         (category or b"").decode(errors="replace"), text))

    def _log3(self, env: Any, status: int, category: bytes, message: bytes) -> None:
        self._log2(env, b"", status, category, message)

    def last_errors(self, n: int = 3) -> str:
        errs = [m for s, _, m in self.log if s in ("ERROR", "FATAL", "WARNING")]
        return "; ".join(errs[-n:]) if errs else "(the FMU logged no reason)"

    def _call(self, fn: Any, what: str) -> Any:
        n_before = len(self.log)
        try:
            return fn()
        except Exception as exc:
            new = [m for s, _, m in self.log[n_before:] if s in ("ERROR", "FATAL")]
            reason = "; ".join(new) if new else self.last_errors()
            raise FmuError(f"{self.name} ({self.md.modelName}, FMI {self.fmi_version}): {what} failed: "
                           f"{reason}") from exc

    # --- variables ---
    def var(self, name: str) -> VarRef:
        try:
            return self.vars[name]
        except KeyError:
            raise KeyError(f"{self.name} ({self.md.modelName}) has no variable {name!r}; known: "
                           f"{', '.join(sorted(self.vars))}") from None

    def set(self, name: str, value: float) -> None:
        """Set one variable by name (Real, Integer or Boolean); :func:`refusal` decides what is refused."""
        v = self.var(name)
        why = refusal(v.type, float(value))
        if why:
            raise refused(self.name, name, value, why)
        if v.type == "Real":
            if self.fmi_version == 2:
                self._call(lambda: self._fmu.setReal([v.vr], [float(value)]), f"set {name} = {value}")
            else:
                self._call(lambda: self._fmu.setFloat64([v.vr], [float(value)]), f"set {name} = {value}")
        elif v.type == "Integer":
            if self.fmi_version == 2:
                self._call(lambda: self._fmu.setInteger([v.vr], [int(value)]), f"set {name} = {value}")
            else:
                self._call(lambda: self._fmu.setInt32([v.vr], [int(value)]), f"set {name} = {value}")
        else:
            self._call(lambda: self._fmu.setBoolean([v.vr], [bool(value)]), f"set {name} = {value}")

    def get(self, name: str) -> float:
        """Get one variable by name, as float."""
        v = self.var(name)
        if v.type == "Real":
            f = self._fmu.getReal if self.fmi_version == 2 else self._fmu.getFloat64
        elif v.type == "Integer":
            f = self._fmu.getInteger if self.fmi_version == 2 else self._fmu.getInt32
        else:
            f = self._fmu.getBoolean
        return float(self._call(lambda: f([v.vr])[0], f"get {name}"))

    def get_many(self, refs: list[VarRef]) -> list[float]:
        """Get several Real variables in one call."""
        vrs = [r.vr for r in refs]
        f = self._fmu.getReal if self.fmi_version == 2 else self._fmu.getFloat64
        return list(self._call(lambda: f(vrs), "get"))

    # --- life cycle ---
    def setup(self, start: float, stop: float | None, parameters: dict[str, float]) -> None:
        """Set parameters (start values) and initialise: enter/exit initialization mode at ``start``."""
        self.time = start
        self.used = True
        for k, val in parameters.items():
            self.set(k, val)
        if self.fmi_version == 2:
            self._call(lambda: self._fmu.setupExperiment(startTime=start, stopTime=stop), "setupExperiment")
            self._call(self._fmu.enterInitializationMode, "enterInitializationMode")
        else:
            self._call(lambda: self._fmu.enterInitializationMode(startTime=start, stopTime=stop),
                       "enterInitializationMode")

    @property
    def label(self) -> str:
        """``instance (model)``, as the errors name a slave."""
        return f"{self.name} ({self.md.modelName})"

    def exit_init(self) -> None:
        """Exit Initialization Mode; in event mode also settle the discrete states and enter Step Mode."""
        self._call(self._fmu.exitInitializationMode, "exitInitializationMode")
        if self.event_mode:
            settle([self], self.time)

    # --- event mode (FMI 3.0, eventModeUsed) ---
    def enter_event_mode(self) -> None:
        self._call(self._fmu.enterEventMode, "enterEventMode")

    def update_discrete_states(self) -> tuple[bool, float]:
        """One fmi3UpdateDiscreteStates: (discreteStatesNeedUpdate, next time event [s] or ``inf``)."""
        need, term, _, _, defined, te = self._call(self._fmu.updateDiscreteStates, "updateDiscreteStates")
        if term:
            raise FmuError(f"{self.name} ({self.md.modelName}): updateDiscreteStates asked to terminate")
        self.next_event = float(te) if defined else math.inf
        return bool(need), self.next_event

    def enter_step_mode(self) -> None:
        self._call(self._fmu.enterStepMode, "enterStepMode")

    def do_step(self, t: float, h: float) -> None:
        self._call(lambda: self._fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h),
                   f"doStep(t = {t:.9g}, h = {h:.3g})")
        self.time = t + h

    def reset(self) -> None:
        self._call(self._fmu.reset, "reset")
        self.used = False

    def terminate(self) -> None:
        self._call(self._fmu.terminate, "terminate")

    def free(self) -> None:
        """Free the instance (and unload its library), then remove the extraction this slave made, if any."""
        try:
            self._fmu.freeInstance()
        finally:
            self._remove_own()

    @property
    def raw(self) -> Any:
        """The underlying fmpy slave (for FMI calls this wrapper does not cover)."""
        return self._fmu

    def outputs_with_feedthrough(self) -> dict[str, set[str]]:
        """For each output, the inputs it depends on directly (no dependency list = all inputs)."""
        return outputs_with_feedthrough(self.md)


def settle(slaves: list[Slave], t: float, relink: Callable[[], None] | None = None,
           relink_after: bool = False) -> float:
    """Settle the discrete states of event-mode slaves at time ``t`` [s] and enter Step Mode; returns the least
    of their next time events [s] (``inf`` if none).

    Rounds of updateDiscreteStates, slave by slave in order, until none needs another; between rounds
    ``relink()`` sets the links again; a round that still needs one after :data:`MAX_EVENT_ITERATIONS` rounds
    raises :class:`FmuError`. Then ``relink()`` once more if ``relink_after`` (Gauss-Seidel), and every slave
    enters Step Mode. The rule of :meth:`Slave.exit_init` (one slave) and of the master's event points, and
    that of the C loop's ``settle`` (``native_loop.c``), which reports the same failure.
    """
    for round_ in range(1, MAX_EVENT_ITERATIONS + 1):
        if not any([s.update_discrete_states()[0] for s in slaves]):  # a list: every slave updates each round
            break
        if round_ == MAX_EVENT_ITERATIONS:
            raise FmuError(unsettled(slaves[0].label if len(slaves) == 1 else None, t))
        if relink is not None:
            relink()
    if relink is not None and relink_after:
        relink()
    for s in slaves:
        s.enter_step_mode()
    return min((s.next_event for s in slaves), default=math.inf)


def unsettled(label: str | None, t: float) -> str:
    """The message of a failed :func:`settle` (both engines); ``label``: the slave's (:attr:`Slave.label`) when
    one slave was settled."""
    who = f"{label}: " if label is not None else "event mode: "
    return f"{who}discrete states still need an update after {MAX_EVENT_ITERATIONS} rounds at t = {t:.17g} s"


def outputs_with_feedthrough(md: Any) -> dict[str, set[str]]:
    """For each output of a model description, the inputs it depends on directly (no dependency list = all
    inputs): an input in one of these sets must be set before that output is read (Gauss-Seidel order)."""
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    deps: dict[str, set[str]] = {}
    for out in md.outputs:
        d = out.dependencies
        deps[out.variable.name] = inputs.copy() if d is None else {x.name for x in d if x.name in inputs}
    return deps
