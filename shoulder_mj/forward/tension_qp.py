"""Exact solver of the tracking controller's tension QP without the stability cone (SPEC §6,
Eq 3.13; `tracking`):

    min ½ fᵀ E f   s.t.  A f = b,  l ≤ f ≤ u       (E diagonal, positive; A: k × n, k ≪ n)

by a primal-dual active-set method (Hintermüller, Ito and Kunisch 2002, SIAM J Optim 13:865)
warm-started from the previous step's active set. For a guess of the strings held at their
lower and upper bounds the KKT conditions are linear: the free strings are f_F = E_F⁻¹ A_Fᵀ y
with y solving the k × k system (A_F E_F⁻¹ A_Fᵀ) y = b - A_B f_B (Cholesky). The guess is then
corrected, all at once, where a free string leaves its bounds or a held string's multiplier
(E f - Aᵀ y) has the wrong sign; when nothing changes, every KKT condition holds and f is the
optimum (the cost is strictly convex, so it is unique) to rounding. The method can cycle, and
the system is singular when fewer than k strings are free: it then reports no convergence and
the caller solves otherwise (ProxSuite).
"""

from __future__ import annotations

import numpy as np
from numba import njit

AT_LOWER, FREE, AT_UPPER = -1, 0, 1


@njit(cache=True, error_model="numpy")
def cholesky_solve(matrix: np.ndarray, rhs: np.ndarray) -> bool:
    """Solve the symmetric positive definite `matrix` y = rhs in place (matrix becomes its
    Cholesky factor, rhs becomes y); False where a pivot is not positive (relative 1e-13 of the
    largest diagonal entry)."""
    k = rhs.size
    scale = 0.0
    for i in range(k):
        scale = max(scale, matrix[i, i])
    for j in range(k):
        pivot = matrix[j, j]
        for p in range(j):
            pivot -= matrix[j, p] * matrix[j, p]
        if not pivot > 1e-13 * scale:
            return False
        pivot = np.sqrt(pivot)
        matrix[j, j] = pivot
        for i in range(j + 1, k):
            total = matrix[i, j]
            for p in range(j):
                total -= matrix[i, p] * matrix[j, p]
            matrix[i, j] = total / pivot
    for i in range(k):  # L z = rhs, then Lᵀ y = z
        total = rhs[i]
        for p in range(i):
            total -= matrix[i, p] * rhs[p]
        rhs[i] = total / matrix[i, i]
    for i in range(k - 1, -1, -1):
        total = rhs[i]
        for p in range(i + 1, k):
            total -= matrix[p, i] * rhs[p]
        rhs[i] = total / matrix[i, i]
    return True


@njit(cache=True, error_model="numpy")
def solve_tension_qp(weight: np.ndarray, rows: np.ndarray, rhs: np.ndarray, lower: np.ndarray,
                     upper: np.ndarray, state: np.ndarray, max_iterations: int
                     ) -> tuple[np.ndarray, int, bool]:
    """The optimum f of the QP above (weight: the diagonal of E) from the active set `state`
    (per string AT_LOWER, FREE or AT_UPPER), updated in place to the solution's. Returns
    (f, iterations, converged)."""
    n, k = weight.size, rhs.size
    f = np.empty(n)
    for iteration in range(1, max_iterations + 1):
        multipliers = rhs.copy()  # b less the held strings' part, then y
        for i in range(n):
            if state[i] != FREE:
                f[i] = lower[i] if state[i] == AT_LOWER else upper[i]
                for r in range(k):
                    multipliers[r] -= rows[r, i] * f[i]
        matrix = np.zeros((k, k))
        for i in range(n):
            if state[i] == FREE:
                for r in range(k):
                    scaled = rows[r, i] / weight[i]
                    for s in range(r + 1):
                        matrix[r, s] += scaled * rows[s, i]
        for r in range(k):
            for s in range(r):
                matrix[s, r] = matrix[r, s]
        if not cholesky_solve(matrix, multipliers):
            return f, iteration, False
        changed = False
        for i in range(n):
            gradient = 0.0  # (Aᵀ y)_i
            for r in range(k):
                gradient += rows[r, i] * multipliers[r]
            if state[i] == FREE:
                f[i] = gradient / weight[i]
                tolerance = 1e-12 * (abs(lower[i]) + abs(upper[i]) + 1.0)
                if f[i] < lower[i] - tolerance:
                    state[i], changed = AT_LOWER, True
                elif f[i] > upper[i] + tolerance:
                    state[i], changed = AT_UPPER, True
            else:  # the bound's multiplier E f - Aᵀ y: ≥ 0 at the lower, ≤ 0 at the upper
                push = weight[i] * f[i] - gradient
                tolerance = 1e-12 * (abs(weight[i] * f[i]) + abs(gradient) + 1e-9)
                if (state[i] == AT_LOWER and push < -tolerance) or (
                        state[i] == AT_UPPER and push > tolerance):
                    state[i], changed = FREE, True
        if not changed:
            return f, iteration, True
    return f, max_iterations, False
