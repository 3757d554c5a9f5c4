"""The cluster record an outside scorer decodes (``envs.records``)."""

import base64
import zlib

import numpy as np
import pytest

from envs.records import decode_voxels, encode_voxels


def test_cluster_voxels_round_trip_in_sorted_order_whatever_the_input_order():
    rng = np.random.default_rng(0)
    index = np.unique(rng.integers(-300, 300, (500, 3)), axis=0)
    centres = (index + 0.5) * 0.05
    text = encode_voxels(centres[rng.permutation(len(centres))], 0.05)
    assert text == encode_voxels(centres, 0.05)
    np.testing.assert_allclose(decode_voxels(text, 0.05), centres, atol=1e-12)  # np.unique sorts rows


def test_the_record_is_the_documented_bytes():
    # what a scorer in another language reads: zlib, then base64, of little-endian int16 triples
    text = encode_voxels(np.array([[0.125, -0.025, 0.075], [-0.075, 0.025, 0.025]]), 0.05)
    raw = zlib.decompress(base64.b64decode(text))
    assert raw == np.array([[-2, 0, 0], [2, -1, 1]], "<i2").tobytes()


def test_an_empty_cluster_and_bad_records():
    assert len(decode_voxels(encode_voxels(np.zeros((0, 3)), 0.05), 0.05)) == 0
    with pytest.raises(ValueError, match="int16"):
        encode_voxels(np.array([[2000.0, 0.0, 0.0]]), 0.05)
    with pytest.raises(ValueError, match="voxel_size"):
        encode_voxels(np.zeros((1, 3)), 0.0)
    with pytest.raises(ValueError, match="not zlib-compressed base64"):
        decode_voxels("not base64!", 0.05)
    with pytest.raises(ValueError, match="not zlib-compressed base64"):
        decode_voxels(base64.b64encode(b"plain bytes").decode(), 0.05)
    with pytest.raises(ValueError, match="voxel_size"):
        decode_voxels(encode_voxels(np.zeros((1, 3)), 0.05), -1.0)
    with pytest.raises(ValueError, match="whole number"):
        decode_voxels(base64.b64encode(zlib.compress(b"12345")).decode(), 0.05)
