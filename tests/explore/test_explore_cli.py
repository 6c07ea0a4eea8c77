"""``hexdesign explore``: the command line of the explorer."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any

import pytest

from hexdesign.cli import main


def test_help_lists_explore(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    assert "explore" in capsys.readouterr().out
    assert main(["explore", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--no-browser" in out and "--port" in out and "hexdesign[explore]" in out


def test_cli_module_imports_nothing_heavy() -> None:
    code = (
        "import sys, hexdesign.explore.command; "
        "heavy = [m for m in ('starlette', 'uvicorn', 'numpy', 'shapely', 'yaml') if m in sys.modules]; "
        "print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_missing_extra_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # As if starlette were not installed: importlib finds no module of that name.
    monkeypatch.setitem(sys.modules, "starlette", None)
    assert main(["explore", "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'hexdesign[explore]'" in err and "starlette" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--port", "70000"], "--port: expected 0 to 65535"),
        (["--max-sets", "0"], "--max-sets: expected a positive integer"),
        (["no-such-file.yaml"], "no-such-file.yaml"),
    ],
)
def test_bad_arguments_exit_2(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("starlette")
    assert main(["explore", "--no-browser", *args]) == 2
    assert message in capsys.readouterr().err


def test_out_must_be_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("starlette")
    file = tmp_path / "f"
    file.write_text("x")
    assert main(["explore", "--no-browser", "--out", str(file)]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_port_in_use_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("starlette")
    from hexdesign.explore.server import free_socket

    taken = free_socket("127.0.0.1")
    try:
        port = taken.getsockname()[1]
        assert main(["explore", "--no-browser", "--port", str(port)]) == 2
        assert f"cannot listen on 127.0.0.1:{port}" in capsys.readouterr().err
    finally:
        taken.close()


def test_loopback_names() -> None:
    pytest.importorskip("starlette")
    from hexdesign.explore.server import is_loopback

    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("127.0.0.2")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.4")


def _start(args: list[str], tmp_path: Path) -> tuple[subprocess.Popen[str], str]:
    env = dict(os.environ, PYTHONUNBUFFERED="1", BROWSER="false")
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexdesign", "explore", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    match = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
    if not match:
        proc.kill()
        raise AssertionError(
            f"no address printed: {line!r} {proc.stderr.read() if proc.stderr else ''}"
        )
    return proc, match.group(1)


def _get(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=10) as answer:
        return json.loads(answer.read())


def test_serves_a_problem_file_on_loopback(tmp_path: Path, examples_dir: Path) -> None:
    pytest.importorskip("starlette")
    out = tmp_path / "exports"
    proc, url = _start(
        [str(examples_dir / "merlet-pyramid.yaml"), "--no-browser", "--out", str(out)], tmp_path
    )
    try:
        state = _get(url + "api/state")
        assert state["source"].endswith("merlet-pyramid.yaml")
        assert "joints" in state["problem"]
        body = json.dumps({"problem": state["problem"]}).encode()
        request = urllib.request.Request(
            url + "api/export/yaml", data=body, headers={"Content-Type": "application/json"}
        )
        with urllib.request.urlopen(request, timeout=30) as answer:
            assert answer.status == 200
        assert (out / "problem.yaml").is_file()
        assert sorted(p.name for p in tmp_path.iterdir()) == ["exports"]  # nothing else written
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
    assert code == 0


def test_other_host_warns(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("starlette")
    # 192.0.2.1 (TEST-NET-1) is no address of this machine: the warning is printed
    # before the bind fails, and nothing is exposed.
    assert main(["explore", "--no-browser", "--host", "192.0.2.1"]) == 2
    err = capsys.readouterr().err
    assert "warning: listening on 192.0.2.1" in err and "cannot listen on 192.0.2.1" in err


def test_opens_the_browser(tmp_path: Path) -> None:
    """Without --no-browser the page is opened with the webbrowser module ($BROWSER here)."""
    pytest.importorskip("starlette")
    record = tmp_path / "opened.txt"
    script = tmp_path / "browser.py"
    script.write_text(
        f"import sys, pathlib; pathlib.Path({str(record)!r}).write_text(sys.argv[1])\n"
    )
    env = dict(os.environ, PYTHONUNBUFFERED="1", BROWSER=f"{sys.executable} {script} %s")
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexdesign", "explore", "--out", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None
        url = re.search(r"(http://127\.0\.0\.1:\d+/)", proc.stdout.readline())
        assert url is not None
        for _ in range(200):
            if record.exists() and record.read_text():
                break
            time.sleep(0.05)
        assert record.read_text() == url.group(1)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=15)
