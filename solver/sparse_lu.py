"""Sparse LU of the film's Reynolds Jacobian, its fill-reducing order computed once per grid.

Every film Newton step, every linearisation and every influence-bush inner solve factorises a
matrix on one fixed pattern: the five-point stencil of the unknown nodes (the ruptured rows are
held as explicit zeros plus the diagonal, so they keep the pattern). SuperLU's minimum-degree
order (``MMD_AT_PLUS_A``) depends on that pattern only, not on the values (explicit zeros
count), and computing it took 8–20 % of each factorisation on the default grid (the
factorisation in the precomputed order 0.80–0.92× SuperLU's own, medians of 41, interleaved,
in three runs). So the order is computed once per pattern, the
matrix is assembled directly in that order, and SuperLU factorises it in its natural order:
the same elimination order, the same threshold pivoting on the original diagonal, the same
fill (``tests/test_reynolds.py`` compares against ``splu(..., permc_spec="MMD_AT_PLUS_A")``).
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["OrderedLU", "OrderedPattern"]


class OrderedLU:
    """SuperLU factors of P A Pᵀ with the solve in the original numbering.

    Parameters
    ----------
    lu : scipy.sparse.linalg.SuperLU
        Factors of the symmetrically permuted matrix A[perm][:, perm].
    perm : ndarray of int
        The permutation: row and column i of the factored matrix are row and column perm[i] of A.
    """

    __slots__ = ("inverse", "lu", "perm")

    def __init__(self, lu, perm: np.ndarray, inverse: np.ndarray) -> None:
        self.lu = lu
        self.perm = perm
        self.inverse = inverse  # argsort(perm)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """x with A x = b, for b of shape (n,) or (n, k)."""
        # take, not fancy indexing: 10× faster on an (n, k) block
        return self.lu.solve(np.asarray(b).take(self.perm, axis=0)).take(self.inverse, axis=0)


class OrderedPattern:
    """The fill-reducing order of one CSC pattern and the map that assembles in that order.

    Parameters
    ----------
    indices, indptr : ndarray of int
        The CSC pattern (sorted row indices in each column).
    n : int
        Matrix size.
    """

    def __init__(self, indices: np.ndarray, indptr: np.ndarray, n: int) -> None:
        nnz = indices.size
        # The order from a matrix on the pattern with no value zero (it depends only on the
        # pattern); diagonally dominant, so that the probe factorisation never pivots off it.
        probe = sp.csc_matrix((np.full(nnz, -1.0), indices, indptr), shape=(n, n))
        probe = sp.csc_matrix(probe + sp.diags(np.full(n, 8.0)))
        order_c = spla.splu(probe, permc_spec="MMD_AT_PLUS_A").perm_c
        # A Pc = A[:, argsort(perm_c)] (SciPy's convention for SuperLU.perm_c)
        self.perm = np.argsort(order_c)
        self.inverse = np.argsort(self.perm)
        slot = sp.csc_matrix((np.arange(1, nnz + 1, dtype=float), indices, indptr), shape=(n, n))
        permuted = sp.csc_matrix(slot[self.perm][:, self.perm])
        permuted.sort_indices()
        self.take = permuted.data.astype(np.int64) - 1  # permuted data = original data[take]
        self.indices = permuted.indices
        self.indptr = permuted.indptr
        self.n = n

    def factorise(self, data: np.ndarray) -> OrderedLU:
        """LU of the matrix whose CSC data (in the original pattern's order) is ``data``.

        Raises
        ------
        RuntimeError
            From SuperLU, when the matrix is exactly singular.
        """
        a = sp.csc_matrix((data[self.take], self.indices, self.indptr), shape=(self.n, self.n))
        return OrderedLU(spla.splu(a, permc_spec="NATURAL"), self.perm, self.inverse)


@functools.lru_cache(maxsize=8)
def _cached(indices: bytes, indptr: bytes, n: int) -> OrderedPattern:
    return OrderedPattern(np.frombuffer(indices, dtype=np.int32), np.frombuffer(indptr, dtype=np.int32), n)


def ordered_pattern(indices: np.ndarray, indptr: np.ndarray, n: int) -> OrderedPattern:
    """The :class:`OrderedPattern` of a CSC pattern, computed once per process and pattern."""
    return _cached(np.asarray(indices, dtype=np.int32).tobytes(),
                   np.asarray(indptr, dtype=np.int32).tobytes(), n)
