"""Rigid motions in the unified revolute/prismatic form (paper section 4).

A joint's unit twist is the paper's normalised Plücker line ``l = [w n̂; m̂]``
(eq. 9): with the normalised joint variable ``q = r θ`` (eq. 4) a revolute joint
at distance ``r = 1/w`` from the reference origin turns by ``θ = w q`` and moves
the origin along ``m̂`` at unit speed; at ``w = 0`` it is the prismatic joint
sliding along ``m̂`` (eq. 7). The exponential below is written with
``sin(wq)/w``, ``(1 - cos wq)/w`` and ``(wq - sin wq)/w`` evaluated by series
near ``wq = 0``, so that it is exact at ``w = 0`` and continuous in ``w``.

Conventions: a twist is ``[ω; v]`` (shape ``(..., 6)``), ``ω`` the angular
velocity (1/m per unit of q for a normalised joint), ``v`` the velocity of the
point at the reference origin. Poses are 4x4 homogeneous matrices. Lengths in
metres. All functions are pure and take arrays; a leading batch axis is allowed
where the docstring says so.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from catalog.geometry import cross

FloatArray = NDArray[np.float64]

_SERIES = 1e-4  # below this |x| the series forms are used (error < 1e-20 relative)
_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


def skew(v: ArrayLike) -> FloatArray:
    """``[v]×`` of vectors ``(..., 3)``: shape ``(..., 3, 3)``."""
    a = np.asarray(v, dtype=np.float64)
    out = np.zeros((*a.shape[:-1], 3, 3))
    out[..., 0, 1] = -a[..., 2]
    out[..., 0, 2] = a[..., 1]
    out[..., 1, 0] = a[..., 2]
    out[..., 1, 2] = -a[..., 0]
    out[..., 2, 0] = -a[..., 1]
    out[..., 2, 1] = a[..., 0]
    return out


def _over_w(
    w: ArrayLike,
    q: ArrayLike,
    exact: Callable[[FloatArray], FloatArray],
    series: Callable[[FloatArray], FloatArray],
) -> FloatArray:
    """``exact(wq) / w``, and ``q * series(wq)`` where ``|wq|`` is below ``_SERIES``
    (so that the value at ``w = 0`` is exact); arrays broadcast.

    Each form is evaluated over the whole array and only when some element needs it.
    """
    w_ = np.asarray(w, dtype=np.float64)
    q_ = np.asarray(q, dtype=np.float64)
    x = w_ * q_
    return _Near(w_, q_, x)(exact, series)


class _Near:
    """Where ``|wq|`` is below ``_SERIES``, for the forms of :func:`_over_w` at one
    ``w``, ``q`` and ``x = w q``: read once, for every form asked."""

    def __init__(self, w: FloatArray, q: FloatArray, x: FloatArray) -> None:
        self.w, self.q, self.x = w, q, x
        self.small = np.abs(x) < _SERIES
        self.all = bool(self.small.all())
        self.any = self.all or bool(self.small.any())
        self.safe_w: FloatArray | None = None

    def __call__(
        self,
        exact: Callable[[FloatArray], FloatArray],
        series: Callable[[FloatArray], FloatArray],
    ) -> FloatArray:
        """``exact(x) / w``, and ``q * series(x)`` where ``x`` is small."""
        x = self.x
        if self.all:
            return np.asarray(self.q * series(x))
        if not self.any:
            return np.asarray(exact(x) / self.w)
        if self.safe_w is None:
            self.safe_w = np.where(self.small, 1.0, self.w)
        result: FloatArray = np.where(self.small, self.q * series(x), exact(x) / self.safe_w)
        return result


def sin_over(w: ArrayLike, q: ArrayLike) -> FloatArray:
    """``sin(w q) / w``, equal to ``q`` at ``w = 0`` (arrays broadcast)."""
    return _over_w(w, q, np.sin, lambda x: 1.0 - x * x / 6.0 + x**4 / 120.0)


def _versine(x: FloatArray) -> FloatArray:
    out: FloatArray = 2.0 * np.sin(x / 2.0) ** 2
    return out


def _versine_series(x: FloatArray) -> FloatArray:
    out: FloatArray = x / 2.0 - x**3 / 24.0 + x**5 / 720.0
    return out


def _excess(x: FloatArray) -> FloatArray:
    out: FloatArray = x - np.sin(x)
    return out


def _excess_series(x: FloatArray) -> FloatArray:
    out: FloatArray = x * x / 6.0 - x**4 / 120.0 + x**6 / 5040.0
    return out


def versine_over(w: ArrayLike, q: ArrayLike) -> FloatArray:
    """``(1 - cos(w q)) / w = 2 sin²(w q / 2) / w``, equal to 0 at ``w = 0``."""
    return _over_w(w, q, _versine, _versine_series)


def excess_over(w: ArrayLike, q: ArrayLike) -> FloatArray:
    """``(w q - sin(w q)) / w``, equal to 0 at ``w = 0``."""
    return _over_w(w, q, _excess, _excess_series)


class TwistParts(NamedTuple):
    """What :func:`exp_twist` reads of twists ``(..., 6)`` whatever ``q``: the twists,
    ``w = |ω|`` ``(...)``, and ``K = [ω / w]×`` and ``K²`` ``(..., 3, 3)``."""

    twist: FloatArray
    w: FloatArray
    K: FloatArray
    K2: FloatArray

    def take(self, index: NDArray[np.int64]) -> TwistParts:
        """The parts of the twists at ``index`` (along the first axis)."""
        return TwistParts(self.twist[index], self.w[index], self.K[index], self.K2[index])


def twist_parts(twist: ArrayLike) -> TwistParts:
    """:class:`TwistParts` of twists ``(..., 6)``, for :func:`exp_parts`."""
    t = np.asarray(twist, dtype=np.float64)
    omega = t[..., :3]
    w = np.sqrt(np.add.reduce(omega * omega, axis=-1))  # np.linalg.norm(omega, axis=-1)
    n = omega / np.where(w > 0.0, w, 1.0)[..., None]
    K = skew(n)
    return TwistParts(t, w, K, K @ K)


def exp_twist(twist: ArrayLike, q: ArrayLike) -> FloatArray:
    """``exp([twist] q)``: the pose reached by moving ``q`` along ``twist``.

    ``twist`` ``(..., 6)`` = ``[ω; v]`` with ``|ω| = w`` (any w ≥ 0, 0 for a
    translation), ``q`` ``(...)``. Returns ``(..., 4, 4)``. Exact at ``w = 0``.
    """
    return exp_parts(twist_parts(twist), q)


def exp_parts(parts: TwistParts, q: ArrayLike) -> FloatArray:
    """:func:`exp_twist` of the twists of ``parts`` (:func:`twist_parts`), the same
    numbers: twists used at many ``q`` are taken apart once."""
    t, w, K, K2 = parts
    v = t[..., 3:]
    q_ = np.asarray(q, dtype=np.float64)
    x = w * q_
    lead = x.shape
    out = np.zeros((*lead, 4, 4))
    R = out[..., :3, :3]
    np.add(_EYE3, np.sin(x)[..., None, None] * K, out=R)
    R += (1.0 - np.cos(x))[..., None, None] * K2
    near = _Near(w, q_, x)
    V = q_[..., None, None] * _EYE3
    V = V + near(_versine, _versine_series)[..., None, None] * K
    V += near(_excess, _excess_series)[..., None, None] * K2
    out[..., :3, 3] = np.einsum("...ij,...j->...i", V, v)
    out[..., 3, 3] = 1.0
    return out


def adjoint(T: ArrayLike) -> FloatArray:
    """Adjoint ``(..., 6, 6)`` of poses ``(..., 4, 4)`` acting on twists ``[ω; v]``."""
    M = np.asarray(T, dtype=np.float64)
    R = M[..., :3, :3]
    p = M[..., :3, 3]
    out = np.zeros((*M.shape[:-2], 6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    out[..., 3:, :3] = skew(p) @ R
    return out


def transform_twists(T: ArrayLike, twists: ArrayLike) -> FloatArray:
    """Twists ``(..., 6)`` carried by the poses ``T`` ``(..., 4, 4)``: ``Ad(T) twist``."""
    M = np.asarray(T, dtype=np.float64)
    t = np.asarray(twists, dtype=np.float64)
    R = M[..., :3, :3]
    p = M[..., :3, 3]
    omega = np.einsum("...ij,...j->...i", R, t[..., :3])
    v = np.einsum("...ij,...j->...i", R, t[..., 3:]) + cross(p, omega)
    out: FloatArray = np.concatenate([omega, v], axis=-1)
    return out


def bracket(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Lie bracket of twists ``[a, b] = (ωa × ωb, ωa × vb - ωb × va)``, shape ``(..., 6)``."""
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    omega = cross(x[..., :3], y[..., :3])
    v = cross(x[..., :3], y[..., 3:]) - cross(y[..., :3], x[..., 3:])
    out: FloatArray = np.concatenate([omega, v], axis=-1)
    return out


def pose_error(T: ArrayLike) -> FloatArray:
    """Twist coordinates ``(..., 6)`` of how far poses ``(..., 4, 4)`` are from identity.

    The rotation vector (the exact log of the rotation) and the translation: zero
    exactly at the identity, and its derivative there is the twist of the motion,
    which makes it the residual of the closure equations.
    """
    M = np.asarray(T, dtype=np.float64)
    R = M[..., :3, :3]
    axial = 0.5 * np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
        axis=-1,
    )
    s = np.linalg.norm(axial, axis=-1)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(s, c)
    factor = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 1.0 + s * s / 6.0)
    rotvec = axial * factor[..., None]
    out: FloatArray = np.concatenate([rotvec, M[..., :3, 3]], axis=-1)
    return out


def invert(T: ArrayLike) -> FloatArray:
    """Inverse of poses ``(..., 4, 4)``."""
    M = np.asarray(T, dtype=np.float64)
    R = M[..., :3, :3]
    p = M[..., :3, 3]
    out = np.zeros_like(M)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    out[..., 3, 3] = 1.0
    return out


def rotation_onto(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The rotation ``(3, 3)`` that turns the direction ``a`` ``(3,)`` onto the unit
    vector ``b`` ``(3,)`` about their common normal (a half turn about x when they
    are opposite; the identity when they agree)."""
    u = np.asarray(a, dtype=np.float64)
    v = np.asarray(b, dtype=np.float64)
    u = u / np.linalg.norm(u)
    axis = cross(u, v)
    s, c = float(np.linalg.norm(axis)), float(u @ v)
    if s < 1e-12:
        return _EYE3.copy() if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = skew(axis / s)
    out: FloatArray = _EYE3 + s * k + (1.0 - c) * (k @ k)
    return out
