"""heightfield.py: a field read once per version, scaled to 0..1; the digest of a data file."""

from __future__ import annotations

import os

import numpy as np
import pytest

from spherebot_mj import heightfield
from spherebot_mj.errors import ScenarioError


def test_heights_are_scaled_to_0_1_and_read_again_only_when_the_file_changes(tmp_path):
    path = tmp_path / "f.npy"
    np.save(path, np.array([[2.0, 3.0], [4.0, 6.0]]))
    first = heightfield.read(str(path))
    np.testing.assert_array_equal(first, [[0.0, 0.25], [0.5, 1.0]])
    assert heightfield.read(str(path)) is first  # the same version: not read again
    np.save(path, np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]))  # another size: another version
    st = os.stat(path)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    np.testing.assert_array_equal(heightfield.read(str(path)), np.zeros((2, 3)))  # flat: all 0


def test_the_size_is_known_from_the_header_and_refused_before_loading(tmp_path):
    path = tmp_path / "big.npy"
    np.lib.format.open_memmap(path, mode="w+", dtype=np.float32, shape=(1001, 1000))  # header + zeros
    assert heightfield.shape_of(str(path)) == (1001, 1000)
    with pytest.raises(ScenarioError, match=r"1001 x 1000 samples are more than 1e\+06"):
        heightfield.check_size(str(path), (1001, 1000))
    with pytest.raises(ScenarioError, match="must be a 2-D array of at least 2 x 2 heights, got shape"):
        heightfield.check_size(str(path), (5,))
    (tmp_path / "x.txt").write_text("1 2\n3 4\n")
    with pytest.raises(ScenarioError, match=r"give a \.npy or a \.png file"):
        heightfield.shape_of(str(tmp_path / "x.txt"))


def test_the_digest_follows_the_bytes_and_a_missing_file_says_so(tmp_path):
    path = tmp_path / "f.npy"
    np.save(path, np.eye(3))
    a = heightfield.file_digest(str(path))
    np.save(path, 2 * np.eye(3))
    assert len(a) == 16 and heightfield.file_digest(str(path)) not in (a, "missing")
    assert heightfield.file_digest(str(tmp_path / "gone.npy")) == "missing"
