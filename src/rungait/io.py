"""Atomic writes and output-path checks.

Every whole-file artefact goes through :func:`atomic_write` (temp file in the same directory, fsync,
``os.replace``), so a crash never leaves a half-written file. A job that writes a whole directory (``run``,
``optimize``) writes it through :func:`atomic_directory`: into a hidden temporary sibling, renamed into place only
when complete, so a failure, a full disk or a kill leaves either the old results or the new ones, never a mix.
:func:`check_output_dir` and :func:`check_output_file` check an output path before any work starts.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

from .errors import ConfigError


def _read_umask() -> int:
    # os.umask can only be read by setting it; do it once, at import, before any worker thread exists
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _read_umask()

__all__ = [
    "JOB_MARKER",
    "atomic_directory",
    "atomic_write",
    "check_output_dir",
    "check_output_file",
    "describe_os_error",
    "job_of",
    "package_versions",
    "special_file",
    "write_json",
    "write_npz",
    "write_text",
    "to_jsonable",
]

#: the file naming the job that wrote a results directory (``run``, ``optimize``)
JOB_MARKER = ".rungait-job.json"


def special_file(path: str | Path) -> str | None:
    """What ``path`` is when it exists and is neither a regular file nor a directory (``a FIFO``, ``a character
    device``, ...), else None. Such a path is never an output: renaming a file onto it would replace the device."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    for test, kind in ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def _special_problem(p: Path, flag: str) -> list[str]:
    kind = special_file(p)
    return [] if kind is None else [f"{flag} = {str(p)!r}: is {kind}, not a regular file or directory; give the path "
                                    "of a file or a directory to write (it would be replaced)"]


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], object]) -> Path:
    """Call ``write(fh)`` on a temporary file next to ``path`` and move it into place atomically.

    Raises :class:`~rungait.errors.ConfigError` if ``path`` is a device, a FIFO or a socket (it would be replaced).
    """
    p = Path(path)
    problems = _special_problem(p, "output")
    if problems:
        raise ConfigError(problems, source="output path")
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp creates 0600; results are meant to be shared, so use the usual 0666 & ~umask
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, p)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        _name_path(exc, p)
        raise
    return p


def _name_path(exc: BaseException, path: Path) -> None:
    """Give an OS error raised without a file name (ENOSPC from a write, EIO from fsync) the path being written,
    so that the message says where."""
    if isinstance(exc, OSError) and exc.filename is None:
        exc.filename = str(path)


def write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


def to_jsonable(obj: Any) -> Any:
    """Numpy scalars and arrays to plain Python; non-finite floats to ``None`` (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if np.isfinite(f) else None
    return obj


def write_json(path: str | Path, obj: Any, indent: int | None = 2) -> Path:
    text = json.dumps(to_jsonable(obj), indent=indent, allow_nan=False, sort_keys=False)
    return write_text(path, text + "\n")


def write_npz(path: str | Path, **arrays: np.ndarray) -> Path:
    """Write an uncompressed NPZ; object arrays are refused so the file loads with ``allow_pickle=False``."""
    for k, a in arrays.items():
        if np.asarray(a).dtype == object:
            raise TypeError(f"array {k!r} has dtype object; store strings as a unicode dtype")
    return atomic_write(path, lambda fh: np.savez(fh, **arrays))  # type: ignore[arg-type]


#: the packages a result file names by default
RESULT_PACKAGES = ("rungait", "numpy", "scipy", "numba", "pymoo")


def package_versions(names: Sequence[str] = RESULT_PACKAGES, keep_missing: bool = False) -> dict[str, str | None]:
    """Versions of Python and of the packages ``names``, for result files, manifests and reports. A package that
    is not installed is left out, or with ``keep_missing`` given as None."""
    import platform
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {"python": platform.python_version()}
    for pkg in names:
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            if keep_missing:
                out[pkg] = None
    return out


def describe_os_error(exc: OSError) -> str:
    """``path: reason`` of an OS error, e.g. ``results/report.html: No space left on device (ENOSPC)``."""
    path = exc.filename if exc.filename is not None else "<unknown path>"
    reason = exc.strerror or str(exc)
    code = errno.errorcode.get(exc.errno or -1)
    hint = {
        errno.ENOSPC: "free some space or choose another --out",
        errno.EACCES: "check the permissions or choose another --out",
        errno.EPERM: "check the permissions or choose another --out",
        errno.EROFS: "the file system is read-only: choose another --out",
        errno.ENOTDIR: "a parent is a file: choose another path",
        errno.EISDIR: "it is a directory: give a file",
        errno.EDQUOT: "the disk quota is exceeded: free some space or choose another --out",
    }.get(exc.errno or -1)
    text = f"{path}: {reason}" + (f" ({code})" if code else "")
    return text + (f"; {hint}" if hint else "")


def _nearest_existing(p: Path) -> Path:
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    return q


def _probe_dir(d: Path) -> str | None:
    """None if a file can be created in the existing directory ``d``, else the reason."""
    try:
        tmp = tempfile.mkdtemp(prefix=".rungait-probe-", dir=d)
        os.rmdir(tmp)
    except OSError as exc:
        return describe_os_error(exc)
    return None


def _check_creatable(p: Path, flag: str) -> list[str]:
    """Problems creating the missing path ``p``: its nearest existing ancestor must be a writable directory."""
    anc = _nearest_existing(p.parent if p.parent != p else p)
    if not anc.is_dir():
        return [f"{flag} = {str(p)!r}: cannot be created, {str(anc)!r} is a file, not a directory "
                "(choose another path)"]
    reason = _probe_dir(anc)
    return [] if reason is None else [f"{flag} = {str(p)!r}: cannot be created in {str(anc)!r}: {reason}"]


def check_output_dir(path: str | Path, flag: str = "--out") -> list[str]:
    """Problems with ``path`` as an output directory (it is a file; it cannot be created or written); [] if fine.

    Nothing is left behind: writability is probed with a temporary directory that is removed at once.
    """
    p = Path(path)
    if special_file(p) is not None:
        return _special_problem(p, flag)
    if p.exists():
        if not p.is_dir():
            return [f"{flag} = {str(p)!r}: is a file, not a directory (give a directory, or remove the file)"]
        reason = _probe_dir(p)
        problems = [] if reason is None else [f"{flag} = {str(p)!r}: cannot write there: {reason}"]
        if not problems and p.resolve().parent != p.resolve():
            # an atomic directory is staged next to it
            reason = _probe_dir(p.resolve().parent)
            if reason is not None:
                problems.append(f"{flag} = {str(p)!r}: cannot stage results next to it: {reason}")
        return problems
    return _check_creatable(p, flag)


def check_output_file(path: str | Path, flag: str = "--out") -> list[str]:
    """Problems with ``path`` as an output file (it is a directory; its directory cannot be created or
    written); [] if fine."""
    p = Path(path)
    if special_file(p) is not None:
        return _special_problem(p, flag)
    if p.is_dir():
        return [f"{flag} = {str(p)!r}: is a directory, not a file (give a file name such as "
                f"{str(p / 'out')!r})"]
    if p.exists():
        reason = _probe_dir(p.parent)
        return [] if reason is None else [f"{flag} = {str(p)!r}: cannot write next to it: {reason}"]
    return _check_creatable(p, flag)


def job_of(path: str | Path) -> str | None:
    """The job that wrote the results directory ``path`` (its :data:`JOB_MARKER`), or None."""
    try:
        doc = json.loads((Path(path) / JOB_MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    job = doc.get("job") if isinstance(doc, dict) else None
    return job if isinstance(job, str) else None


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_directory(path: str | Path, job: str, keep: Callable[[Path], bool] | None = None) -> Iterator[Path]:
    """Yield a hidden temporary sibling of ``path`` to write into; when the block ends without an error, it
    replaces ``path`` in one rename (the old directory is renamed aside first and removed after).

    On an error (or a kill) ``path`` is untouched and the temporary directory is removed (after a kill, a
    ``.NAME.tmp-*`` sibling may remain; it is never read). ``keep(entry)`` selects entries of the old directory
    that are not this job's and are moved into the new one (e.g. another job's results in a subdirectory).
    ``job`` is recorded in :data:`JOB_MARKER`.
    """
    final = Path(path).absolute()
    parent = final.parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=parent))
    try:
        os.chmod(stage, 0o777 & ~_UMASK)
        yield stage
        write_json(stage / JOB_MARKER, {"job": job})
        _fsync_dir(stage)
        old: Path | None = None
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-", dir=parent))
            os.rmdir(old)
            os.replace(final, old)
        try:
            os.replace(stage, final)
        except BaseException:
            if old is not None:
                os.replace(old, final)  # put the old results back
            raise
        _fsync_dir(parent)
        if old is not None:
            if keep is not None:
                for entry in sorted(old.iterdir()):
                    if keep(entry) and not (final / entry.name).exists():
                        os.replace(entry, final / entry.name)
            shutil.rmtree(old, ignore_errors=True)
    except BaseException as exc:
        _name_path(exc, final)  # e.g. ENOSPC from a figure written into the stage: say which results
        raise
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
