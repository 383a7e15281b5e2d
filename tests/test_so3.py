"""SO(3) helpers: axioms, inverses, finite differences and the quaternion double cover."""

import numpy as np
import pytest

from spherebot_mj import so3

rng = np.random.default_rng(0)
VECS = rng.normal(size=(50, 3))


def test_hat_is_cross_product_and_vee_inverts_it():
    a, b = VECS[:25], VECS[25:]
    np.testing.assert_allclose(so3.hat(a) @ b[..., None], np.cross(a, b)[..., None], atol=1e-14)
    np.testing.assert_allclose(so3.vee(so3.hat(a)), a, atol=0)
    H = so3.hat(a)
    np.testing.assert_array_equal(H, -np.swapaxes(H, -1, -2))


def test_hat_of_cross_is_matrix_commutator():
    a, b = VECS[:25], VECS[25:]
    A, B = so3.hat(a), so3.hat(b)
    np.testing.assert_allclose(A @ B - B @ A, so3.hat(np.cross(a, b)), atol=1e-13)


def test_expm_is_a_rotation_and_logm_inverts_it():
    phi = VECS * 0.9  # angles below pi
    phi = phi[np.linalg.norm(phi, axis=1) < np.pi - 1e-3]
    R = so3.expm(phi)
    assert so3.orthogonality_error(R).max() < 1e-14
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    np.testing.assert_allclose(so3.logm(R), phi, atol=1e-10)


def test_expm_small_angles_and_group_property():
    tiny = np.array([1e-10, -2e-10, 3e-10])
    np.testing.assert_allclose(so3.expm(tiny), np.eye(3) + so3.hat(tiny), atol=1e-18)
    w = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(so3.expm(0.7 * w) @ so3.expm(0.4 * w), so3.expm(1.1 * w), atol=1e-14)


def test_expm_derivative_matches_finite_difference():
    R0 = so3.expm(np.array([0.4, -1.1, 0.7]))
    w = np.array([0.2, 0.9, -0.5])
    h = 1e-6
    fd = (R0 @ so3.expm(h * w) - R0 @ so3.expm(-h * w)) / (2 * h)
    np.testing.assert_allclose(fd, R0 @ so3.hat(w), atol=1e-9)  # R' = R hat(w)


def test_quaternion_round_trip_and_double_cover():
    R = so3.expm(VECS)
    q = so3.quat_from_matrix(R)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-14)
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(so3.quat_to_matrix(q), R, atol=1e-14)
    np.testing.assert_allclose(so3.quat_to_matrix(-q), R, atol=1e-14)  # q and -q: one rotation


def test_quaternion_order_is_wxyz():
    # 90 degrees about z: w = cos 45, z = sin 45 in MuJoCo's (w, x, y, z) order.
    q = np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    np.testing.assert_allclose(so3.quat_to_matrix(q), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(so3.quat_from_matrix(so3.quat_to_matrix(q)), q, atol=1e-15)


def test_quaternion_matches_mujoco():
    mujoco = pytest.importorskip("mujoco")
    for R in so3.expm(VECS[:10]):
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, R.ravel())
        q *= np.sign(q[0])
        np.testing.assert_allclose(so3.quat_from_matrix(R), q, atol=1e-12)


def test_quat_multiply_composes_like_matrices():
    p, q = so3.quat_from_matrix(so3.expm(VECS[:10])), so3.quat_from_matrix(so3.expm(VECS[10:20]))
    np.testing.assert_allclose(
        so3.quat_to_matrix(so3.quat_multiply(p, q)),
        so3.quat_to_matrix(p) @ so3.quat_to_matrix(q), atol=1e-14,
    )


def test_orthonormalize_projects_to_nearest_rotation():
    R = so3.expm(VECS[:10])
    noisy = R + 1e-6 * rng.normal(size=R.shape)
    fixed = so3.orthonormalize(noisy)
    assert so3.orthogonality_error(fixed).max() < 1e-14
    np.testing.assert_allclose(np.linalg.det(fixed), 1.0, atol=1e-14)
    assert np.abs(fixed - R).max() < 1e-5


def test_angle_between():
    np.testing.assert_allclose(so3.angle_between([0, 0, 1], [0, 0, -1]), np.pi)
    np.testing.assert_allclose(so3.angle_between([1, 0, 0], [1, 1e-9, 0]), 1e-9, rtol=1e-6)


def test_quat_from_matrix_is_scipys_bit_for_bit_and_refers_the_rest_to_it():
    """Orthonormal rotations (random ones, every axis's half turn, the built-in starts) get
    scipy's quaternion to the last bit, without scipy.spatial; a matrix off SO(3) by more than
    1e-12 is projected by scipy as before, and a reflection refused by it."""
    from scipy.spatial.transform import Rotation

    from spherebot_mj import scenario
    from spherebot_mj.scenario.builtin import BUILTIN

    def scipy_wxyz(R):
        m = np.asarray(R, dtype=float).reshape(-1, 3, 3)
        q = Rotation.from_matrix(m).as_quat()[:, [3, 0, 1, 2]]
        return (q * np.where(q[:, :1] < 0, -1.0, 1.0)).reshape(np.shape(R)[:-2] + (4,))

    starts = [np.array(scenario.load(name).initial.rotation) for name in BUILTIN]
    turns = [np.diag(d) for d in ([1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0], [1.0, 1.0, 1.0])]
    for R in (Rotation.random(20000, random_state=5).as_matrix(), np.array(starts), np.array(turns),
              so3.expm(VECS[0]), so3.expm(VECS[:3]) + 1e-9):
        got = so3.quat_from_matrix(R)
        assert got.shape == np.shape(R)[:-2] + (4,) and np.array_equal(got, scipy_wxyz(R))
    with pytest.raises(ValueError, match="determinant"):
        so3.quat_from_matrix(np.diag([1.0, 1.0, -1.0]))
