"""Strict construction of frozen config dataclasses from plain mappings.

Configs are frozen dataclasses that validate themselves in ``__post_init__``.
This module turns YAML/JSON mappings into them, refusing unknown keys so that a
typo in an experiment file is an error that names the key, not a silent default.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


def from_dict(cls: type[T], data: Mapping[str, Any], *, where: str = "") -> T:
    """Build the dataclass ``cls`` from ``data``; nested dataclass fields recurse.

    Raises ``ValueError`` naming the first unknown key (with its dotted path).
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{where or cls.__name__}: expected a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        path = f"{where}.{key}" if where else key
        if key not in fields:
            raise ValueError(f"unknown key {path!r} for {cls.__name__}; known: {', '.join(sorted(fields))}")
        kwargs[key] = _coerce(hints[key], value, path)
    return cls(**kwargs)


def _coerce(hint: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint) and isinstance(value, Mapping):
        return from_dict(hint, value, where=path)  # type: ignore[arg-type]
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):
            if dataclasses.is_dataclass(arg) and isinstance(value, Mapping):
                return from_dict(arg, value, where=path)  # type: ignore[arg-type]
        return value
    if origin is tuple and isinstance(value, list):
        return tuple(value)
    return value


def to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict of a (possibly nested) config dataclass; tuples become lists."""
    return _plain(dataclasses.asdict(config))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def require(condition: bool, field: str, message: str) -> None:
    """Raise ``ValueError`` naming ``field`` unless ``condition`` holds."""
    if not condition:
        raise ValueError(f"{field}: {message}")


def load_yaml_mapping(path, where: str) -> dict:
    """The mapping a YAML file holds (an empty file is an empty mapping); ``ValueError`` naming
    ``where`` and the file when it is missing, not YAML, or not a mapping."""
    from pathlib import Path

    import yaml

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{where}: no such file {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise ValueError(f"{where}: {path} is not valid YAML{at}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{where}: {path} is not a text file") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"{where}: {path} must hold a mapping of keys, got a {type(data).__name__}")
    return data
