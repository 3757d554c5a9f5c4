"""Helpers shared by the command modules: the help layout and output folders checked before work."""

from __future__ import annotations

import argparse
from pathlib import Path

from sim.scenes.config import DEFAULT_STYLE, STYLES

#: the --mapping choices every command that maps a scene offers (perception.evaluate3d.MAPPINGS,
#: kept here so --help needs no torch; a test holds the two lists together)
MAPPINGS = ("fused", "lifted", "refine3d", "refine3d_nolift")
MAPPING_HELP = "how frames become voxel labels (default: refine3d for ours, lifted for oracle, else fused)"
#: the 2D models' inference backends (perception.models.backend; kept here so --help needs no torch)
BACKENDS = ("torch", "onnx")
#: the closed loop's backend (``envs.mission.MissionConfig.backend``); eval2d scores eager torch
LOOP_BACKEND = "onnx"


def add_backend(parser: argparse.ArgumentParser, default: str = LOOP_BACKEND) -> None:
    """The ``--backend`` option of every command that runs a 2D model."""
    parser.add_argument(
        "--backend",
        default=default,
        choices=BACKENDS,
        help="2D inference: eager torch, or ONNX Runtime (exported at first use, cached; same argmax)",
    )


def add_style(parser: argparse.ArgumentParser, what: str = "scene appearance") -> None:
    """The ``--style`` option of the commands that render scenes by seed (``sim.scenes.styles``)."""
    parser.add_argument(
        "--style",
        choices=STYLES,
        default=DEFAULT_STYLE,
        help=f"{what} (sim.scenes.styles): home (what the shipped models are trained on), classic "
        "(the earlier set's class-coded colours), or shifted, the zero-shot style training never sees",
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
    """An ArgumentParser whose help uses :class:`HelpFormatter` and whose errors are one line.

    A subclass, not a ``formatter_class=`` argument at each ``add_parser``: nested
    subparsers are built with ``type(parent)``, so every level inherits both."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:
        """Exit 2 with one line (argparse's own prints the whole usage first)."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def out_dir(path, flag: str = "--out") -> Path:
    """An output folder: refused (before any work) when the path is an existing file."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out} is an existing file; give a folder")
    above = next((p for p in out.parents if p.exists()), None)
    if above is not None and not above.is_dir():  # FILE/sub: no folder can be made there
        raise ValueError(f"{flag} {out}: {above} is a file, not a folder")
    return out


def at_least(minimum: int):
    """An argparse ``type``: an integer >= ``minimum``, refused at parse time in one line."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    return parse


def positive_float(text: str) -> float:
    """An argparse ``type``: a finite number > 0 (learning rates)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def unit_interval(text: str) -> float:
    """An argparse ``type``: a number in [0, 1] (shares and powers)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:  # NaN fails both comparisons
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return value


def classes(text: str, flag: str = "--targets") -> tuple[str, ...]:
    """Comma-separated class names; an empty list or an unknown class names ``flag``."""
    from sim.classes import class_index

    names = tuple(t.strip() for t in text.split(",") if t.strip())
    if not names:
        raise ValueError(f"{flag}: give at least one class, got {text!r}")
    for name in names:
        try:
            class_index(name)
        except ValueError as e:
            raise ValueError(f"{flag}: {e}") from None
    return names


def check_model(name: str, flag: str, oracle: bool = True, private: bool = False) -> None:
    """Refuse, before any work, a 2D model that is neither a shipped protocol (nor ``oracle``
    where it is allowed) nor a readable 2D checkpoint file; a file of another kind is named.
    ``private``: also refuse models fed high-resolution RGB (``NON_PRIVATE``)."""
    from perception.models import NON_PRIVATE, PROTOCOLS, load_checkpoint

    if oracle and name == "oracle":
        return
    if name in PROTOCOLS:
        model_name = name
    elif Path(name).is_file():
        model_name = load_checkpoint(Path(name))[0].name  # ValueError: what the file is instead
    else:
        known = ", ".join((*PROTOCOLS, "oracle") if oracle else PROTOCOLS)
        raise ValueError(f"{flag}: unknown model {name!r}; known: {known}, or a checkpoint file")
    if private and model_name in NON_PRIVATE:
        raise ValueError(f"{flag}: {name} reads high-resolution RGB; give a privacy-preserving model")
