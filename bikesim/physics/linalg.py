"""Small dense linear algebra for the numeric core (numba, in place, no
allocation): LU with partial pivoting and its solves, and a Gaussian
elimination for the outputs' few free accelerations."""

from numba import njit

from bikesim.physics.layout import HOT


@njit(**HOT)
def lu_factor(A, piv, n):
    """In-place LU with partial pivoting; returns False if singular."""
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    return True


@njit(**HOT)
def lu_solve(A, piv, b, n):
    """Solve A x = b in place (A from lu_factor)."""
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


@njit(**HOT)
def lu_solve_transposed(A, piv, b, n):
    """Solve A^T x = b in place (A from lu_factor, P A = L U)."""
    # U^T z = b
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[j, i] * b[j]
        b[i] = s / A[i, i]
    # L^T y = z
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[j, i] * b[j]
        b[i] = s
    # x = P^T y
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp


@njit(**HOT)
def solve_small(A, b, n):
    """Solve a small dense system in place by Gaussian elimination."""
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if A[p, k] == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
    return True

