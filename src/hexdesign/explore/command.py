"""Subcommand ``explore`` of the ``hexdesign`` command: the design explorer (a local web page).

Registered through ``hexdesign.cli.COMMAND_MODULES`` (the explorer sits above the CLI, so its command lives here); nothing heavy is imported at module
level (``hexdesign --help`` stays fast): the web server (the optional extra
``hexdesign[explore]``) is imported by the handler. Exit codes follow
:mod:`hexdesign.cli`: 0 when the server was stopped (Ctrl-C), 2 bad input, a
missing extra, or an address that cannot be bound.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hexdesign.cli.common import EXIT_OK, EXIT_USAGE, UsageError

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``explore`` subcommand."""
    e = subparsers.add_parser(
        "explore",
        help="the design explorer: a local web page where the region follows your edits",
        description="Start the design explorer, a local web page drawing the allowable region "
        "of PROBLEM (default: the built-in demo) and redrawing it as you edit strokes, joint "
        "limits, trajectories, the tolerance and the constraint kinds; click a design to check "
        "it. Needs the optional extra: pip install 'hexdesign[explore]'. Stop it with Ctrl-C.",
    )
    e.add_argument("problem", nargs="?", help="problem file (YAML or JSON); default the demo")
    e.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1, this machine only)",
    )
    e.add_argument("--port", type=int, default=0, help="port (default: a free one)")
    e.add_argument("--no-browser", action="store_true", help="do not open a web browser")
    e.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="the only folder exports are written to (default: a new temporary folder)",
    )
    e.add_argument(
        "--max-sets",
        type=int,
        default=None,
        help="refuse edits giving more than this many legs x (path points + segments) "
        "(default 20000)",
    )
    e.set_defaults(handler=_cmd_explore)


def _cmd_explore(args: argparse.Namespace) -> int:
    from hexdesign.explore import EXTRA_HINT, missing_dependencies

    missing = missing_dependencies()
    if missing:
        print(
            f"hexdesign: error: explore needs {' and '.join(missing)}, which are not installed: "
            f"{EXTRA_HINT}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if not 0 <= args.port <= 65535:
        raise UsageError(f"--port: expected 0 to 65535, got {args.port}")
    if args.max_sets is not None and args.max_sets < 1:
        raise UsageError(f"--max-sets: expected a positive integer, got {args.max_sets}")
    out = _out_dir(args.out)
    from hexdesign.model.loading import example_problem, load_problem

    problem = example_problem("demo") if args.problem is None else load_problem(args.problem)

    from hexdesign.explore.compute import DEFAULT_MAX_SETS
    from hexdesign.explore.server import create_app, free_socket, is_loopback, serve

    local = is_loopback(args.host)
    if not local:
        print(
            f"hexdesign explore: warning: listening on {args.host}: anyone who can reach this "
            "machine can use the explorer and write into its output folder",
            file=sys.stderr,
        )
    try:
        sock = free_socket(args.host, args.port)
    except OSError as exc:
        raise UsageError(
            f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}"
        ) from None
    if out is None:
        import tempfile

        out = Path(tempfile.mkdtemp(prefix="hexdesign-explore-"))
    # Answer only to this machine's names when local (a guard against DNS rebinding);
    # not for IPv6 literals, which Starlette's host check cannot parse ("[::1]:port").
    hosts = ["127.0.0.1", "localhost"] if ":" not in args.host else None
    app = create_app(
        problem,
        out,
        max_sets=args.max_sets or DEFAULT_MAX_SETS,
        allowed_hosts=hosts if local else None,
    )

    def ready(url: str) -> None:
        print(f"hexdesign explore: {url}  (exports go to {out}; Ctrl-C stops)", flush=True)

    try:
        serve(app, sock, open_browser=not args.no_browser, ready=ready)
    except KeyboardInterrupt:
        pass
    finally:
        sock.close()
    return EXIT_OK


def _out_dir(path: str | None) -> Path | None:
    if path is None:
        return None
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    return out
