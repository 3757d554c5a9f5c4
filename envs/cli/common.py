"""Helpers shared by the command modules: output folders checked before any work."""

from __future__ import annotations

from pathlib import Path


def out_dir(path, flag: str = "--out") -> Path:
    """An output folder: refused (before any work) when the path is an existing file."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out} is an existing file; give a folder")
    return out
