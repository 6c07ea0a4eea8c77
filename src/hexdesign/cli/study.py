"""Subcommands ``study`` and ``synthesize`` of the ``hexdesign`` command.

Registered through ``cli._COMMAND_MODULES``; nothing heavy is imported at module
level (``hexdesign --help`` stays fast). They need the optional dependencies
``pip install 'hexdesign[study]'``; without them they exit 2 saying so.

* ``study``: 0 the table (and the report) was written, also when some variants
  failed (their rows say why); 2 bad input (nothing written); 130 interrupted
  (what finished is kept: rerun the same command to resume).
* ``synthesize``: 0 a best variant was found, 1 no variant is feasible, 2 bad
  input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hexdesign.cli.common import EXIT_INVALID, EXIT_OK, UsageError

__all__ = ["register"]

EXIT_INTERRUPTED = 130

_EXTRA = "pip install 'hexdesign[study]'"


def register(subparsers: Any) -> None:
    """Add the ``study`` and ``synthesize`` subcommands."""
    s = subparsers.add_parser(
        "study",
        help="run a design study (a sweep of variants) on all cores or a Dask cluster",
        description="Evaluate every variant of a study file (regions, deepest design, "
        "criteria) and write DIR/results.parquet, DIR/results.csv, heat maps, a Pareto "
        "front and DIR/report.html. Rows are appended as variants finish; rerunning the "
        "same command resumes an interrupted study. See docs/studies.md.",
    )
    s.add_argument("study", help="study file (YAML)")
    _common(s)
    s.add_argument("--no-report", action="store_true", help="write the table only")
    s.set_defaults(handler=_cmd_study)

    y = subparsers.add_parser(
        "synthesize",
        help="search a study's parameters for the variant of largest tolerance",
        description="Run the study (or resume it), then search its parameters within their "
        "bounds by differential evolution on the same executor, for the largest tolerance "
        "(or, with a criterion in the study, the best criterion at a tolerance of at least "
        "--min-tolerance). Writes DIR/synthesis.json, DIR/best-problem.yaml and the best "
        "robot's design report in DIR/best-report/. Exit 1: no feasible variant.",
    )
    y.add_argument("study", help="study file (YAML)")
    _common(y)
    y.add_argument(
        "--min-tolerance", type=float, default=0.0, help="least tolerance, with a criterion"
    )
    y.add_argument("--maxiter", type=int, default=30, help="generations (default 30)")
    y.add_argument("--popsize", type=int, default=8, help="population per parameter (default 8)")
    y.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    y.set_defaults(handler=_cmd_synthesize)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:8786",
        default=None,
        help="run on this Dask distributed scheduler instead of local processes",
    )
    p.add_argument("--chunk", type=int, default=None, help="variants per task (default: automatic)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def _require(*modules: str) -> None:
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise UsageError(
            f"this command needs the optional dependencies of hexdesign's 'study' extra"
            f" (missing: {', '.join(missing)}): {_EXTRA}"
        )


def _check_args(args: argparse.Namespace) -> None:
    _require("pandas", "pyarrow", *(() if args.no_report else ("jinja2",)))
    if args.scheduler is not None:
        _require("distributed")
        if args.workers is not None:
            raise UsageError(
                "--workers and --scheduler: give one (the cluster has its own workers)"
            )
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.chunk is not None and args.chunk < 1:
        raise UsageError(f"--chunk: expected an integer >= 1, got {args.chunk}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    probe = out.resolve().parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise UsageError(f"--out {out}: {probe} is not a directory")


@contextmanager
def _executor(args: argparse.Namespace) -> Iterator[Any]:
    """None (the local pool), or a Dask client of ``--scheduler``, closed afterwards."""
    if args.scheduler is None:
        yield None
        return
    import dask.config
    from distributed import Client

    # Dask's own connect timeout (distributed.comm.timeouts.connect, 30 s by default)
    timeout = dask.config.get("distributed.comm.timeouts.connect")
    try:
        client = Client(args.scheduler, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise UsageError(f"--scheduler {args.scheduler}: cannot connect: {exc}") from None
    try:
        yield client
    finally:
        client.close()


@contextmanager
def _progress(description: str) -> Iterator[Callable[[int, int], None] | None]:
    """A rich progress bar with an ETA on stderr, when stderr is a terminal."""
    if not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("variants"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task(description, total=None)
        first: list[int] = []

        def advance(done: int, total: int) -> None:
            if not first:
                first.append(done)  # resumed rows do not count for the ETA
                bar.update(task, total=total - done, completed=0)
            else:
                bar.update(task, completed=done - first[0])

        yield advance


def _summary(frame: Any) -> dict[str, Any]:
    counts = {str(k): int(v) for k, v in frame["status"].value_counts().items()}
    out: dict[str, Any] = {"variants": len(frame), "status": counts}
    designs = frame[frame["status"] == "ok"]
    if len(designs):
        best = designs.loc[designs["tolerance"].idxmax()]
        out["best"] = {k: _plain(v) for k, v in best.items()}
    return out


def _plain(value: Any) -> Any:
    import math

    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _print_summary(summary: dict[str, Any], names: tuple[str, ...]) -> None:
    status = ", ".join(f"{n} {k}" for k, n in sorted(summary["status"].items()))
    print(f"{summary['variants']} variants: {status}")
    best = summary.get("best")
    if best is None:
        print("no variant has a design")
        return
    params = ", ".join(
        f"{n} = {best[n]:.6g}" if isinstance(best[n], float) else f"{n} = {best[n]}" for n in names
    )
    print(
        f"largest tolerance: variant {best['variant']} ({params or 'the base problem'}): "
        f"tolerance {best['tolerance']:.4g} at R1 = {best['R1']:.6g}, r1 = {best['r1']:.6g}"
    )


def _run_study(args: argparse.Namespace, the_study: Any, client: Any) -> Any:
    from hexdesign.studies import study

    with _progress(f"study {Path(args.study).name}") as progress:
        return study(
            the_study,
            out=args.out,
            executor=client,
            workers=args.workers,
            chunk_size=args.chunk,
            progress=progress,
        )


def _cmd_study(args: argparse.Namespace) -> int:
    _check_args(args)
    from hexdesign.studies import load_study

    the_study = load_study(args.study)
    out = Path(args.out)
    try:
        with _executor(args) as client:
            frame = _run_study(args, the_study, client)
    except KeyboardInterrupt:
        print(
            f"hexdesign: interrupted; the finished variants are in {out}: rerun the same"
            " command to resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    written = [out / "results.parquet", out / "results.csv"]
    if not args.no_report:
        from hexdesign.studies.report import write_study_report

        written += write_study_report(frame, the_study, out)
    summary = _summary(frame)
    summary["files"] = [str(p) for p in written]
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
    else:
        _print_summary(summary, the_study.parameter_names)
        print(f"wrote {', '.join(str(p) for p in written)}")
    return EXIT_OK


def _cmd_synthesize(args: argparse.Namespace) -> int:
    args.no_report = False
    _check_args(args)
    if not (args.min_tolerance >= 0):
        raise UsageError(f"--min-tolerance: expected a length >= 0, got {args.min_tolerance}")
    if args.maxiter < 1 or args.popsize < 1:
        raise UsageError("--maxiter and --popsize: expected integers >= 1")
    from hexdesign.studies import load_study, synthesize

    the_study = load_study(args.study)
    if not the_study.parameters and not the_study.actuators:
        raise UsageError(f"{args.study}: the study varies nothing: nothing to synthesize")
    out = Path(args.out)
    try:
        with _executor(args) as client:
            frame = _run_study(args, the_study, client)
            result = synthesize(
                the_study,
                min_tolerance=args.min_tolerance,
                executor=client,
                workers=args.workers,
                baseline=frame,
                maxiter=args.maxiter,
                popsize=args.popsize,
                seed=args.seed,
            )
    except KeyboardInterrupt:
        print(
            f"hexdesign: interrupted; the study's finished variants are in {out}", file=sys.stderr
        )
        return EXIT_INTERRUPTED
    written = _write_synthesis(result, out)
    if args.json:
        print(json.dumps({**result.to_dict(), "files": [str(p) for p in written]}, indent=2))
    else:
        _print_synthesis(result, the_study)
        print(f"wrote {', '.join(str(p) for p in written)}")
    return EXIT_OK if result.found else EXIT_INVALID


def _write_synthesis(result: Any, out: Path) -> list[Path]:
    import yaml

    import hexdesign

    out.mkdir(parents=True, exist_ok=True)
    written = [out / "synthesis.json"]
    _write_atomic(written[0], json.dumps(result.to_dict(), indent=2) + "\n")
    if result.problem is not None:
        path = out / "best-problem.yaml"
        _write_atomic(
            path, yaml.safe_dump(hexdesign.problem_to_dict(result.problem), sort_keys=False)
        )
        written.append(path)
    if result.found:
        import matplotlib

        matplotlib.use("Agg")
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            report = hexdesign.make_report(result.problem)
        files = hexdesign.write_report(report, out / "best-report")
        written.append(files[0])
    return written


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary name beside ``path``, then rename it (whole or absent)."""
    import os

    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _print_synthesis(result: Any, the_study: Any) -> None:
    params = ", ".join(
        f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}"
        for k, v in result.variant.items()
    )
    row = result.row
    if not result.found:
        print(f"no feasible variant found ({result.evaluations} evaluated): best tried {params}")
        return
    print(f"best variant: {params}")
    print(
        f"  deepest design R1 = {row['R1']:.6g}, r1 = {row['r1']:.6g}, tolerance {row['tolerance']:.4g}"
        + (f", {the_study.criterion.name} {row['criterion']:.4g}" if the_study.criterion else "")
    )
    what = the_study.criterion.name if the_study.criterion else "tolerance"
    if result.baseline is not None:
        import math

        margin = "n/a" if math.isnan(result.margin) else f"{result.margin:+.4g}"
        print(
            f"  margin over the best study variant (variant {result.baseline['variant']}): "
            f"{margin} in {what}"
        )
    print(f"  {result.evaluations} variants evaluated in {result.iterations} generations")
