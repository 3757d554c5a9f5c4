"""A tiny rendered dataset shared by the perception tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """Two scenes x three frames, with the privileged field (seeds 500-501)."""
    from envs.datagen import generate_dataset

    out = tmp_path_factory.mktemp("tiny")
    generate_dataset(out, [500, 501], 3, "train", progress=False)
    return out
