"""The numeric core's one rank and tolerance policy (docs/KINEMATICS.md, "Tolerances").

Every matrix the core decomposes is dimensionless: angular rows of twists are
multiplied by the design's length scale ``L`` and translations divided by it
(:mod:`catalog.kinematics.mobility`), so unit twists, closure Jacobians and
end-effector twist sets have entries of order one. On such a matrix:

- a singular value counts towards the rank when it exceeds
  ``RANK_RTOL * max(σ_max, reference)``: relative to the largest singular value,
  and, where the caller knows the natural size of the entries (``reference = 1``
  for sets of unit twists), never below that size's share, so that a set of
  twists that is zero but for rounding noise has rank 0;
- ``RANK_RTOL = 10 * ANGLE_TOL``: the geometry calls two axes parallel (or
  meeting) when they are within ``ANGLE_TOL`` (relative to ``L`` for lengths),
  and a design whose axes are off by that much gives singular values of that
  order; the factor 10 leaves room for several such axes in one loop, and sits
  well inside the gap seen on the seeds and SerRobLib (smallest kept singular
  value 4e-4, largest dropped 2e-16);
- the structure equations count as closed when their dimensionless residual is
  below ``CLOSURE_TOL = ANGLE_TOL``: a motion of size ``h`` (over ``L``) of a design
  whose geometry is within ``ANGLE_TOL`` of a mobile one leaves a residual of at
  most about ``ANGLE_TOL * h``, and a real failure to close (another branch, a rigid
  structure) leaves ``h²``, 1e-5 at the smallest step used;
- least squares (the Gauss-Newton steps) are damped at the rank threshold, so a
  step never runs far along a direction the rank calls null;
- the Levenberg-Marquardt loops that close a design's legs share one damping
  schedule (``DAMPING_START``, :func:`next_damping`, ``DAMPING_LIMIT``);
- the checks along a followed motion (orientation kept, a point at rest, a
  bracket in the span) use ``MOTION_TOL = RANK_RTOL`` (dimensionless).

Direction sets compared as geometry (are these unit directions in one plane?)
use the design's angular tolerance itself, through ``rtol=tol.angle``.
All functions are pure; shapes are given per function.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from catalog.geometry import ANGLE_TOL

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Values = NDArray[np.floating[Any]]

#: relative singular-value threshold for ranks of dimensionless matrices
RANK_RTOL = 10.0 * ANGLE_TOL
#: dimensionless closure residual (|rotation| + |translation| / L) counted as closed
CLOSURE_TOL = ANGLE_TOL
#: dimensionless tolerance of the checks along a followed motion
MOTION_TOL = RANK_RTOL
#: below this a dimensionless matrix is zero whatever the reference (a guard for 0/0)
_FLOOR = 1e-300


def cutoff(s: Values, reference: float | None = None, rtol: float = RANK_RTOL) -> FloatArray:
    """The singular-value threshold for singular values ``s`` ``(..., k)`` (descending).

    ``rtol * max(s[..., 0], reference)``, shape ``(..., 1)``; ``reference`` is the
    natural size of the matrix (1 for unit twists), None for relative only.
    """
    top = s[..., :1] if s.shape[-1] else np.zeros((*s.shape[:-1], 1))
    if reference is not None:
        top = np.maximum(top, reference)
    out: FloatArray = np.maximum(rtol * top, _FLOOR)
    return out


def count(s: Values, reference: float | None = None, rtol: float = RANK_RTOL) -> IntArray:
    """Ranks ``(...)`` from singular values ``(..., k)`` under the policy."""
    out: IntArray = np.sum(s > cutoff(s, reference, rtol), axis=-1).astype(np.int64)
    return out


def rank(M: FloatArray, reference: float | None = None, rtol: float = RANK_RTOL) -> int:
    """Numerical rank of a dimensionless matrix ``(r, c)`` (0 for an empty one)."""
    if M.size == 0:
        return 0
    return int(count(np.linalg.svd(M, compute_uv=False), reference, rtol))


def ranks(M: FloatArray, of: FloatArray | None = None, reference: float | None = None) -> IntArray:
    """Ranks ``(B,)`` of stacked matrices ``(B, r, c)``, each measured against the largest
    singular value of the matching matrix of ``of`` (default ``M``: a part of a matrix
    is measured against the whole)."""
    if M.shape[-1] == 0 or M.shape[-2] == 0:
        return np.zeros(M.shape[0], dtype=np.int64)
    s = np.linalg.svd(M, compute_uv=False)
    ref = s if of is None else np.linalg.svd(of, compute_uv=False)
    out: IntArray = np.sum(s > cutoff(ref, reference), axis=-1).astype(np.int64)
    return out


def null_space(M: FloatArray, n_cols: int, reference: float | None = None) -> FloatArray:
    """Orthonormal basis ``(n_cols, d)`` of the null space of ``M`` ``(r, n_cols)``."""
    if M.size == 0:
        return np.eye(n_cols)
    _, s, vt = np.linalg.svd(M)
    r = int(count(s, reference))
    basis: FloatArray = vt[r:].T
    return basis


def span(M: FloatArray, reference: float | None = None) -> FloatArray:
    """Orthonormal basis ``(r, k)`` of the column space of ``M`` ``(r, c)``."""
    if M.size == 0:
        return np.zeros((M.shape[0], 0))
    u, s, _ = np.linalg.svd(M, full_matrices=False)
    basis: FloatArray = u[:, : int(count(s, reference))]
    return basis


def solve(M: FloatArray, b: FloatArray) -> FloatArray:
    """:func:`solve_many` for one system ``M`` ``(r, c)``, ``b`` ``(r,)``."""
    x: FloatArray = solve_many(M[None], b[None])[0]
    return x


def solve_many(M: FloatArray, b: FloatArray) -> FloatArray:
    """Minimum-norm least squares damped at the rank threshold, for stacked systems
    ``M`` ``(K, r, c)``, ``b`` ``(K, r)``; returns ``(K, c)``.

    ``x = Mᵀ (M Mᵀ + μ I)⁻¹ b`` with ``μ = (RANK_RTOL)² trace(M Mᵀ)`` (the trace bounds
    σ_max² from above): a singular value well above the rank threshold is solved as
    is (relative error μ/σ²), one below it contributes ``σ/μ`` at most, so a step
    never runs far along a direction the rank calls null (an undamped solve divides
    by it). One small linear solve per system instead of a decomposition.
    """
    gram = M @ np.swapaxes(M, -1, -2)
    rows = gram.shape[-1]
    mu = RANK_RTOL**2 * np.trace(gram, axis1=-2, axis2=-1)
    gram[..., np.arange(rows), np.arange(rows)] += np.maximum(mu, _FLOOR)[..., None]
    y = np.linalg.solve(gram, b[..., None])[..., 0]
    x: FloatArray = np.einsum("kri,kr->ki", M, y)
    return x


def damped_step(M: FloatArray, b: FloatArray, damping: float | FloatArray) -> FloatArray:
    """Levenberg-Marquardt's minimum-norm step ``x = Mᵀ (M Mᵀ + μ I)⁻¹ b`` for ``M``
    ``(..., r, c)``, ``b`` ``(..., r)``, with ``μ = damping`` (a number, or ``(...)``
    one per system); returns ``(..., c)``. Where ``M Mᵀ + damping I`` is singular in
    floating point (a damping too small for the scale of ``M``), ``μ`` is raised to
    the rank threshold's damping of :func:`solve_many`, so that the step is always
    defined."""
    if M.ndim > 2:  # a batch: each system as one alone, the solves shared
        each = np.broadcast_to(np.asarray(damping, dtype=np.float64), M.shape[:-2])
        grams = M @ np.swapaxes(M, -1, -2)
        eye = np.eye(grams.shape[-1])
        try:
            y = np.linalg.solve(grams + each[..., None, None] * eye, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            return np.stack(
                [damped_step(M[k], b[k], float(each[k])) for k in np.ndindex(M.shape[:-2])]
            ).reshape(*M.shape[:-2], M.shape[-1])
        steps: FloatArray = np.einsum("...ri,...r->...i", M, y)
        return steps
    gram = M @ M.T
    rows = len(gram)
    try:
        y = np.linalg.solve(gram + damping * np.eye(rows), b)
    except np.linalg.LinAlgError:
        raised = max(float(damping), RANK_RTOL**2 * float(np.trace(gram)), _FLOOR)
        y = np.linalg.solve(gram + raised * np.eye(rows), b)
    x: FloatArray = M.T @ y
    return x


#: Levenberg-Marquardt's damping ``μ`` of :func:`damped_step` in the loops that
#: close a design (``catalog.io.parroblib.close_loops``, the synthesis's
#: ``catalog.synthesis.coupled``): where it starts, and past which a problem is
#: given up (:func:`next_damping` says how it moves)
DAMPING_START = 1e-2
DAMPING_LIMIT = 1e8


def next_damping(damping: FloatArray | float, better: NDArray[np.bool_] | bool) -> FloatArray:
    """The damping ``(...)`` (or a number, then ``()``) after a step of each problem:
    shrunk five times (to no less than 1e-14) where the step lowered the residual
    (``better``), grown ten times where it did not."""
    out: FloatArray = np.where(better, np.maximum(damping * 0.2, 1e-14), damping * 10.0)
    return out
