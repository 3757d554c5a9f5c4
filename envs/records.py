"""Compact records of a mission's clusters, for scorers that share no code with ours.

A candidate's identity is judged from its cluster's voxels (``envs.scoring.cluster_instance``),
and a box of them is not enough to judge it again: a few stray voxels stretch a box over a
neighbour. ``--json`` and ``results.jsonl`` therefore carry each candidate's voxels as
``cluster_voxels``, in a form any language decodes with zlib and base64:

1. the voxel indices (i, j, k) of the cluster, ``floor(centre / voxel_size)``, sorted
   lexicographically, as little-endian int16 triples (N x 6 bytes);
2. compressed with zlib (deflate, default level), then base64 (RFC 4648, with padding).

A voxel's centre is ``(index + 0.5) * voxel_size``, with the mission's ``voxel_size`` (m).
"""

from __future__ import annotations

import base64
import zlib

import numpy as np

#: the range of an int16 index: 1,638 m either way at 5 cm voxels, far past any scene
_INDEX_LIMIT = 2**15


def encode_voxels(centres: np.ndarray, voxel_size: float) -> str:
    """Voxel centres (N, 3) of one grid (``voxel_size`` m) -> the ``cluster_voxels`` text."""
    centres = np.asarray(centres, np.float64).reshape(-1, 3)
    if voxel_size <= 0:
        raise ValueError(f"voxel_size must be > 0, got {voxel_size}")
    index = np.floor(centres / voxel_size).astype(np.int64)
    if len(index) and np.abs(index).max() >= _INDEX_LIMIT:
        raise ValueError(f"a voxel index beyond +-{_INDEX_LIMIT} does not fit the record's int16")
    index = index[np.lexsort(index.T[::-1])]  # rows by i, then j, then k
    return base64.b64encode(zlib.compress(index.astype("<i2").tobytes())).decode("ascii")


def decode_voxels(text: str, voxel_size: float) -> np.ndarray:
    """The ``cluster_voxels`` text -> voxel centres (N, 3) m, in the record's (sorted) order."""
    if voxel_size <= 0:
        raise ValueError(f"voxel_size must be > 0, got {voxel_size}")
    try:
        raw = zlib.decompress(base64.b64decode(text, validate=True))
    except (ValueError, zlib.error) as e:  # binascii.Error is a ValueError
        raise ValueError(f"cluster_voxels is not zlib-compressed base64: {e}") from None
    if len(raw) % 6:
        raise ValueError(f"cluster_voxels holds {len(raw)} bytes, not a whole number of int16 triples")
    index = np.frombuffer(raw, "<i2").reshape(-1, 3).astype(np.float64)
    return (index + 0.5) * voxel_size
