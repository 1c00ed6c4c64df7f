"""Tests of pliant.control.checks: canonical forms, read-only copies, and named failures."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.control import checks
from pliant.errors import ParameterError

NAME = "some_param_x"  # a name no message would contain by accident
finite = st.floats(-1e6, 1e6)
vectors3 = arrays(np.float64, 3, elements=finite)


def raises_naming(name: str = NAME):
    """ParameterError (a ValueError) whose message starts with the parameter's name."""
    return pytest.raises(ParameterError, match=f"^{name} ")


def assert_read_only_float_array(array: object, shape: tuple[int, ...]) -> None:
    assert isinstance(array, np.ndarray), f"expected an ndarray, got {type(array).__name__}"
    assert array.dtype == np.float64, f"expected float64, got {array.dtype}"
    assert array.shape == shape, f"expected shape {shape}, got {array.shape}"
    assert not array.flags.writeable, "a checked array must be read-only"
    with pytest.raises(ValueError, match="read-only"):
        array[(0,) * array.ndim] = 1.0


def test_parameter_error_is_a_value_error():
    assert issubclass(ParameterError, ValueError)


# --- frozen ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value, shape",
    [([1, 2, 3], (3,)), ((1.5, -2.0), (2,)), (4, ()), ([[1, 2], [3, 4]], (2, 2))],
)
def test_frozen_is_a_read_only_float64_array(value, shape):
    out = checks.frozen(value)
    assert_read_only_float_array(out, shape)
    np.testing.assert_array_equal(out, np.asarray(value, dtype=float))


def test_frozen_copies_even_a_float64_array():
    source = np.array([1.0, 2.0, 3.0])
    out = checks.frozen(source)
    assert not np.shares_memory(out, source)
    source[0] = 99.0
    np.testing.assert_array_equal(out, [1.0, 2.0, 3.0])
    assert source.flags.writeable, "frozen must not lock the caller's array"
    # Frozen twice: still a copy, still read-only.
    again = checks.frozen(out)
    assert again is not out and not np.shares_memory(again, out)
    assert not again.flags.writeable


def test_frozen_takes_another_dtype():
    out = checks.frozen([0, 1, 0], dtype=bool)
    assert out.dtype == np.bool_ and not out.flags.writeable
    np.testing.assert_array_equal(out, [False, True, False])


# --- flag -----------------------------------------------------------------------------------


@pytest.mark.parametrize("value", [True, False])
def test_flag_returns_the_bool(value):
    assert checks.flag(NAME, value) is value


@pytest.mark.parametrize("value", [1, 0, 1.0, "true", "False", None, [True]])
def test_flag_rejects_anything_but_a_bool(value):
    with raises_naming():
        checks.flag(NAME, value)


# --- real, positive, non_negative -----------------------------------------------------------


@pytest.mark.parametrize("value", [0, -3, 2.5, np.float32(0.25), np.int64(7), np.float64(-1e300)])
def test_real_returns_a_python_float(value):
    out = checks.real(NAME, value)
    assert type(out) is float, f"expected float, got {type(out).__name__}"
    assert out == float(value)


def test_real_bounds_are_closed():
    assert checks.real(NAME, 1.0, 1.0, 2.0) == 1.0
    assert checks.real(NAME, 2.0, 1.0, 2.0) == 2.0
    for outside in (math.nextafter(1.0, 0.0), math.nextafter(2.0, 3.0)):
        with pytest.raises(ParameterError, match=rf"^{NAME} .*\[1\.0, 2\.0\]"):
            checks.real(NAME, outside, 1.0, 2.0)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, None, "abc", [1.0], 1j, {}])
def test_real_rejects_non_finite_and_non_numbers(value):
    with raises_naming():
        checks.real(NAME, value)


@given(st.floats(allow_nan=False, allow_infinity=False), st.floats(0.0, 1e3), st.floats(0, 1e3))
def test_real_accepts_exactly_the_closed_interval(x, below, width):
    low, high = x - below, x - below + width
    assume(math.isfinite(low) and math.isfinite(high))
    if low <= x <= high:
        assert checks.real(NAME, x, low, high) == x
    else:
        with raises_naming():
            checks.real(NAME, x, low, high)


@pytest.mark.parametrize(
    "check",
    [
        lambda: checks.real(NAME, 10**400),
        lambda: checks.positive(NAME, 10**400),
        lambda: checks.vector(NAME, [10**400, 0, 0], 3),
        lambda: checks.spd_matrix(NAME, 10**400),
    ],
    ids=["real", "positive", "vector", "spd_matrix"],
)
def test_an_int_too_large_for_a_float_is_a_parameter_error(check):
    with raises_naming():
        check()


def test_positive_excludes_zero_and_includes_high():
    out = checks.positive(NAME, 3)
    assert type(out) is float and out == 3.0
    assert checks.positive(NAME, 5e-324) == 5e-324
    assert checks.positive(NAME, 0.5, high=0.5) == 0.5
    for bad in (0.0, -0.0, -1.0, math.nextafter(0.5, 1.0)):
        with pytest.raises(ParameterError, match=rf"^{NAME} must be in \(0, 0\.5\]"):
            checks.positive(NAME, bad, high=0.5)
    for bad in (math.nan, math.inf, "x"):
        with raises_naming():
            checks.positive(NAME, bad)


def test_non_negative_includes_zero_and_high():
    out = checks.non_negative(NAME, 0)
    assert type(out) is float and out == 0.0
    assert checks.non_negative(NAME, 2.0, high=2.0) == 2.0
    for bad in (-1e-300, -1.0, 2.0000001, math.nan, math.inf):
        with pytest.raises(ParameterError, match=rf"^{NAME} .*\[0\.0, 2\.0\]"):
            checks.non_negative(NAME, bad, high=2.0)


@pytest.mark.parametrize(
    "check, message",
    [
        (lambda: checks.positive(NAME, -1), "must be > 0, got -1"),
        (lambda: checks.positive(NAME, 0.0), "must be > 0, got 0.0"),
        (lambda: checks.positive(NAME, math.inf), "must be a finite number > 0, got inf"),
        (lambda: checks.real(NAME, math.inf), "must be a finite number, got inf"),
        (lambda: checks.non_negative(NAME, -1), "must be a finite number >= 0.0, got -1"),
        (lambda: checks.real(NAME, 3.0, high=1.0), "must be a finite number <= 1.0, got 3.0"),
    ],
)
def test_an_infinite_bound_is_left_out_of_the_message(check, message):
    """Issue 14, defect 11: ``mass_kg = -1`` read "must be in (0, inf]" and ``inf`` "must be a
    finite number in [-inf, inf]": a range that names inf as a bound while refusing it."""
    with pytest.raises(ParameterError) as error:
        check()
    assert str(error.value) == f"{NAME} {message}"
    assert "inf]" not in str(error.value) and "[-inf" not in str(error.value)


# --- positive_int ---------------------------------------------------------------------------


@pytest.mark.parametrize("value", [1, 2, 10**6, np.int64(3), np.uint8(4)])
def test_positive_int_returns_a_python_int(value):
    out = checks.positive_int(NAME, value)
    assert type(out) is int and out == int(value)


@pytest.mark.parametrize("value", [0, -1, True, False, 1.0, 2.5, "3", None, np.float64(2.0)])
def test_positive_int_rejects_non_integers_bools_and_values_below_one(value):
    with pytest.raises(ParameterError, match=rf"^{NAME} must be an integer >= 1"):
        checks.positive_int(NAME, value)


# --- vector and its sign variants -----------------------------------------------------------


@pytest.mark.parametrize(
    "check", [checks.vector, checks.non_negative_vector, checks.positive_vector]
)
def test_vectors_are_read_only_float_copies(check):
    source = np.array([1.0, 2.0, 3.0])
    out = check(NAME, source, 3)
    assert_read_only_float_array(out, (3,))
    assert not np.shares_memory(out, source)
    source[1] = -5.0
    np.testing.assert_array_equal(out, [1.0, 2.0, 3.0])
    out = check(NAME, [1, 2], 2)  # a list of ints
    assert_read_only_float_array(out, (2,))


@pytest.mark.parametrize(
    "check", [checks.vector, checks.non_negative_vector, checks.positive_vector]
)
@pytest.mark.parametrize("scalar", [2, 0.5, np.float64(3.0), np.array(1.5)])
def test_vectors_broadcast_a_scalar(check, scalar):
    out = check(NAME, scalar, 4)
    assert_read_only_float_array(out, (4,))
    np.testing.assert_array_equal(out, np.full(4, float(scalar)))


@pytest.mark.parametrize(
    "check", [checks.vector, checks.non_negative_vector, checks.positive_vector]
)
@pytest.mark.parametrize(
    "value, message",
    [
        ([1.0, 2.0], r"shape \(3,\), got shape \(2,\)"),
        ([1.0, 2.0, 3.0, 4.0], r"shape \(3,\), got shape \(4,\)"),
        ([1.0], r"shape \(3,\)"),  # no broadcasting of a length-1 vector
        ([[1.0, 2.0, 3.0]], r"shape \(3,\), got shape \(1, 3\)"),
        ([1.0, math.nan, 3.0], "finite"),
        ([1.0, 2.0, math.inf], "finite"),
        (math.nan, "finite"),
        (["a", "b", "c"], "real numbers"),
        ([[1.0, 2.0], [3.0]], "real numbers"),
    ],
)
def test_vectors_reject_bad_shapes_and_values(check, value, message):
    with pytest.raises(ParameterError, match=rf"^{NAME} .*{message}"):
        check(NAME, value, 3)


def test_sign_variants_check_every_entry():
    np.testing.assert_array_equal(checks.non_negative_vector(NAME, [0.0, 1.0, 0.0], 3), [0, 1, 0])
    np.testing.assert_array_equal(checks.vector(NAME, [-1.0, 0.0, 1.0], 3), [-1, 0, 1])
    with pytest.raises(ParameterError, match=rf"^{NAME} must be >= 0 in every entry"):
        checks.non_negative_vector(NAME, [1.0, -1e-300, 1.0], 3)
    with pytest.raises(ParameterError, match=rf"^{NAME} must be >= 0 in every entry"):
        checks.non_negative_vector(NAME, -1.0, 3)
    with pytest.raises(ParameterError, match=rf"^{NAME} must be > 0 in every entry"):
        checks.positive_vector(NAME, [1.0, 0.0, 1.0], 3)
    with pytest.raises(ParameterError, match=rf"^{NAME} must be > 0 in every entry"):
        checks.positive_vector(NAME, 0.0, 3)


@given(arrays(np.float64, 5, elements=finite))
def test_vector_keeps_any_finite_values(values):
    out = checks.vector(NAME, values, 5)
    np.testing.assert_array_equal(out, values)
    if np.all(values >= 0.0):
        np.testing.assert_array_equal(checks.non_negative_vector(NAME, values, 5), values)
    else:
        with raises_naming():
            checks.non_negative_vector(NAME, values, 5)
    if np.all(values > 0.0):
        np.testing.assert_array_equal(checks.positive_vector(NAME, values, 5), values)
    else:
        with raises_naming():
            checks.positive_vector(NAME, values, 5)


# --- unit_vector ----------------------------------------------------------------------------


@given(vectors3)
def test_unit_vector_has_norm_one_and_keeps_the_direction(value):
    norm = float(np.linalg.norm(value))
    assume(norm >= 1e-6)
    out = checks.unit_vector(NAME, value)
    assert_read_only_float_array(out, (3,))
    assert float(np.linalg.norm(out)) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(out * norm, value, rtol=1e-12, atol=1e-9 * norm)


def test_unit_vector_of_another_size_and_of_a_list():
    out = checks.unit_vector(NAME, [3, 0, 4, 0, 0], size=5)
    assert_read_only_float_array(out, (5,))
    np.testing.assert_allclose(out, [0.6, 0.0, 0.8, 0.0, 0.0], rtol=1e-15)
    # A scalar is broadcast by vector(): 2 → (1, 1, 1) / √3.
    np.testing.assert_allclose(checks.unit_vector(NAME, 2.0), np.full(3, 1.0 / math.sqrt(3.0)))


@pytest.mark.parametrize(
    "value, message",
    [
        ([0.0, 0.0, 0.0], "non-zero"),
        ([1e-10, 0.0, 0.0], "non-zero"),
        ([1.0, 0.0], r"shape \(3,\)"),
        ([math.nan, 1.0, 0.0], "finite"),
        ([math.inf, 0.0, 0.0], "finite"),
    ],
)
def test_unit_vector_rejects_zero_short_and_non_finite(value, message):
    with pytest.raises(ParameterError, match=rf"^{NAME} .*{message}"):
        checks.unit_vector(NAME, value)


# --- spd_matrix -----------------------------------------------------------------------------


@given(arrays(np.float64, 3, elements=st.floats(1e-3, 1e3)))
def test_spd_matrix_accepts_scalar_diagonal_and_full_forms_alike(diagonal):
    from_diagonal = checks.spd_matrix(NAME, diagonal)
    from_full = checks.spd_matrix(NAME, np.diag(diagonal))
    assert_read_only_float_array(from_diagonal, (3, 3))
    assert_read_only_float_array(from_full, (3, 3))
    np.testing.assert_array_equal(from_diagonal, np.diag(diagonal))
    np.testing.assert_array_equal(from_full, from_diagonal)
    s = float(diagonal[0])
    from_scalar = checks.spd_matrix(NAME, s)
    assert_read_only_float_array(from_scalar, (3, 3))
    np.testing.assert_array_equal(from_scalar, s * np.eye(3))
    np.testing.assert_array_equal(checks.spd_matrix(NAME, [s, s, s]), from_scalar)


@given(arrays(np.float64, (3, 3), elements=st.floats(-10.0, 10.0)), st.floats(0.01, 10.0))
def test_spd_matrix_accepts_any_symmetric_positive_definite_matrix(A, shift):
    M = A @ A.T + shift * np.eye(3)  # SPD, smallest eigenvalue >= shift
    M = (M + M.T) / 2.0  # exactly symmetric
    out = checks.spd_matrix(NAME, M)
    assert_read_only_float_array(out, (3, 3))
    np.testing.assert_array_equal(out, M)
    # Its negative is rejected, with or without allow_zero.
    with raises_naming():
        checks.spd_matrix(NAME, -M)
    with raises_naming():
        checks.spd_matrix(NAME, -M, allow_zero=True)


def test_spd_matrix_is_a_copy():
    M = np.diag([1.0, 2.0, 3.0])
    out = checks.spd_matrix(NAME, M)
    assert not np.shares_memory(out, M)
    M[0, 0] = 50.0
    assert out[0, 0] == 1.0


def test_spd_matrix_of_another_size():
    out = checks.spd_matrix(NAME, [[2.0, 1.0], [1.0, 2.0]], size=2)
    assert_read_only_float_array(out, (2, 2))
    assert_read_only_float_array(checks.spd_matrix(NAME, 4.0, size=6), (6, 6))
    np.testing.assert_array_equal(checks.spd_matrix(NAME, [1.0, 2.0], size=2), np.diag([1, 2]))


def test_spd_matrix_allow_zero_admits_semi_definite_only():
    semi = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]])  # eigenvalues 0, 2, 2
    for value in (0.0, [0.0, 1.0, 2.0], semi):
        with pytest.raises(ParameterError, match=rf"^{NAME} must be symmetric positive definite"):
            checks.spd_matrix(NAME, value)
        out = checks.spd_matrix(NAME, value, allow_zero=True)
        assert_read_only_float_array(out, (3, 3))
    np.testing.assert_array_equal(checks.spd_matrix(NAME, 0.0, allow_zero=True), np.zeros((3, 3)))
    with pytest.raises(ParameterError, match=rf"^{NAME} must be symmetric positive semi-definite"):
        checks.spd_matrix(NAME, [1.0, -0.1, 1.0], allow_zero=True)


@pytest.mark.parametrize(
    "value, message",
    [
        (-1.0, "positive definite"),
        ([1.0, 2.0], r"diagonal must have shape \(3,\)"),
        ([[1.0, 0.0], [0.0, 1.0]], r"shape \(3, 3\)"),
        (np.ones((3, 3, 3)), r"shape \(3, 3\)"),
        ([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "symmetric"),
        ([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "positive definite"),  # indefinite
        (math.nan, "finite"),
        ([1.0, math.inf, 1.0], "finite"),
        ("abc", "real 3x3 matrix"),
        ([[1.0, 0.0], [0.0]], "real 3x3 matrix"),
    ],
)
def test_spd_matrix_rejects_bad_matrices(value, message):
    with pytest.raises(ParameterError, match=rf"^{NAME} .*{message}"):
        checks.spd_matrix(NAME, value)


# --- rotation_matrix ------------------------------------------------------------------------


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


@given(vectors3, st.floats(-math.pi, math.pi))
def test_rotation_matrix_accepts_every_rotation_as_a_read_only_copy(axis, angle):
    assume(np.linalg.norm(axis) > 1e-3)
    R = rodrigues(axis, angle)
    out = checks.rotation_matrix(NAME, R)
    assert_read_only_float_array(out, (3, 3))
    np.testing.assert_array_equal(out, R)
    assert not np.shares_memory(out, R)


def test_rotation_matrix_accepts_nested_lists():
    out = checks.rotation_matrix(NAME, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert_read_only_float_array(out, (3, 3))


@pytest.mark.parametrize(
    "value, message",
    [
        (np.diag([1.0, 1.0, -1.0]), "determinant"),  # a reflection
        (-np.eye(3), "determinant"),  # the point reflection
        (2.0 * np.eye(3), "orthonormal"),
        (np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "orthonormal"),
        (np.eye(2), "3x3"),
        (np.eye(4), "3x3"),
        (np.full((3, 3), math.nan), "finite"),
        (1.0, "3x3"),
        (None, "3x3"),
    ],
)
def test_rotation_matrix_rejects_what_is_not_a_proper_rotation(value, message):
    with pytest.raises(ParameterError, match=rf"^{NAME} .*{message}"):
        checks.rotation_matrix(NAME, value)


@pytest.mark.parametrize("value", ["abc", [[1, 0, 0], [0, 1], [0, 0, 1]]], ids=["str", "ragged"])
def test_rotation_matrix_names_the_parameter_for_a_non_numeric_value(value):
    with raises_naming():
        checks.rotation_matrix(NAME, value)
