"""Writing output files safely: whole or not at all, and never over what is not a file.

The rules (``docs/files.md``):

* a regular file (or a new name) is written through a temporary file in the same
  folder, renamed into place: an interrupted run never leaves half a file, and the
  file keeps its name;
* a symbolic link is *followed*: the file it points to is replaced, the link stays;
* a device, a FIFO or a socket (``/dev/null``, a named pipe), and any name under
  ``/dev`` or ``/proc`` (``/dev/stdout`` redirected to a file) is *written through*,
  as a shell's ``>`` does: it is never replaced by a file;
* a directory, a missing parent or a parent that is a file is refused, and every
  error names the path the caller gave, never a temporary name;
* a folder of outputs (:func:`write_directory`) is built in a temporary sibling and
  renamed into place: a reader sees the old folder or the new one, never a mixture,
  and no file of an earlier run is left behind.
"""

from __future__ import annotations

import os
import re
import shutil
import stat
import sys
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path

from hexdesign.model.errors import HexdesignError
from hexdesign.model.problem import Problem

__all__ = [
    "OutputError",
    "check_output_dir",
    "check_output_file",
    "check_output_folder",
    "save_problem",
    "write_atomic",
    "write_directory",
]

#: The file that marks a folder written by :func:`write_directory` (it may be replaced).
MARKER = ".hexdesign-output"


class OutputError(HexdesignError, OSError):
    """An output that cannot be written (the message names the path the caller gave)."""


def _describe_kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"  # pragma: no cover - every kind Linux has is above


def _check_parent(shown: str) -> None:
    """Refuse a parent folder that is missing or is not a folder (naming the first such part)."""
    parent = Path(shown).parent
    probe = parent
    while not probe.exists() and probe != probe.parent and str(probe) != ".":
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"cannot write {shown}: {probe} is a file, not a directory")
    if probe != parent:
        raise OutputError(f"cannot write {shown}: directory {parent} does not exist")


def check_output_file(path: str | os.PathLike[str]) -> None:
    """Raise :class:`OutputError` when :func:`write_atomic` could not write ``path``.

    Called before a long computation, so that a bad output fails first, with nothing written.
    """
    shown = os.fspath(path)
    if shown == "":
        raise OutputError("cannot write '': expected a file name")
    try:
        # os.stat follows links in the kernel, /proc's magic ones too (/dev/stdout on a pipe).
        info = os.stat(shown)
    except (FileNotFoundError, NotADirectoryError):
        info = None
    except OSError as exc:
        raise OutputError(f"cannot write {shown}: {exc.strerror}") from None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise OutputError(f"cannot write {shown}: it is a directory")
    if info is None or stat.S_ISREG(info.st_mode):
        _check_parent(shown)


def write_atomic(path: str | os.PathLike[str], data: str | bytes) -> None:
    """Write ``data`` to ``path``: a regular file whole or not at all, a device or FIFO through.

    Parameters
    ----------
    path
        The output. A symbolic link is followed (its target is replaced, the link
        stays); a device, FIFO or socket is written through and never replaced; a
        regular file is written to a temporary file in its folder, renamed into place.
    data
        Text (written as UTF-8) or bytes.

    Raises
    ------
    OutputError
        When ``path`` is a directory, its parent is missing or is a file, or the
        system refuses the write; the message names ``path`` as given.
    """
    shown = os.fspath(path)
    check_output_file(shown)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        info: os.stat_result | None = os.stat(shown)
    except (FileNotFoundError, NotADirectoryError):
        info = None
    try:
        if info is not None and (not stat.S_ISREG(info.st_mode) or _system_path(shown)):
            # Devices, FIFOs and pipes are written through, as a shell's ">" does; so is
            # what /dev/stdout or /proc/self/fd/N names (the file a shell opened for us).
            own = _own_descriptor(shown)
            if own is not None:
                _write_descriptor(own, raw)
                return
            with open(shown, "wb") as fh:
                fh.write(raw)
            return
        _replace(Path(os.path.realpath(shown)), raw, info)
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write {shown}: {exc.strerror or exc}") from None


_OWN = re.compile(r"^/(?:dev/fd|proc/self/fd|proc/thread-self/fd)/(\d+)$")
_STD = {"/dev/stdout": 1, "/dev/stderr": 2}


def _own_descriptor(shown: str) -> int | None:
    """The descriptor of this process that ``shown`` names (``/dev/stdout``: 1), if any.

    Written through that descriptor, at its offset, the output lands where the
    shell's redirection points, in order with what the program prints; reopening
    the name would start a second offset at 0 in a redirected file.
    """
    path = os.path.abspath(shown)
    if path in _STD:
        return _STD[path]
    match = _OWN.match(path)
    return int(match[1]) if match else None


def _write_descriptor(fd: int, raw: bytes) -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None and stream.fileno() == fd:
                stream.flush()
        except (OSError, ValueError, AttributeError):  # no real descriptor (captured)
            pass
    view = memoryview(raw)
    while view:
        view = view[os.write(fd, view) :]


def _system_path(shown: str) -> bool:
    """A name under /dev or /proc (or a link into them): written through, never replaced."""
    real = os.path.realpath(shown)
    return any(p.startswith(("/dev/", "/proc/")) for p in (os.path.abspath(shown), real))


def _replace(target: Path, raw: bytes, info: os.stat_result | None) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        if info is not None:
            # An existing file keeps its permissions.
            os.chmod(tmp, stat.S_IMODE(info.st_mode))
        else:
            # mkstemp makes the file private; give it the permissions of a plain open().
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_output_dir(
    path: str | os.PathLike[str], *, accept: Callable[[str], bool] | None = None
) -> None:
    """Raise :class:`OutputError` when :func:`write_directory` would refuse ``path``.

    An existing folder may be replaced only when it is empty, was written by
    :func:`write_directory` (it holds its marker file), or holds nothing but files
    whose names ``accept`` (the files of an earlier run of the same writer).
    """
    shown = os.fspath(path)
    if shown == "":
        raise OutputError("cannot write '': expected a directory name")
    target = Path(os.path.realpath(shown))
    if target.exists() or target.is_symlink():
        if not target.is_dir():
            raise OutputError(f"cannot write the folder {shown}: it exists and is not a directory")
        entries = set(os.listdir(target))
        ours = accept or (lambda name: False)
        others = sorted(e for e in entries if not ours(e))
        if entries and MARKER not in entries and others:
            listed = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
            raise OutputError(
                f"cannot write the folder {shown}: it would replace files that hexdesign did not "
                f"write ({listed}); give a new or empty directory"
            )
        return
    _check_ancestors(shown, f"cannot write the folder {shown}")


def check_output_folder(path: str | os.PathLike[str]) -> None:
    """Raise :class:`OutputError` when ``path`` cannot be a folder that files are added to.

    For outputs written file by file into a folder (other files in it are kept): the
    folder exists, or its nearest existing ancestor is a directory.
    """
    shown = os.fspath(path)
    target = Path(os.path.realpath(shown))
    if target.exists():
        if not target.is_dir():
            raise OutputError(f"cannot write into {shown}: it exists and is not a directory")
        return
    _check_ancestors(shown, f"cannot write into {shown}")


def _check_ancestors(shown: str, what: str) -> None:
    """A folder to be created: its nearest existing ancestor must be a directory."""
    probe = Path(shown).parent
    while not probe.exists() and probe != probe.parent and str(probe) != ".":
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise OutputError(f"{what}: {probe} is a file, not a directory")


def write_directory(
    path: str | os.PathLike[str],
    files: Mapping[str, str | bytes],
    *,
    accept: Callable[[str], bool] | None = None,
) -> list[Path]:
    """Write the folder ``path`` holding exactly ``files`` (name to content), whole or not at all.

    The folder is built in a temporary sibling and renamed into place; an existing
    folder that :func:`check_output_dir` accepts is replaced (none of its files is
    left behind; ``accept`` names the files of an earlier run that may be replaced, by
    default those of ``files``). Returns the paths written, in the order of ``files``, under ``path``
    as given.

    Raises
    ------
    OutputError
        As :func:`check_output_dir`, or when the system refuses a write; nothing is
        changed then.
    """
    shown = os.fspath(path)
    for name in files:
        if name in ("", ".", "..", MARKER) or "/" in name or "\0" in name:
            raise ValueError(f"expected plain file names, got {name!r}")
    check_output_dir(shown, accept=accept or files.__contains__)
    target = Path(os.path.realpath(shown))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    except OSError as exc:
        raise OutputError(f"cannot write the folder {shown}: {exc.strerror or exc}") from None
    old: Path | None = None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        for name, content in {**files, MARKER: ""}.items():
            raw = content.encode("utf-8") if isinstance(content, str) else content
            with open(tmp / name, "wb") as fh:
                fh.write(raw)
        if target.exists():
            old = Path(
                tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent)
            )
            os.rename(target, old / "previous")
        try:
            os.rename(tmp, target)
        except BaseException:
            if old is not None:
                os.rename(old / "previous", target)
            raise
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not (old / "previous").exists():
            shutil.rmtree(old, ignore_errors=True)
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write the folder {shown}: {exc.strerror or exc}") from None
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return [Path(shown) / name for name in files]


def save_problem(problem: Problem, path: str | os.PathLike[str]) -> None:
    """Write ``problem`` (a :class:`~hexdesign.model.problem.Problem`) as a YAML problem file.

    The file loads back unchanged: ``load_problem(path)`` equals ``problem`` but for
    ``source``. Written as :func:`write_atomic` writes.

    Examples
    --------
    >>> import tempfile, os
    >>> from hexdesign.model.loading import example_problem, load_problem
    >>> p = example_problem("demo")
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     out = os.path.join(folder, "demo.yaml")
    ...     save_problem(p, out)
    ...     load_problem(out).legs == p.legs
    True
    """
    from hexdesign.model.loading import dump_problem

    if not isinstance(problem, Problem):
        raise TypeError(f"expected a Problem, got {type(problem).__name__}")
    write_atomic(path, dump_problem(problem))
