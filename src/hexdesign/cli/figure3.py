"""``hexdesign figure3``: the paper's Figure 3 for one leg and segment."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from hexdesign.cli.common import (
    EXIT_OK,
    UsageError,
    check_outputs,
    check_plot_suffix,
    load_problem_arg,
    use_agg,
)

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``figure3`` subcommand."""
    f = subparsers.add_parser("figure3", help="draw the paper's Figure 3 for one leg and segment")
    f.add_argument("problem", help="problem file (YAML or JSON)")
    f.add_argument("--leg", type=int, default=1, help="leg number, 1-based (default 1)")
    f.add_argument(
        "--trajectory", type=int, default=1, help="trajectory number, 1-based (default 1)"
    )
    f.add_argument("--segment", type=int, default=1, help="segment number, 1-based (default 1)")
    f.add_argument("--out", required=True, metavar="FILE", help="output image (.png, .svg, .pdf)")
    f.set_defaults(handler=_cmd_figure3)


def _cmd_figure3(args: argparse.Namespace) -> int:
    check_plot_suffix(args.out)
    check_outputs(inputs=[args.problem], files={"--out": args.out})
    problem = load_problem_arg(args.problem)
    leg, traj, seg = args.leg - 1, args.trajectory - 1, args.segment - 1
    if not 0 <= leg < len(problem.legs):
        raise UsageError(f"--leg: expected 1 to {len(problem.legs)}, got {args.leg}")
    if not 0 <= traj < len(problem.trajectories):
        raise UsageError(
            f"--trajectory: expected 1 to {len(problem.trajectories)}, got {args.trajectory}"
            if problem.trajectories
            else "--trajectory: the problem has no trajectories (only workspaces)"
        )
    n_seg = max(len(problem.trajectories[traj].path) - 1, 1)
    if not 0 <= seg < n_seg:
        raise UsageError(f"--segment: expected 1 to {n_seg}, got {args.segment}")
    use_agg()
    from hexdesign.outputs.plotting import plot_leg_construction, save_figure

    fig = plot_leg_construction(problem, leg=leg, trajectory=traj, segment=seg)
    save_figure(fig, args.out)
    print(f"wrote {args.out}")
    return EXIT_OK
