import numpy as np
import pytest

from pathlearn._validation import as_count, as_positive, as_real, as_signal, as_vector, check_dt
from pathlearn.errors import NonFiniteError, ShapeError


def test_as_signal_copies_and_checks():
    x = [[1, 2], [3, 4]]
    out = as_signal("u", x, n_joints=2, min_samples=2)
    assert out.dtype == np.float64 and out.shape == (2, 2)
    arr = np.zeros((3, 2))
    assert as_signal("u", arr) is not arr
    with pytest.raises(ShapeError, match="u: expected at least 5 samples"):
        as_signal("u", arr, min_samples=5)
    with pytest.raises(ShapeError, match=r"u: expected an array \(n_samples, n_joints\) of real numbers"):
        as_signal("u", [["a", None]])


def test_as_vector_broadcasts_scalars_and_names_bad_elements():
    np.testing.assert_array_equal(as_vector("kp", 2.0, size=3), [2.0, 2.0, 2.0])
    with pytest.raises(NonFiniteError, match="kp: element 1 is nan"):
        as_vector("kp", [1.0, np.nan])
    with pytest.raises(ShapeError, match="kp: expected 3 values, got 2"):
        as_vector("kp", [1.0, 2.0], size=3)


def test_scalars():
    assert as_count("n_g", np.int64(7), minimum=1) == 7
    for bad in (True, 2.5, "3", 0):
        with pytest.raises(ValueError, match="n_g: expected an integer >= 1"):
            as_count("n_g", bad, minimum=1)
    assert as_positive("noise", 0.0, allow_zero=True) == 0.0
    with pytest.raises(ValueError, match="noise: expected a finite number > 0"):
        as_positive("noise", 0.0)
    with pytest.raises(ValueError, match="dt: expected a sample period of 0.008 s, got 0.016 s"):
        check_dt("dt", 0.016, expected=0.008)


def test_as_real_takes_any_sign_and_names_the_unit():
    assert as_real("offset", np.float32(-2.5), unit="(s)") == -2.5
    assert as_real("offset", 7) == 7.0
    with pytest.raises(ValueError, match=r"offset: expected a real number \(s\), got '1' \(str\)"):
        as_real("offset", "1", unit="(s)")
    with pytest.raises(ValueError, match=r"offset: expected a real number, got True \(bool\)"):
        as_real("offset", True)
    with pytest.raises(ValueError, match=r"offset: expected a finite number \(s\), got nan"):
        as_real("offset", float("nan"), unit="(s)")
    with pytest.raises(ValueError, match=r"offset: expected a finite number, got inf"):
        as_real("offset", float("inf"))
    with pytest.raises(ValueError, match=r"offset: expected a real number, got \[1.0\]"):
        as_real("offset", [1.0])
