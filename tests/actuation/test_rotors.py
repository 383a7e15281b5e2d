"""The rotors' share of the inertia: closed forms for the body axes and a tetrahedral
pyramid, and the free and locked shells against each other and against I - I_a A^T A."""

import numpy as np
import pytest

from spherebot_mj.actuation import rotors

ROBOT = (0.3, 0.4, 0.5)  # robot.inertia, kg m^2
IA, IT = 2e-3, 1.1e-3


def _unit(rows):
    A = np.array(rows, dtype=float)
    return A / np.linalg.norm(A, axis=1, keepdims=True)


PYRAMID = _unit([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])


def test_one_rotor_has_its_axial_moment_about_its_axis_and_the_transverse_across():
    a = _unit([[1.0, 2.0, -0.5]])[0]
    T = rotors.rotor_tensor(a, IA, IT)
    assert np.allclose(T @ a, IA * a, rtol=0, atol=1e-18)
    assert np.allclose(np.linalg.eigvalsh(T), [IT, IT, IA], rtol=0, atol=1e-18)


def test_on_the_body_axes_each_moment_loses_the_axial_inertia_once():
    E = np.eye(3)
    assert np.array_equal(rotors.free_tensor(ROBOT, E, IA), np.diag(ROBOT) - IA * E)
    # locked: each axis loses one rotor's axial and two rotors' transverse inertia
    locked = rotors.shell_tensor(ROBOT, E, IA, IT)
    assert np.allclose(locked, np.diag(ROBOT) - (IA + 2 * IT) * E, rtol=0, atol=1e-18)


def test_a_tetrahedral_pyramid_takes_four_thirds_of_the_axial_inertia_from_every_axis():
    free = rotors.free_tensor(ROBOT, PYRAMID, IA)  # sum a a^T = (4/3) E for these four axes
    assert np.allclose(free, np.diag(ROBOT) - 4 / 3 * IA * np.eye(3), rtol=0, atol=1e-17)


@pytest.mark.parametrize("seed", range(5))
def test_free_and_locked_shells_for_any_axes(seed):
    rng = np.random.default_rng(seed)
    A = _unit(rng.normal(size=(3 + seed, 3)))
    free, shell = rotors.free_tensor(ROBOT, A, IA), rotors.shell_tensor(ROBOT, A, IA, IT)
    assert np.allclose(free, free.T, rtol=0, atol=0)
    assert np.allclose(free, np.diag(ROBOT) - IA * A.T @ A, rtol=0, atol=1e-16)
    # unlocking frees only the axial spin: free - shell = sum_i I_t (E - a_i a_i^T), trace 2 k I_t
    gap = free - shell
    assert np.allclose(gap, IT * (len(A) * np.eye(3) - A.T @ A), rtol=0, atol=1e-16)
    assert np.trace(gap) == pytest.approx(2 * len(A) * IT, rel=1e-12)
