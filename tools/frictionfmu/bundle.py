"""Content, not paths: a scenario and the FMU files it uses, packed once on the client for a cluster.

A :class:`Bundle` holds the parsed scenario (signal tables read from CSV already inside it) and the bytes of
each FMU file it names for one FMI version (ours or a user's own ``.fmu``), keyed by their SHA-256. The
bundle itself is named by a digest of all of it. It travels to every worker once, as the payload of a Dask
worker plugin (:func:`frictionfmu.streaming.stream_map`: the scheduler hands it to workers that join later
too, e.g. a restarted one), whose setup calls :func:`install`;
:func:`unpack` writes each FMU file once per process under a content-addressed name (in a scratch directory
the process owns and removes at exit, :mod:`frictionfmu.scratch`) and gives the scenario whose FMU references
are those local files. A worker thus needs only the
installed package: no checkout, no shared file system, and what runs is exactly what the client has.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from . import scratch
from .fmu import FmuNotBuiltError, fmu_path
from .parallel import Payload
from .scenario import Scenario


@dataclass(frozen=True)
class Bundle:
    """A scenario and its FMU files, by content.

    digest : SHA-256 of the pickled scenario, the FMI version and the FMU digests (names the bundle)
    scenario : the parsed scenario as the client loaded it (its FMU references still as written)
    fmi_version : the FMI version the FMU files are for
    fmus : instance name -> SHA-256 of its ``.fmu`` file
    blobs : SHA-256 -> the bytes of that file (one entry per distinct file)
    """

    digest: str
    scenario: Scenario
    fmi_version: int
    fmus: dict[str, str]
    blobs: dict[str, bytes]


def pack(sc: Scenario, fmi_version: int) -> Bundle:
    """Read the FMU files ``sc`` uses for ``fmi_version`` (in this process, where they exist) into a bundle."""
    fmus: dict[str, str] = {}
    blobs: dict[str, bytes] = {}
    for inst, spec in sc.fmus.items():
        p = fmu_path(spec.fmu, fmi_version)
        if not p.is_file():
            raise FmuNotBuiltError(p, sc.file, f"fmus.{inst}.fmu")
        data = p.read_bytes()
        d = hashlib.sha256(data).hexdigest()
        fmus[inst] = d
        blobs[d] = data
    h = hashlib.sha256(pickle.dumps((sc, fmi_version), protocol=5))
    for inst in sorted(fmus):
        h.update(f"{inst}={fmus[inst]};".encode())
    return Bundle(h.hexdigest(), sc, fmi_version, fmus, blobs)


_STORE: dict[int, Path] = {}  # pid -> this process's store (a forked child makes its own)


def fmu_store() -> Path:
    """Where this process keeps the FMU files of bundles (``<store>/<sha256>.fmu``): ``FRICTIONFMU_FMU_STORE`` if
    set (kept, shared by the processes of a machine), else a ``frictionfmu-fmus-*`` scratch directory of this
    process, removed at its exit."""
    env = os.environ.get("FRICTIONFMU_FMU_STORE")
    if env:
        return Path(env)
    pid = os.getpid()
    if pid not in _STORE:
        _STORE[pid] = scratch.make("fmus")
    return _STORE[pid]


def _write_once(store: Path, digest: str, data: bytes) -> Path:
    path = store / f"{digest}.fmu"
    if path.is_file() and path.stat().st_size == len(data):
        return path  # same name, same content (the name is its hash): another process wrote it
    store.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".part", dir=store)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)  # atomic: a reader sees the whole file or none
    return path


_UNPACKED: dict[str, Scenario] = {}


def unpack(b: Bundle) -> Scenario:
    """The bundle's scenario with each FMU reference replaced by the local copy of its file (once per process)."""
    sc = _UNPACKED.get(b.digest)
    if sc is None:
        store = fmu_store()
        local = {d: _write_once(store, d, data) for d, data in b.blobs.items()}
        fmus = {inst: replace(spec, fmu=str(local[b.fmus[inst]])) for inst, spec in b.scenario.fmus.items()}
        sc = _UNPACKED[b.digest] = replace(b.scenario, fmus=fmus, fmi_version=b.fmi_version)
    return sc


_REGISTERED: dict[str, Bundle] = {}


def register(b: Bundle) -> None:
    """Make ``b`` known to this process (the client, for a serial run)."""
    _REGISTERED[b.digest] = b


def install(b: Bundle) -> None:
    """Register and unpack ``b`` in this process: what a worker does when the bundle arrives."""
    register(b)
    unpack(b)


def scenario_of(digest: str) -> Scenario:
    """The unpacked scenario of a registered bundle."""
    b = _REGISTERED.get(digest)
    if b is None:
        raise RuntimeError(f"bundle {digest[:12]} was never sent to this process (pid {os.getpid()}): "
                           f"send it with stream_map(payloads=...) first")
    return unpack(b)


def payload(b: Bundle) -> Payload:
    """``b`` as a payload of :func:`frictionfmu.parallel.send_payloads` (installed once in every worker process;
    ``run_sweep`` / ``stream_map`` take it as ``payloads=[payload(b)]``): tasks then name it by its digest."""
    return (f"frictionfmu-bundle-{b.digest[:16]}", install, b)


def shipped(sc: Scenario, fmi_version: int) -> tuple[str, Payload]:
    """Pack ``sc`` with its FMU files for ``fmi_version``, register it in this process and give its digest (what
    tasks carry) with its payload (what the cluster gets once): the way a study sends a scenario to workers."""
    b = pack(sc, fmi_version)
    register(b)
    return b.digest, payload(b)


def unpacked_count() -> int:
    """How many bundles this process has unpacked (for tests and logs)."""
    return len(_UNPACKED)
