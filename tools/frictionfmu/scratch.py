"""Scratch directories this process creates and owns: named ``frictionfmu-<kind>-XXXXXXXX`` under the temporary
directory (``TMPDIR``), removed by their owner when done with them, and every one still left at interpreter exit
(:mod:`atexit`) or on a Dask worker's teardown (:func:`remove_all`).

The one rule for where our temporary files go and who removes them: whoever calls :func:`make` owns the
directory. A process only ever removes the directories it created itself (a forked child inherits the
registry but not the ownership). A process killed outright (SIGKILL) leaves its directories behind: a local
Dask cluster's workers therefore make theirs inside the client's ``frictionfmu-dask-*`` directory
(:data:`ROOT_ENV`), which the client removes; elsewhere the prefix says whose they are.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import zipfile
from pathlib import Path, PurePosixPath

PREFIX = "frictionfmu-"
ROOT_ENV = "FRICTIONFMU_SCRATCH"  # where to make them instead of the temporary directory (set for a cluster's workers)

_OWNED: dict[str, int] = {}  # directory -> pid of the process that created it


def make(kind: str) -> Path:
    """A new empty directory ``<tmp>/frictionfmu-<kind>-XXXXXXXX`` owned by this process (``<tmp>``: the folder
    :data:`ROOT_ENV` names if set, else the temporary directory)."""
    d = tempfile.mkdtemp(prefix=f"{PREFIX}{kind}-", dir=os.environ.get(ROOT_ENV) or None)
    _OWNED[d] = os.getpid()
    return Path(d)


def remove(path: str | Path) -> None:
    """Remove a directory made by :func:`make` in this process (anything else is left alone)."""
    key = str(path)
    if _OWNED.get(key) == os.getpid():
        del _OWNED[key]
        shutil.rmtree(key, ignore_errors=True)


def remove_all() -> None:
    """Remove every directory this process made and still holds (at exit, on a worker's teardown)."""
    for d in [d for d, pid in _OWNED.items() if pid == os.getpid()]:
        remove(d)


def owned() -> list[Path]:
    """The directories this process made and has not removed yet (for tests and logs)."""
    return [Path(d) for d, pid in _OWNED.items() if pid == os.getpid()]


class UnsafeEntryError(ValueError):
    """An archive entry that would land outside the extraction directory (``entry`` names it)."""

    def __init__(self, archive: str | Path, entry: str) -> None:
        self.entry = entry
        super().__init__(f"{archive}: the archive entry {entry!r} points outside the archive's root")


def unzip(archive: str | Path, kind: str) -> Path:
    """Extract the ZIP ``archive`` (an FMU, an SSP) into a new directory of :func:`make`, removed again if the
    extraction fails. An entry with an absolute path, a drive, a backslash or ``..`` is refused
    (:class:`UnsafeEntryError`) before anything is written."""
    d = make(kind)
    try:
        with zipfile.ZipFile(archive) as z:
            for name in z.namelist():
                if name.startswith("/") or "\\" in name or ":" in name or ".." in PurePosixPath(name).parts:
                    raise UnsafeEntryError(archive, name)
            z.extractall(d)
    except BaseException:
        remove(d)
        raise
    return d


atexit.register(remove_all)
