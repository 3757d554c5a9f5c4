"""`privnav privacy-audit`: what OCR reads from each input form of private text."""

from __future__ import annotations

import argparse

from envs.cli.common import at_least, out_dir


def cmd_privacy_audit(args: argparse.Namespace) -> dict:
    """`privnav privacy-audit`: OCR on each input form of close views of private text."""
    from envs.privacy import audit, write_report

    if args.out is None:
        return audit(args.frames, args.seed)
    out = out_dir(args.out)
    result = audit(args.frames, args.seed, out / "inputs.png")
    write_report(result, out)
    return result


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    pa = sub.add_parser("privacy-audit", help="OCR on each input form of close views of private text")
    pa.add_argument(
        "--frames", type=at_least(1), default=10, help="close views, cycling through the 5 kinds of text"
    )
    pa.add_argument("--seed", type=at_least(0), default=0, help="seeds the scenes and the private text")
    pa.add_argument(
        "--out",
        help="write privacy.json, privacy.md, report.html and inputs.png here (default: write nothing)",
    )
    pa.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    pa.set_defaults(func=cmd_privacy_audit)
