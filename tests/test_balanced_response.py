"""The project's own balanced frequency response (used for the Exudyn linearisation in V8)."""
import numpy as np

from masv.frequency import balanced_frequency_response


def _scaled_oscillators(scales):
    """Two damped oscillators (known poles and residues) seen through a badly scaled similarity."""
    rng = np.random.default_rng(7)
    wn, z = np.array([2 * np.pi * 9.5, 2 * np.pi * 80.0]), np.array([0.02, 0.7])
    A = np.zeros((4, 4))
    for k in range(2):
        A[2 * k, 2 * k + 1] = 1.0
        A[2 * k + 1, 2 * k] = -wn[k] ** 2
        A[2 * k + 1, 2 * k + 1] = -2 * z[k] * wn[k]
    B = rng.standard_normal((4, 2))
    C = rng.standard_normal((3, 4))
    T = np.diag(scales)
    return (A, B, C), (np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T)


def _exact(A, B, C, f):
    # block-diagonal A: invert each 2x2 block in closed form
    out = np.zeros((f.size, C.shape[0], B.shape[1]), complex)
    for i, fi in enumerate(f):
        s = 2j * np.pi * fi
        X = np.zeros((4, B.shape[1]), complex)
        for k in range(2):
            a, b, c, d = s - A[2 * k, 2 * k], -A[2 * k, 2 * k + 1], -A[2 * k + 1, 2 * k], s - A[2 * k + 1, 2 * k + 1]
            det = a * d - b * c
            inv = np.array([[d, -b], [-c, a]]) / det
            X[2 * k:2 * k + 2] = inv @ B[2 * k:2 * k + 2]
        out[i] = C @ X
    return out


def test_balanced_response_of_a_badly_scaled_model_equals_the_closed_form():
    f = np.geomspace(0.5, 300.0, 200)
    (A, B, C), (As, Bs, Cs) = _scaled_oscillators([1e-7, 1e3, 1e10, 1e-2])
    H = balanced_frequency_response(As, Bs, Cs, np.zeros((3, 2)), f)
    H0 = _exact(A, B, C, f)
    assert np.max(np.abs(H - H0) / np.abs(H0).max(axis=0)) < 1e-12


def test_balancing_is_a_similarity_so_the_unscaled_model_gives_the_same_response():
    f = np.geomspace(0.5, 300.0, 50)
    (A, B, C), (As, Bs, Cs) = _scaled_oscillators([1e-6, 1e6, 1.0, 1e9])
    D = np.ones((3, 2))
    H1 = balanced_frequency_response(A, B, C, D, f)
    H2 = balanced_frequency_response(As, Bs, Cs, D, f)
    assert np.max(np.abs(H1 - H2) / np.abs(H1).max(axis=0)) < 1e-12


def test_transmission_zeros_of_a_mass_spring_chain():
    """x2/F1 of two unit masses joined by a spring k, the first on a spring k to ground: no finite
    zero; x1/F1 has zeros at +-j sqrt(k) (the second mass's anchored frequency)."""
    from masv.analysis import transmission_zeros

    k = 4.0
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-2 * k, k, 0, 0], [k, -k, 0, 0]], float)
    b = np.array([0, 0, 1.0, 0])
    z1 = transmission_zeros(A, b, np.array([1.0, 0, 0, 0]))
    assert np.allclose(np.sort(z1.imag), [-2.0, 2.0]) and np.allclose(z1.real, 0, atol=1e-12)
    assert transmission_zeros(A, b, np.array([0, 1.0, 0, 0])).size == 0


def test_eigen_response_of_a_badly_scaled_model_equals_the_closed_form():
    """One eigendecomposition (the V8 loop break) gives the closed form on the same badly scaled
    model, on a grid that passes within 0.01 % of the lightly damped pole."""
    from masv.frequency import eigen_frequency_response

    f = np.unique(np.concatenate([np.geomspace(0.5, 300.0, 400), 9.5 * np.sqrt(1 - 0.02**2) * np.array([0.9999, 1.0001])]))
    (A, B, C), (As, Bs, Cs) = _scaled_oscillators([1e-7, 1e3, 1e10, 1e-2])
    H, info = eigen_frequency_response(As, Bs, Cs, np.zeros((3, 2)), f)
    assert info["method"] == "eigen" and info["check_rel_error"] < 1e-9
    He = _exact(A, B, C, f)
    assert np.abs(H - He).max() / np.abs(He).max() < 1e-10


def test_eigen_response_falls_back_to_direct_solves_on_a_defective_matrix():
    """A Jordan block has no eigenvector basis: the check refuses the eigen form and the direct
    solve gives the closed form 1 / (s - a)^2."""
    from masv.frequency import eigen_frequency_response

    a = -3.0
    A = np.array([[a, 1.0], [0.0, a]])
    f = np.geomspace(0.1, 10.0, 50)
    H, info = eigen_frequency_response(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)), f)
    assert info["method"] == "direct"
    s = 2j * np.pi * f
    assert np.allclose(H[:, 0, 0], 1.0 / (s - a) ** 2, rtol=1e-12, atol=0)
