"""The least-squares solve of the impacts (walktune.contact.lstsq) against numpy.linalg.lstsq itself."""
from __future__ import annotations

import numpy as np
import pytest

from walktune.contact.lstsq import lstsq_vector


@pytest.mark.parametrize(("m", "n", "rank"), [(5, 5, 5), (9, 4, 4), (3, 7, 3), (6, 6, 4), (9, 9, 2), (1, 3, 1)])
def test_the_solution_is_numpys_bit_for_bit(m, n, rank):
    """Square, over- and underdetermined, rank-deficient systems (rcond as the impacts use it and a tiny
    default): the same doubles as numpy.linalg.lstsq's solution, also for a transposed (Fortran-order) a."""
    rng = np.random.default_rng(m * 100 + n * 10 + rank)
    for _ in range(20):
        a = rng.normal(size=(m, rank)) @ rng.normal(size=(rank, n))
        b = rng.normal(size=m)
        for mat in (a, np.asfortranarray(a), a.T.copy().T):
            for rcond in (1e-10, 1e-15):
                got = lstsq_vector(mat, b, rcond=rcond)
                want = np.linalg.lstsq(mat, b, rcond=rcond)[0]
                assert got.shape == want.shape and np.array_equal(got, want)




def test_nan_input_behaves_as_numpys_lstsq_without_reaching_the_routine():
    """NaN in a or b goes to numpy.linalg.lstsq itself, never to the private routine (gelsd was seen not
    to return on such input): NaN in b gives numpy's NaN solution, NaN in a numpy's LinAlgError."""
    a = np.eye(3)
    b = np.array([1.0, np.nan, 0.0])
    assert np.array_equal(lstsq_vector(a, b, rcond=1e-10), np.linalg.lstsq(a, b, rcond=1e-10)[0], equal_nan=True)
    bad_a = np.where(a > 0, np.nan, 0.0)
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.lstsq(bad_a, np.ones(3), rcond=1e-10)
    with pytest.raises(np.linalg.LinAlgError):
        lstsq_vector(bad_a, np.ones(3), rcond=1e-10)


def test_finite_entries_whose_sum_overflows_give_numpys_solution():
    """The finiteness check sums the entries: finite entries whose sum overflows take numpy's own lstsq
    (the same solution), infinite ones too (numpy's error or its non-finite answer, as before)."""
    a = np.diag([1e308, 1e308, 1.0])
    b = np.array([1e308, 1e308, 2.0])
    assert np.array_equal(lstsq_vector(a, b, rcond=1e-10), np.linalg.lstsq(a, b, rcond=1e-10)[0])
    with pytest.raises(np.linalg.LinAlgError):
        lstsq_vector(np.diag([np.inf, 1.0]), np.ones(2), rcond=1e-10)
