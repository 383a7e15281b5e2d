"""[random]'s distributions: each draw has the law its name says (bounds, both ends of randint,
the moments of normal and loguniform), and each malformed table is refused in one line that names
the key and the fix."""

import re
from pathlib import Path

import numpy as np
import pytest

from spherebot_mj.errors import SpecError
from spherebot_mj.sweeps import distributions as d

N = 4000  # draws per statistical check: the standard error of a mean is std / 63


def _many(dist, n=N, seed=1):
    rng = np.random.default_rng(seed)
    return [d.draw(rng, dist) for _ in range(n)]


def test_randint_draws_both_ends_and_nothing_outside():
    x = _many({"dist": "randint", "low": -1, "high": 2}, n=400)
    assert set(x) == {-1, 0, 1, 2} and all(type(v) is int for v in x)


def test_uniform_draws_each_element_within_its_own_bounds():
    x = np.array(_many({"dist": "uniform", "low": [-5.0, 2.0, 3.0], "high": [5.0, 2.5, 3.0]}))
    assert x.shape == (N, 3)
    assert x[:, 0].min() >= -5.0 and x[:, 0].max() < 5.0 and x[:, 1].min() >= 2.0 and x[:, 1].max() < 2.5
    assert np.all(x[:, 2] == 3.0)  # low == high: that value, exactly
    assert abs(x[:, 0].mean()) < 4 * 10 / np.sqrt(12 * N)  # uniform on [-5, 5]: mean 0, std 10/sqrt(12)


def test_a_scalar_draw_is_a_float_and_a_vector_draw_a_list():
    assert type(d.draw(np.random.default_rng(0), {"dist": "normal", "mean": 1, "std": 0})) is float
    assert d.draw(np.random.default_rng(0), {"dist": "normal", "mean": 1, "std": 0}) == 1.0
    assert isinstance(d.draw(np.random.default_rng(0), {"dist": "uniform", "low": [0], "high": [1]}), list)


def test_loguniform_is_uniform_in_the_logarithm():
    x = np.array(_many({"dist": "loguniform", "low": 2.0, "high": 10.0}))
    assert x.min() >= 2.0 and x.max() <= 10.0
    lo, hi = np.log(2.0), np.log(10.0)  # log x uniform on [lo, hi]: mean (lo+hi)/2, std (hi-lo)/sqrt(12)
    assert abs(np.log(x).mean() - (lo + hi) / 2) < 4 * (hi - lo) / np.sqrt(12 * N)
    assert np.median(x) == pytest.approx(np.sqrt(20.0), rel=0.05)  # geometric mean, not 6


def test_normal_has_its_mean_and_std_element_wise():
    x = np.array(_many({"dist": "normal", "mean": [0.0, 3.0], "std": [1.0, 0.1]}))
    np.testing.assert_allclose(x.mean(axis=0), [0.0, 3.0], atol=4 * 1.0 / np.sqrt(N))
    np.testing.assert_allclose(x.std(axis=0), [1.0, 0.1], rtol=0.05)


def test_choice_returns_each_value_itself_about_equally_often():
    values = [[1, 0, 0], "los", 2.5]
    x = _many({"dist": "choice", "values": values}, n=3000)
    assert all(any(v is w for w in values) for v in x)
    counts = [sum(v is w for v in x) for w in values]
    assert all(abs(c - 1000) < 4 * np.sqrt(3000 * (1 / 3) * (2 / 3)) for c in counts), counts


def test_uniform_so3_draws_rotation_matrices():
    R = np.array(_many({"dist": "uniform_so3"}, n=200))
    np.testing.assert_allclose(np.einsum("nji,njk->nik", R, R), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


@pytest.mark.parametrize("key, dist, words", [
    ("robot.mass", 3.0, ["robot.mass = 3.0", "must be a table like"]),
    ("robot.mass", {"dist": "beta"}, ["unknown dist 'beta'", ", ".join(d.DISTRIBUTIONS)]),
    ("robot.mass", {"dist": "normal", "mean": 1}, ["takes mean, std", "missing std"]),
    ("robot.mass", {"dist": "uniform_so3", "low": 1}, ["takes no parameters", "unknown low"]),
    ("robot.mass", {"dist": "choice", "values": []}, ["choice needs values = [a non-empty list]"]),
    ("controller.noise_seed", {"dist": "randint", "low": 0, "high": 1.5}, ["whole numbers low <= high"]),
    ("controller.noise_seed", {"dist": "randint", "low": True, "high": 3}, ["whole numbers"]),
    ("robot.mass", {"dist": "uniform", "low": True, "high": 3}, ["low = True must be a finite number"]),
    ("robot.mass", {"dist": "uniform", "low": 1, "high": float("inf")}, ["high = inf must be a finite"]),
    ("robot.mass", {"dist": "uniform", "low": [1, 2], "high": [3]}, ["the same length"]),
    ("robot.mass", {"dist": "uniform", "low": 3, "high": 1}, ["needs low <= high"]),
    ("robot.mass", {"dist": "loguniform", "low": 0.0, "high": 1}, ["loguniform needs low > 0"]),
    ("robot.mass", {"dist": "normal", "mean": 0, "std": -1}, ["normal needs std >= 0"]),
    ("robot.mass", {"dist": "uniform_so3"}, ["use it for initial.rotation"]),
])
def test_a_malformed_distribution_is_refused_naming_key_and_fix(key, dist, words):
    with pytest.raises(SpecError) as exc:
        d.check(key, dist)
    msg = str(exc.value)
    assert msg.startswith(f"[random] {key}") and "\n" not in msg
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("key, dist", [
    ("robot.mass", {"dist": "uniform", "low": 1, "high": 1}),
    ("robot.mass", {"dist": "normal", "mean": [1, 2], "std": [0, 0], "times": "robot.mass"}),
    ("controller.noise_seed", {"dist": "randint", "low": 5, "high": 5}),
    ("initial.rotation", {"dist": "uniform_so3"}),
])
def test_a_well_formed_distribution_passes(key, dist):
    d.check(key, dist)


def test_the_docs_name_every_distribution():
    text = (Path(__file__).resolve().parents[2] / "docs" / "sweeps.md").read_text(encoding="utf-8")
    listed = set(re.findall(r"`(\w+)`", text.split("Distributions:", 1)[1].split("\n\n", 1)[0]))
    assert set(d.DISTRIBUTIONS) <= listed, set(d.DISTRIBUTIONS) - listed
