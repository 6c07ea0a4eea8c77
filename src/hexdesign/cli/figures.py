"""``hexdesign figures``: regenerate every documentation figure from the shipped examples."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from hexdesign.cli.common import (
    EXIT_OK,
    out_dir,
    progress_bar,
    use_agg,
)

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``figures`` subcommand."""
    f = subparsers.add_parser(
        "figures",
        help="regenerate every figure of the documentation from the shipped examples",
        description="Regenerate the documentation's figures (the paper's Figures 3, 4 and 8, "
        "the demo's regions, design and robot) as PNG files: hexdesign figures --out docs/images",
    )
    f.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    f.set_defaults(handler=_cmd_figures)


def _cmd_figures(args: argparse.Namespace) -> int:
    out = out_dir(args.out)
    use_agg()
    from hexdesign.outputs.report import paper_figures

    with progress_bar(True) as progress:
        made = paper_figures(out, progress=progress)
    for fig in made:
        print(f"wrote {out / fig.file}: {fig.title}")
    return EXIT_OK
