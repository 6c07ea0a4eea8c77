"""Hostile and broken input through the command line: exit 2, one screen, nothing written.

Every file of ``tests/bad/`` (expectations in ``tests/bad/EXPECTED.yaml``) and a set of
files made here -- huge, binary, nested, unreadable, empty, a directory -- go through
``hexdesign.cli.main([...])`` in-process for every subcommand that reads a problem, and
through the installed console script for a few. Each must give exit code 2 and a
message of at most ten lines that names the file and the place (line or key path),
with no traceback unless ``--debug``; and no output file may appear.

Also here: problems too large to compute are refused up front with the number they
exceed, and output files are written atomically (``outputs.files.write_atomic``).
"""

from __future__ import annotations

import builtins
import os
import random
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

import hexdesign
from hexdesign import regions
from hexdesign.cli import main
from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.model.loading import MAX_DEPTH, MAX_FILE_BYTES
from hexdesign.outputs import files as output

TESTS = Path(__file__).parents[1]
BAD = TESTS / "bad"
EXPECTED: dict[str, dict[str, Any]] = yaml.safe_load((BAD / "EXPECTED.yaml").read_text())
EXAMPLES = TESTS.parent / "src" / "hexdesign" / "examples"
DEMO = EXAMPLES / "demo.yaml"

MAX_LINES = 10  # "one screen"

VALID = (
    "legs:\n"
    "  - {alpha: 0, beta: 40, rho_min: 20, rho_max: 40}\n"
    "  - {alpha: 120, beta: 160, rho_min: 20, rho_max: 40}\n"
    "  - {alpha: 240, beta: 280, rho_min: 20, rho_max: 40}\n"
    "trajectories:\n"
    "  - path: [[0, 0, 30], [3, 2, 31]]\n"
)


def _commands(problem: Path | str, out: Path) -> dict[str, list[str]]:
    """Every subcommand that reads a problem file, with every output it can write under ``out``."""
    p = str(problem)
    return {
        "region": ["region", p, "--geojson", str(out / "r.geojson"), "--plot", str(out / "r.png")],
        "region-bounds": ["region", p, "--bounds", "--json", "--geojson", str(out / "b.geojson")],
        "check": ["check", p, "--R1", "20", "--r1", "10"],
        "figure3": ["figure3", p, "--out", str(out / "f3.png")],
        "design": ["design", p, "--json"],
        "report": ["report", p, "--out", str(out / "report")],
        "optimize": [
            "optimize",
            p,
            "--criterion",
            "dexterity",
            "--plot",
            str(out / "o.png"),
            "--geojson",
            str(out / "o.geojson"),
        ],
    }


def _run(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _assert_refused(code: int, out: str, err: str, name: str, *, debug: bool = False) -> None:
    assert code == 2, (code, err)
    assert name in err, err
    lines = err.strip().splitlines()
    if debug:
        assert "Traceback (most recent call last)" in err, err
        lines = lines[-1:]  # the message after the traceback
    else:
        assert "Traceback" not in err, err
    assert lines and lines[-1].startswith("hexdesign: error: "), err
    assert 1 <= len(lines) <= MAX_LINES, err
    assert all(len(line) <= 1000 for line in lines)
    assert "\x1b" not in err
    assert out == ""


# ---------------------------------------------------------------- the bad-input corpus


def test_every_bad_file_has_an_expectation():
    assert {p.name for p in BAD.iterdir() if p.name != "EXPECTED.yaml"} == set(EXPECTED)


@pytest.mark.parametrize("command", list(_commands("x", Path())))
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_file_exit_2_one_screen_names_the_place_writes_nothing(tmp_path, capsys, name, command):
    expected = EXPECTED[name]
    argv = _commands(BAD / name, tmp_path)[command]
    code, out, err = _run(capsys, argv)
    _assert_refused(code, out, err, name)
    if expected["line"] is not None:
        assert re.search(rf"{re.escape(name)}:{expected['line']}(:\d+)?: ", err), err
    if expected["location"]:
        assert f": {expected['location']}: " in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_file_with_debug_shows_the_traceback(tmp_path, capsys, name):
    code, out, err = _run(capsys, ["--debug", *_commands(BAD / name, tmp_path)["region"]])
    _assert_refused(code, out, err, name, debug=True)
    assert "ProblemError" in err
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- files made here


def _huge(tmp_path: Path) -> Path:
    """A 50 MB file: a valid problem followed by comment lines."""
    path = tmp_path / "huge.yaml"
    line = "# " + "x" * 97 + "\n"
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(VALID)
        stream.write(line * (50 * 10**6 // len(line)))
    assert path.stat().st_size > 49 * 10**6
    return path


def _garbage(tmp_path: Path, *, nul: bool) -> Path:
    rng = random.Random(1995)
    data = bytes(rng.randrange(256) for _ in range(4096))
    if not nul:
        data = data.replace(b"\0", b"\xff")
    path = tmp_path / ("garbage.bin" if nul else "garbage-no-nul.yaml")
    path.write_bytes(data)
    return path


HOSTILE = {
    # name: (make the file in a directory, what the message must say)
    "huge": (_huge, f"expected a file of at most {MAX_FILE_BYTES // 2**20} MiB, got 47.7 MiB"),
    "directory": (lambda d: _mkdir(d / "problem.yaml"), "expected a problem file, got a directory"),
    "missing": (lambda d: d / "absent.yaml", "no such file"),
    "binary-garbage": (lambda d: _garbage(d, nul=True), "expected a UTF-8 text file"),
    "garbage-without-nul": (
        lambda d: _garbage(d, nul=False),
        "expected a UTF-8 text file, got the byte",
    ),
    "nul-bytes": (
        lambda d: _write(d / "nul.yaml", VALID.encode().replace(b"alpha: 120", b"alpha: \0")),
        "a NUL byte at offset",
    ),
    "png": (lambda d: _write(d / "image.yaml", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR"), "binary data"),
    "utf-16": (
        lambda d: _write(d / "utf16.yaml", VALID.encode("utf-16")),
        "expected a UTF-8 text file",
    ),
    "nested-lists": (
        lambda d: _write(d / "lists.yaml", b"[" * 100_000 + b"]" * 100_000),
        f"nested at most {MAX_DEPTH} deep",
    ),
    "nested-mappings": (
        lambda d: _write(
            d / "maps.yaml",
            b"".join(b"  " * i + b"a:\n" for i in range(200)) + b"  " * 200 + b"1\n",
        ),
        f"nested at most {MAX_DEPTH} deep",
    ),
    "nested-flow-junk": (
        lambda d: _write(d / "junk.yaml", b"{a: [{b: [" * 5000 + b"]}]}" * 5000),
        f"nested at most {MAX_DEPTH} deep",
    ),
    "alias-bomb": (
        lambda d: _write(
            d / "bomb.yaml",
            b"a: &a [x, x]\n"
            + b"".join(
                b"%c: &%c [*%c, *%c]\n" % (98 + i, 98 + i, 97 + i, 97 + i) for i in range(20)
            ),
        ),
        "with aliases expanded, got more (an alias bomb?)",
    ),
    "empty": (
        lambda d: _write(d / "empty.yaml", b""),
        "expected a mapping at the top level, got an empty document",
    ),
    "blank": (
        lambda d: _write(d / "blank.yaml", b"\n\n   \n# only a comment\n"),
        "got an empty document",
    ),
    "bom-only": (lambda d: _write(d / "bom.yaml", "\ufeff".encode()), "got an empty document"),
    "scalar": (
        lambda d: _write(d / "scalar.yaml", b"hello\n"),
        "expected a mapping at the top level, got string 'hello'",
    ),
    "long-line": (
        lambda d: _write(d / "long.yaml", b"legs: " + b"q" * 2_000_000 + b"\n"),
        "legs: expected a list",
    ),
    "long-unknown-key": (
        lambda d: _write(d / "key.yaml", b"? " + b"k" * 100_000 + b"\n: 1\n" + VALID.encode()),
        "unknown key 'kkkk",
    ),
    "key-with-newlines": (
        lambda d: _write(
            d / "newlines.yaml",
            b'"a\\nb\\nc\\nd\\ne\\nf\\ng\\nh\\ni\\nj\\nk\\nl": 1\n' + VALID.encode(),
        ),
        "unknown key 'a\\nb",
    ),
    "key-with-terminal-escapes": (
        lambda d: _write(d / "escape.yaml", b'"\\e[2J\\e[31mred": 1\n' + VALID.encode()),
        "unknown key '\\x1b[2J",
    ),
    "value-long-string": (
        lambda d: _write(d / "euler.yaml", b"euler: " + b"Z" * 100_000 + b"\n" + VALID.encode()),
        "euler: expected 3 axes",
    ),
    "long-tag": (
        lambda d: _write(d / "tag.yaml", b"legs: !" + b"t" * 100_000 + b" 1\n"),
        "could not determine a constructor",
    ),
}


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _mkdir(path: Path) -> Path:
    path.mkdir()
    return path


@pytest.mark.parametrize("case", list(HOSTILE))
def test_hostile_file(tmp_path, capsys, case):
    make, message = HOSTILE[case]
    inputs, outputs = tmp_path / "in", tmp_path / "out"
    inputs.mkdir()
    outputs.mkdir()
    path = make(inputs)
    for command, argv in _commands(path, outputs).items():
        code, out, err = _run(capsys, argv)
        _assert_refused(code, out, err, path.name)
        assert message in err, (command, err)
        assert list(outputs.iterdir()) == [], command


def test_hostile_file_with_debug_has_a_traceback(tmp_path, capsys):
    path = _garbage(tmp_path, nul=True)
    code, out, err = _run(capsys, ["--debug", "region", str(path)])
    _assert_refused(code, out, err, path.name, debug=True)


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads a mode-000 file"
)
def test_unreadable_file(tmp_path, capsys):
    path = _write(tmp_path / "secret.yaml", VALID.encode())
    path.chmod(0)
    try:
        code, out, err = _run(
            capsys, ["region", str(path), "--geojson", str(tmp_path / "r.geojson")]
        )
    finally:
        path.chmod(0o600)
    _assert_refused(code, out, err, "secret.yaml")
    assert "cannot read the file: Permission denied" in err
    assert not (tmp_path / "r.geojson").exists()


def test_unreadable_file_even_for_root(tmp_path, capsys, monkeypatch):
    # chmod does not stop root: make open() itself refuse, as the kernel would.
    path = _write(tmp_path / "secret.yaml", VALID.encode())
    real_open = builtins.open

    def refuse(file: Any, *args: Any, **kwargs: Any) -> Any:
        if str(file) == str(path):
            raise PermissionError(13, "Permission denied")
        return real_open(file, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", refuse)
    code, out, err = _run(capsys, ["region", str(path), "--geojson", str(tmp_path / "r.geojson")])
    _assert_refused(code, out, err, "secret.yaml")
    assert "cannot read the file: Permission denied" in err
    assert not (tmp_path / "r.geojson").exists()


def test_a_file_name_with_control_characters_stays_on_one_line(tmp_path, capsys):
    # The message quotes the file name as given: its newlines and escapes are shown escaped.
    path = _write(tmp_path / "a\nb\x1b[2J.yaml", b"legs: 3\n")
    code, out, err = _run(capsys, ["region", str(path)])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "\x1b" not in err
    assert "a\\nb\\x1b[2J.yaml" in err and "legs: expected a list" in err


def test_an_internal_error_is_one_screen_too(capsys, monkeypatch):
    def boom(*args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("x" * 100_000 + "\n" * 50 + "y")

    monkeypatch.setattr(regions, "allowable_region", boom)
    code, out, err = _run(capsys, ["region", str(DEMO)])
    assert code == 3 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) <= MAX_LINES and all(len(line) <= 1000 for line in lines)
    assert "internal error: RuntimeError" in lines[0] and "Traceback" not in err
    code, _, err = _run(capsys, ["--debug", "region", str(DEMO)])
    assert code == 3 and "Traceback" in err


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_endless_device_is_read_only_up_to_the_limit(capsys):
    code, out, err = _run(capsys, ["region", "/dev/zero"])
    _assert_refused(code, out, err, "/dev/zero")
    assert "binary data" in err or "at most" in err


def test_the_problem_file_itself_is_valid(tmp_path, capsys):
    # The hostile files above are hostile only by what was added to VALID.
    path = _write(tmp_path / "valid.yaml", VALID.encode())
    code, out, _ = _run(capsys, ["region", str(path), "--json"])
    assert code == 0 and '"empty": false' in out


# ---------------------------------------------------------------- the console script, in a subprocess


def _console_script() -> str:
    exe = Path(sys.executable).parent / "hexdesign"
    found = str(exe) if exe.exists() else shutil.which("hexdesign")
    if not found:
        pytest.skip("console script not installed")
    return found


@pytest.mark.parametrize(
    ("make", "debug"),
    [
        (lambda d: BAD / "rho_min_ge_max.yaml", False),
        (lambda d: BAD / "tab_indentation.yaml", True),
        (lambda d: BAD / "alias_bomb.yaml", False),
        (_huge, False),
        (lambda d: _mkdir(d / "dir.yaml"), False),
        (lambda d: _garbage(d, nul=True), False),
        (lambda d: _write(d / "escape.yaml", b'"\\e[2J\\e[31mred": 1\n' + VALID.encode()), False),
    ],
    ids=[
        "rho_min_ge_max",
        "tab-debug",
        "alias-bomb",
        "huge",
        "directory",
        "garbage",
        "terminal-escape",
    ],
)
def test_console_script(tmp_path, make, debug):
    exe = _console_script()
    inputs, outputs = tmp_path / "in", tmp_path / "out"
    inputs.mkdir()
    outputs.mkdir()
    path = make(inputs)
    argv = [exe, *(["--debug"] if debug else []), "region", str(path)]
    argv += ["--geojson", str(outputs / "r.geojson"), "--plot", str(outputs / "r.png")]
    res = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    _assert_refused(res.returncode, res.stdout, res.stderr, path.name, debug=debug)
    assert list(outputs.iterdir()) == []


# ---------------------------------------------------------------- limits


def _many_points_file(tmp_path: Path, n_legs: int, n_points: int) -> Path:
    legs = "".join(
        f"  - {{alpha: {360.0 * i / n_legs:.6g}, beta: {360.0 * i / n_legs + 20:.6g}, rho_min: 20, rho_max: 40}}\n"
        for i in range(n_legs)
    )
    points = ", ".join(f"[{(k % 7) * 0.5:g}, {(k % 5) * 0.5:g}, 30]" for k in range(n_points))
    path = tmp_path / "many.yaml"
    path.write_text(f"legs:\n{legs}trajectories:\n  - path: [{points}]\n", encoding="utf-8")
    return path


def test_too_large_a_problem_file_is_refused_with_the_number_it_exceeds(tmp_path, capsys):
    # 100 legs x (2 x 15,000 - 1) sets is over the default limit, MAX_SETS = 2,000,000,
    # in a file well within the loader's limits (60,000 path values).
    path = _many_points_file(tmp_path, 100, 15_000)
    assert 100 * (2 * 15_000 - 1) > regions.MAX_SETS
    out = tmp_path / "out"
    out.mkdir()
    for argv in (
        ["region", str(path), "--geojson", str(out / "r.geojson"), "--plot", str(out / "r.png")],
        ["design", str(path)],
        ["report", str(path), "--out", str(out / "report")],
    ):
        code, stdout, err = _run(capsys, argv)
        _assert_refused(code, stdout, err, "many.yaml")
        assert "2999900 sets exceeds the limit of 2000000" in err, err
        assert list(out.iterdir()) == []


def test_the_set_limit_is_read_at_each_call(tmp_path, capsys, monkeypatch):
    # Setting hexdesign.regions.MAX_SETS takes effect (it used to be bound as the
    # default argument when the module was imported).
    path = _many_points_file(tmp_path, 6, 30)
    monkeypatch.setattr(regions, "MAX_SETS", 300)
    code, out, err = _run(capsys, ["region", str(path), "--geojson", str(tmp_path / "r.geojson")])
    _assert_refused(code, out, err, "many.yaml")
    assert "6 legs x 59 path points and segments = 354 sets exceeds the limit of 300" in err
    assert not (tmp_path / "r.geojson").exists()
    problem = hexdesign.load_problem(path)
    with pytest.raises(ProblemTooLargeError, match="354 sets exceeds the limit of 300"):
        hexdesign.allowable_region(problem)
    assert hexdesign.allowable_region(problem, max_sets=354).window is not None
    monkeypatch.setattr(regions, "MAX_SETS", 354)
    assert hexdesign.allowable_region(problem).window is not None


# ---------------------------------------------------------------- atomic output


class _Failing:
    """A file object that writes half of the data, then fails as a full disk would."""

    def __init__(self, stream: Any, error: BaseException) -> None:
        self.stream, self.error = stream, error

    def __enter__(self) -> _Failing:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stream.close()

    def write(self, data: Any) -> int:
        self.stream.write(data[: len(data) // 2])
        self.stream.flush()
        raise self.error


def _fail_mid_write(monkeypatch: pytest.MonkeyPatch, error: BaseException, seen: list[str]) -> None:
    """Make ``outputs.files.write_atomic`` fail in the middle of writing, after the temporary file exists."""
    real_fdopen = os.fdopen

    def fdopen(fd: int, *args: Any, **kwargs: Any) -> Any:
        stream = real_fdopen(fd, *args, **kwargs)
        seen.append(os.readlink(f"/proc/self/fd/{fd}") if Path("/proc/self/fd").exists() else "?")
        return _Failing(stream, error)

    # Only output.py's view of os changes: a namespace with its own fdopen.
    patched = type(sys)("os")
    patched.__dict__.update(os.__dict__)
    patched.fdopen = fdopen  # type: ignore[attr-defined]
    monkeypatch.setattr(output, "os", patched)


@pytest.mark.parametrize("error", [OSError(28, "No space left on device"), KeyboardInterrupt()])
@pytest.mark.parametrize("existing", [False, True])
def test_a_write_failing_midway_leaves_no_partial_target_and_no_temporary(
    tmp_path, monkeypatch, error, existing
):
    target = tmp_path / "regions.geojson"
    if existing:
        target.write_text("the previous result\n")
    seen: list[str] = []
    _fail_mid_write(monkeypatch, error, seen)
    with pytest.raises(type(error)):
        output.write_atomic(target, "x" * 100_000)
    assert seen, "the temporary file was never created"
    if existing:
        assert target.read_text() == "the previous result\n"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["regions.geojson"]
    else:
        assert list(tmp_path.iterdir()) == []


def test_a_failing_rename_leaves_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "r.png"
    target.write_bytes(b"old")

    def replace(src: Any, dst: Any) -> None:
        assert Path(src).exists() and Path(src).read_bytes() == b"new" * 1000
        raise OSError(18, "Invalid cross-device link")

    patched = type(sys)("os")
    patched.__dict__.update(os.__dict__)
    patched.replace = replace  # type: ignore[attr-defined]
    monkeypatch.setattr(output, "os", patched)
    with pytest.raises(OSError, match="cross-device"):
        output.write_atomic(target, b"new" * 1000)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["r.png"]


def test_the_cli_reports_a_failing_write_and_leaves_the_old_file(tmp_path, capsys, monkeypatch):
    target = tmp_path / "r.geojson"
    target.write_text("old\n")
    _fail_mid_write(monkeypatch, OSError(28, "No space left on device"), [])
    code, _, err = _run(capsys, ["region", str(DEMO), "--geojson", str(target)])
    assert code == 2, err
    assert "No space left on device" in err and "Traceback" not in err
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r.geojson"]


def test_a_successful_write_replaces_the_target_with_plain_permissions(tmp_path):
    target = tmp_path / "r.geojson"
    target.write_text("old\n")
    output.write_atomic(target, "new\n")
    assert target.read_text() == "new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r.geojson"]
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
