"""Helpers shared by the command modules: the help layout and output folders checked before work."""

from __future__ import annotations

import argparse
from pathlib import Path

#: the --mapping choices every command that maps a scene offers.
MAPPINGS = ("fused", "lifted", "refine3d", "refine3d_nolift")
MAPPING_HELP = "how frames become voxel labels (default: refine3d for ours, lifted for oracle, else fused)"
#: the 2D models' inference backends (perception.models.backend; kept here so --help needs no torch)
BACKENDS = ("torch", "onnx")


def add_backend(parser: argparse.ArgumentParser) -> None:
    """The ``--backend`` option of every command that runs a 2D model."""
    parser.add_argument(
        "--backend",
        default="torch",
        choices=BACKENDS,
        help="2D inference: eager torch, or ONNX Runtime (exported at first use, cached; same argmax)",
    )


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, unless the help already states one.

    Left out: required options and positionals (they have none), on/off flags (off unless
    given) and options whose default is None: their help says in words what happens
    without them, which a bare ``None`` would not."""

    def _get_help_string(self, action: argparse.Action) -> str:
        help_text = action.help or ""
        if (
            "default" in help_text
            or action.required
            or not action.option_strings
            or action.default is None
            or action.default is False  # `is`: a default of 0 is shown
            or action.default == argparse.SUPPRESS
        ):
            return help_text
        return f"{help_text} (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose help uses :class:`HelpFormatter`.

    A subclass, not a ``formatter_class=`` argument at each ``add_parser``: nested
    subparsers are built with ``type(parent)``, so every level inherits the layout."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)


def out_dir(path, flag: str = "--out") -> Path:
    """An output folder: refused (before any work) when the path is an existing file."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out} is an existing file; give a folder")
    return out
