"""Outputs that never clobber (issue 15): devices, FIFOs and symlinks in a scratch
folder (never the real /dev), errors that name the user's path, folders whole."""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest

from hexdesign.outputs.files import (
    MARKER,
    OutputError,
    check_output_dir,
    check_output_file,
    write_atomic,
    write_directory,
)


def test_regular_file_written_whole_keeps_its_mode(tmp_path: Path) -> None:
    out = tmp_path / "a.json"
    out.write_text("old")
    out.chmod(0o640)
    write_atomic(out, "new")
    assert out.read_text() == "new"
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    assert os.listdir(tmp_path) == ["a.json"]  # no temporary left


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
def test_character_device_is_written_through_not_replaced(tmp_path: Path) -> None:
    node = tmp_path / "null"
    os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # /dev/null's numbers, in tmp
    write_atomic(node, "{}\n")
    assert stat.S_ISCHR(os.lstat(node).st_mode)  # still the device
    assert os.listdir(tmp_path) == ["null"]


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
def test_full_device_error_names_the_path(tmp_path: Path) -> None:
    node = tmp_path / "full"
    os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 7))  # /dev/full's numbers
    with pytest.raises(OutputError, match=rf"^cannot write {node}: No space left on device$"):
        write_atomic(node, "x" * 10000)
    assert stat.S_ISCHR(os.lstat(node).st_mode)
    assert os.listdir(tmp_path) == ["full"]


def test_fifo_is_written_through(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    write_atomic(fifo, b"through the pipe")
    reader.join(timeout=10)
    assert got == [b"through the pipe"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_symlink_is_followed_and_stays_a_link(tmp_path: Path) -> None:
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_atomic(link, "new")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "new"


def test_dangling_symlink_creates_its_target(tmp_path: Path) -> None:
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "made.json")
    write_atomic(link, "x")
    assert link.is_symlink() and (tmp_path / "made.json").read_text() == "x"


def test_directory_and_parent_file_are_refused_by_the_given_name(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match=rf"^cannot write {tmp_path}: it is a directory$"):
        write_atomic(tmp_path, "x")
    file = tmp_path / "f.txt"
    file.write_text("keep")
    with pytest.raises(OutputError, match=rf"{file} is a file, not a directory"):
        write_atomic(file / "out.json", "x")
    with pytest.raises(OutputError, match="does not exist"):
        check_output_file(tmp_path / "missing" / "out.json")
    assert file.read_text() == "keep"


def test_system_error_never_names_a_temporary() -> None:
    with pytest.raises(OutputError) as info:
        write_atomic("/proc/version", "x")  # /proc refuses new files: the temporary fails
    assert str(info.value).startswith("cannot write /proc/version: ")
    assert ".tmp" not in str(info.value)


def test_write_directory_replaces_an_earlier_run_whole(tmp_path: Path) -> None:
    out = tmp_path / "report"
    write_directory(out, {"a.txt": "1", "stale.txt": "old"})
    written = write_directory(out, {"a.txt": "2", "b.txt": b"3"})
    assert written == [out / "a.txt", out / "b.txt"]
    assert sorted(os.listdir(out)) == sorted([MARKER, "a.txt", "b.txt"])  # stale.txt gone
    assert (out / "a.txt").read_text() == "2"
    assert sorted(os.listdir(tmp_path)) == ["report"]  # no temporary sibling left


def test_write_directory_refuses_a_folder_of_other_files(tmp_path: Path) -> None:
    (tmp_path / "problem.yaml").write_text("keep")
    with pytest.raises(OutputError, match=r"files that hexdesign did not write \(problem.yaml\)"):
        write_directory(tmp_path, {"report.html": "x"})
    assert os.listdir(tmp_path) == ["problem.yaml"]
    check_output_dir(tmp_path, accept=lambda name: name.endswith(".yaml"))


def test_write_directory_accepts_an_empty_folder_and_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    write_directory(tmp_path / "empty", {"x": "1"})
    assert (tmp_path / "empty" / "x").read_text() == "1"
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match="exists and is not a directory"):
        write_directory(tmp_path / "file", {"x": "1"})


def test_write_directory_failure_keeps_the_old_folder(tmp_path: Path) -> None:
    out = tmp_path / "r"
    write_directory(out, {"a.txt": "1"})
    with pytest.raises(ValueError, match="plain file names"):
        write_directory(out, {"../escape": "x"})
    assert (out / "a.txt").read_text() == "1"
