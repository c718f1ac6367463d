"""Line geometry of joint axes: Plücker lines, joint natures, frame changes, relations.

Pure numpy functions over arrays; nothing is computed at import time.

Conventions
-----------
* Lengths are in metres, angles in radians.
* Vectors are stored along the last axis: a single vector has shape ``(3,)``, a batch
  of ``N`` vectors shape ``(N, 3)``; most functions broadcast over leading axes.
* A line through point ``p`` with unit direction ``n`` has Plücker coordinates
  ``(n, m)`` with moment ``m = p × n`` (the paper's eq. 12 convention). Then ``|m|`` is
  the distance of the line from the origin, ``n × m`` is the point of the line nearest
  the origin and a point ``x`` lies on the line exactly when ``x × n = m``.
* The paper's joint location (section 4) is the triple ``(n̂, m̂, w)``: for a revolute
  axis at distance ``r`` from the origin ``w = 1/r`` and ``m̂ = m/r``; a prismatic joint
  is the limit ``w = 0``, an R joint at infinity whose sliding direction is ``m̂``.

Tolerances scale with the design: an angular tolerance (:data:`ANGLE_TOL`) is compared
with sines and cosines, and the same number times the length scale of the design
(:func:`length_scale`) is compared with distances. :func:`tolerance_for` builds both.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from enum import StrEnum
from itertools import compress

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ANGLE_TOL",
    "Relation",
    "Tolerance",
    "apply_rigid",
    "apply_rigid_lines",
    "change_reference",
    "choose_reference_point",
    "closest_point",
    "common_point",
    "concurrency_point",
    "concurrent_groups",
    "direction_relation",
    "joint_nature",
    "length_scale",
    "line_distance",
    "line_distances",
    "line_relation",
    "normalised_line",
    "pair_relations",
    "parallel_groups",
    "plucker",
    "reference_natures",
    "rotation_about",
    "tolerance_for",
    "unit",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.intp]

ANGLE_TOL = 1e-7
"""Default angular tolerance (radians) for parallel / perpendicular decisions."""

_TINY_LENGTH = 1e-12
"""Below this a length scale is treated as zero (metres)."""

_TINY_NORM = 1e-300
"""Below this a vector norm is treated as zero by :func:`unit`."""

_NEAR_ORIGIN = 1e-9
"""Default relative distance below which an axis passes through an origin."""

_BASIS = np.eye(3)
_BASIS.flags.writeable = False


# --------------------------------------------------------------------------- tolerances


@dataclass(frozen=True)
class Tolerance:
    """Tolerances for geometric decisions.

    ``angle`` (radians) bounds ``|sin|`` for parallel directions and ``|cos|`` for
    perpendicular ones; ``length`` (metres) bounds distances for intersection,
    coaxiality and concurrency.
    """

    angle: float
    length: float

    def __post_init__(self) -> None:
        for name in ("angle", "length"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"tolerance {name} must be finite and >= 0, got {value!r}")


def _as_points(points: ArrayLike, name: str = "points") -> FloatArray:
    """Return ``points`` as a finite float array of shape ``(N, 3)``."""
    arr = np.asarray(points, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 3), dtype=np.float64)
    if arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {arr.shape}")
    arr = arr.reshape(-1, 3)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    return arr


def _as_vectors(v: ArrayLike, name: str) -> FloatArray:
    """Return ``v`` as a finite float array of shape ``(..., 3)``."""
    arr = np.asarray(v, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    return arr


def _norms(v: FloatArray, keepdims: bool = False) -> FloatArray:
    """Euclidean norms of vectors ``(..., k)`` along the last axis.

    The same values, bit for bit, as ``np.linalg.norm(v, axis=-1)`` (the same
    products and the same reduction), without its dispatch.
    """
    squares = v * v
    if keepdims:
        kept: FloatArray = np.sqrt(np.add.reduce(squares, axis=-1, keepdims=True))
        return kept
    out: FloatArray = np.sqrt(np.add.reduce(squares, axis=-1))
    return out


def cross(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Cross product of vectors ``(..., 3)`` along the last axis, broadcasting.

    The same as ``np.cross`` for 3-vectors, written out so that the many small
    products of the relation and set functions cost less.
    """
    u = np.asarray(a, dtype=np.float64)
    v = np.asarray(b, dtype=np.float64)
    shape = u.shape if u.shape == v.shape else np.broadcast(u, v).shape
    out = np.empty(shape, dtype=np.float64)
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    out[..., 0] = u1 * v2 - u2 * v1
    out[..., 1] = u2 * v0 - u0 * v2
    out[..., 2] = u0 * v1 - u1 * v0
    return out


def length_scale(points: ArrayLike) -> float:
    """Characteristic length (metres) of a set of points of shape ``(N, 3)``.

    The RMS distance of the points from their centroid. When that is below ``1e-12``
    (a single point, or all points equal) the largest norm of the points is used
    instead, and when that is also below ``1e-12`` (all points at the origin, or no
    points at all) the result is ``1.0``. The value is therefore always positive and,
    for the RMS case, invariant under rigid motions of the points.
    """
    pts = _as_points(points)
    if len(pts) == 0:
        return 1.0
    return _length_scale(pts, pts.mean(axis=0))


def _length_scale(pts: FloatArray, centre: FloatArray) -> float:
    """:func:`length_scale` of finite points ``(N, 3)``, ``N >= 1``, with their centroid
    ``centre`` ``(3,)`` (``pts.mean(axis=0)``)."""
    centred = pts - centre
    rms = math.sqrt(float(np.add.reduce(centred * centred, axis=1).sum()) / len(pts))
    if rms >= _TINY_LENGTH:
        return rms
    largest = float(_norms(pts).max())
    if largest >= _TINY_LENGTH:
        return largest
    return 1.0


def tolerance_for(points: ArrayLike, angle: float = ANGLE_TOL) -> Tolerance:
    """Tolerance for a design whose characteristic points are ``points`` ``(N, 3)``.

    ``length = angle * length_scale(points)`` (metres); ``angle`` in radians.
    """
    return Tolerance(angle=float(angle), length=float(angle) * length_scale(points))


# ------------------------------------------------------------------------ basic lines


def unit(v: ArrayLike) -> FloatArray:
    """Normalise vectors of shape ``(..., 3)`` along the last axis.

    Raises ``ValueError`` for non-finite input or a vector whose norm is zero or below
    ``1e-300``. Large components do not overflow (the norm is computed after scaling).
    """
    arr = np.asarray(v, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"vectors must have shape (..., 3), got {arr.shape}")
    biggest = np.abs(arr).max(axis=-1, keepdims=True)  # NaN where a component is NaN
    if arr.size and biggest.min() >= _TINY_NORM and biggest.max() < math.inf:
        # every vector finite and its norm (at least its largest component) above 1e-300
        scaled = arr / biggest
        fine: FloatArray = scaled / _norms(scaled, keepdims=True)
        return fine
    if not np.isfinite(biggest).all():
        raise ValueError("cannot normalise a non-finite vector")
    safe = np.where(biggest > 0.0, biggest, 1.0)
    scaled = arr / safe
    norms = _norms(scaled, keepdims=True)
    true_norms = norms * biggest
    bad = (true_norms < _TINY_NORM)[..., 0]
    if np.any(bad):
        where = np.argwhere(np.atleast_1d(bad))
        index = tuple(int(i) for i in where[0]) if arr.ndim > 1 else ()
        at = f" at index {index[0] if len(index) == 1 else index}" if index else ""
        raise ValueError(f"cannot normalise a zero or near-zero vector{at}")
    result: FloatArray = scaled / norms
    return result


def plucker(direction: ArrayLike, point: ArrayLike) -> FloatArray:
    """Plücker coordinates ``[n̂, m]`` of the lines through ``point`` along ``direction``.

    ``direction`` and ``point`` have shape ``(..., 3)`` (broadcast together; ``point``
    in metres). Returns shape ``(..., 6)``: the unit direction ``n̂`` followed by the
    moment ``m = point × n̂`` (metres), whose norm is the distance from the origin.
    """
    n_hat = unit(direction)
    p = _as_vectors(point, "point")
    m = cross(p, n_hat)
    n_b, m_b = np.broadcast_arrays(n_hat, m)
    return np.concatenate([n_b, m_b], axis=-1)


def closest_point(n_hat: ArrayLike, m: ArrayLike) -> FloatArray:
    """Point of each line nearest the origin, ``n̂ × m``, shape ``(..., 3)`` (metres).

    ``n_hat`` must be unit; ``m`` is the moment (metres) with the convention
    ``m = p × n̂``.
    """
    return cross(_as_vectors(n_hat, "n_hat"), _as_vectors(m, "m"))


# ---------------------------------------------------------------------- joint natures


def _perpendicular_unit(s_hat: FloatArray) -> FloatArray:
    """A unit vector perpendicular to each unit ``s_hat`` ``(N, 3)``: ``unit(s × e)``.

    ``e`` is the base axis least aligned with ``s`` (smallest ``|s_k|``, the lowest
    ``k`` on ties), which makes the choice deterministic and well conditioned.
    """
    k = np.abs(s_hat).argmin(axis=-1)
    return unit(cross(s_hat, _BASIS[k]))


def _near_origin_tol(points: FloatArray, tol: float | None) -> float:
    if tol is not None:
        if not (math.isfinite(tol) and tol >= 0.0):
            raise ValueError(f"tol must be finite and >= 0, got {tol!r}")
        return float(tol)
    return max(_NEAR_ORIGIN * length_scale(points), _TINY_LENGTH)


def joint_nature(
    direction: ArrayLike,
    point: ArrayLike,
    prismatic: ArrayLike,
    tol: float | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The paper's joint location ``(n̂, m̂, w)`` of ``N`` joints (section 4, eq. 5, 9).

    Parameters
    ----------
    direction:
        ``(N, 3)`` axis directions of revolute joints, sliding directions ``s`` of
        prismatic joints (any non-zero length).
    point:
        ``(N, 3)`` a point (metres) on each revolute axis; ignored where prismatic.
    prismatic:
        ``(N,)`` booleans.
    tol:
        Distance (metres) below which a revolute axis is taken to pass through the
        origin. Default ``max(1e-9 * length_scale(revolute points), 1e-12)``.

    Returns
    -------
    ``n_hat`` ``(N, 3)``, ``m_hat`` ``(N, 3)``, ``w`` ``(N,)`` (1/metres).

    For a revolute axis at distance ``r = |p × n̂|`` from the origin ``w = 1/r`` and
    ``m̂ = (p × n̂)/r``, so that ``[m̂ × n̂, m̂, n̂]`` is the joint frame of eq. 16 (its
    x axis points from the axis to the origin). A prismatic joint is the R joint at
    infinity sliding along the y axis of that frame (eq. 7, 16): ``w = 0``, ``m̂ = ŝ``
    and ``n̂ = unit(s × e)`` with ``e`` the base axis least aligned with ``s``. Callers
    comparing directions of prismatic joints must use ``m̂`` (the sliding direction).

    Raises ``ValueError`` naming the joint index when a revolute axis passes within
    ``tol`` of the origin: ``w`` would be infinite (the parameter singularity under
    eq. 9). Move the reference frame first (:func:`choose_reference_point`).
    """
    d = _as_vectors(direction, "direction").reshape(-1, 3)
    p = np.asarray(point, dtype=np.float64).reshape(-1, 3)
    pris = np.asarray(prismatic, dtype=bool).reshape(-1)
    if pris.shape != (len(d),) or p.shape != d.shape:
        raise ValueError(
            f"direction {d.shape}, point {p.shape} and prismatic {pris.shape} "
            "must describe the same joints"
        )
    return _natures(unit(d) if len(d) else np.zeros((0, 3)), p, pris, tol)


def _natures(
    n: FloatArray, p: FloatArray, pris: BoolArray, tol: float | None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`joint_nature` of the unit directions ``n`` ``(N, 3)`` (:func:`unit` of the
    given ones), points ``p`` ``(N, 3)`` and flags ``pris`` ``(N,)``; rows are
    independent, so the revolute and the prismatic rows are computed apart."""
    n_count = len(n)
    if pris.all():  # only prismatic joints (or none)
        return (_perpendicular_unit(n) if n_count else n.copy()), n, np.zeros(n_count)
    all_rev = not pris.any()
    n_rev, p_rev = (n, p) if all_rev else (n[~pris], p[~pris])
    if not np.isfinite(p_rev).all():
        raise ValueError("points of revolute joints must be finite")
    m_rev = cross(p_rev, n_rev)
    r = _norms(m_rev)
    _check_off_origin(r, p_rev, tol, pris)
    if all_rev:
        return n_rev, m_rev / r[:, None], 1.0 / r
    rev = ~pris
    n_hat = np.zeros((n_count, 3))
    m_hat = np.zeros((n_count, 3))
    w = np.zeros(n_count)
    s_hat = n[pris]
    m_hat[pris] = s_hat
    n_hat[pris] = _perpendicular_unit(s_hat)
    n_hat[rev] = n_rev
    m_hat[rev] = m_rev / r[:, None]
    w[rev] = 1.0 / r
    return n_hat, m_hat, w


def _check_off_origin(r: FloatArray, p_rev: FloatArray, tol: float | None, pris: BoolArray) -> None:
    """Raise the error of :func:`joint_nature` when a revolute axis, at distance ``r``
    ``(R,)`` from the origin, passes within the tolerance of it (``p_rev`` ``(R, 3)``
    the revolute points, ``pris`` ``(N,)`` the flags of all joints)."""
    nearest = float(r.min())
    if tol is None:
        # the default max(1e-9 L, 1e-12) is at most this, as the length scale L of the
        # points is at most max(4 max|p_k|, 1): only an axis that close needs L itself
        bound = max(_NEAR_ORIGIN * max(4.0 * float(np.abs(p_rev).max()), 1.0), _TINY_LENGTH)
        if nearest > bound:
            return
    limit = _near_origin_tol(p_rev, tol)
    if not nearest > limit:
        close = r <= limit
        index = int(np.flatnonzero(~pris)[np.flatnonzero(close)[0]])
        raise ValueError(
            f"joint {index}: revolute axis passes within {limit:.3g} m of the origin "
            "(w would be infinite); move the reference frame"
        )


def normalised_line(n_hat: ArrayLike, m_hat: ArrayLike, w: ArrayLike) -> FloatArray:
    """The paper's normalised Plücker line ``l = [w n̂; m̂]`` (eq. 9), shape ``(..., 6)``.

    ``n_hat``, ``m_hat`` ``(..., 3)`` unit vectors, ``w`` ``(...)`` in 1/metres. The
    result is finite for prismatic joints (``w = 0``), unlike ``[n̂; m]``.
    """
    n = _as_vectors(n_hat, "n_hat")
    mh = _as_vectors(m_hat, "m_hat")
    ww = np.asarray(w, dtype=np.float64)[..., None]
    wn, mb = np.broadcast_arrays(ww * n, mh)
    return np.concatenate([wn, mb], axis=-1)


def _check_rotation(Q: ArrayLike) -> FloatArray:
    q = np.asarray(Q, dtype=np.float64)
    if q.shape != (3, 3) or not np.all(np.isfinite(q)):
        raise ValueError(f"Q must be a finite 3x3 matrix, got shape {q.shape}")
    if not np.allclose(q.T @ q, np.eye(3), rtol=0.0, atol=1e-9) or np.linalg.det(q) <= 0.0:
        raise ValueError("Q must be a proper rotation matrix (orthonormal, det = +1)")
    return q


def change_reference(
    n_hat: ArrayLike,
    m_hat: ArrayLike,
    w: ArrayLike,
    Q: ArrayLike,
    rho: ArrayLike,
    tol: float | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Express joint locations given in frame b in a frame e (paper eq. 11-15).

    Parameters
    ----------
    n_hat, m_hat:
        ``(N, 3)`` (or ``(..., 3)``) unit vectors of the joint locations in b.
    w:
        ``(N,)`` joint natures in b (1/metres, 0 for prismatic joints).
    Q:
        ``(3, 3)`` orientation of e in b, ``bQe``: its columns are e's axes written in
        b, so ``eQb = Q.T``.
    rho:
        ``(3,)`` position (metres) of e's origin in b, ``bρe``.
    tol:
        Distance (metres) below which the new origin is taken to lie on a revolute
        axis. Default ``max(1e-9 * L, 1e-12)`` with ``L`` the :func:`length_scale` of
        the revolute axes' nearest points and ``rho``.

    Returns
    -------
    ``(e n̂, e m̂, e w)`` with the shapes of the inputs.

    Prismatic joints (``w == 0``) rotate only (eq. 11). For the others
    ``e m = eQb (b m̂ / b w - bρe × b n̂)`` (eq. 14, 15), ``e w = 1/|e m|`` and
    ``e m̂ = e m · e w = e m / |e m|``. (The paper prints ``e m̂ = e m / e w``, a typo:
    ``m̂`` is a unit vector.) Raises ``ValueError`` naming the index when the new
    origin lies on a revolute axis.
    """
    n = _as_vectors(n_hat, "n_hat")
    mh = _as_vectors(m_hat, "m_hat")
    ww = np.asarray(w, dtype=np.float64)
    if n.shape != mh.shape or ww.shape != n.shape[:-1]:
        raise ValueError(
            f"n_hat {n.shape}, m_hat {mh.shape} and w {ww.shape} must describe the same joints"
        )
    if not np.all(np.isfinite(ww)) or np.any(ww < 0.0):
        raise ValueError("w must be finite and >= 0")
    q = _check_rotation(Q)
    r = _as_vectors(rho, "rho")
    if r.shape != (3,):
        raise ValueError(f"rho must have shape (3,), got {r.shape}")
    rev = ww > 0.0
    safe_w = np.where(rev, ww, 1.0)
    m_b = mh / safe_w[..., None]
    moved = m_b - cross(r, n)
    e_n = n @ q
    e_m = np.where(rev[..., None], moved @ q, mh @ q)
    dist = np.linalg.norm(e_m, axis=-1)
    if np.any(rev):
        foot = cross(n[rev], m_b[rev])
        limit = _near_origin_tol(np.vstack([foot.reshape(-1, 3), r[None, :]]), tol)
        close = rev & (dist <= limit)
        if np.any(close):
            where = np.argwhere(np.atleast_1d(close))[0]
            index = int(where[0]) if len(where) == 1 else tuple(int(i) for i in where)
            raise ValueError(
                f"joint {index}: the new origin lies on its revolute axis "
                f"(within {limit:.3g} m); choose another reference point"
            )
    safe_d = np.where(rev, dist, 1.0)
    e_w = np.where(rev, 1.0 / safe_d, 0.0)
    e_mh = np.where(rev[..., None], e_m / safe_d[..., None], e_m)
    return e_n, e_mh, e_w


@functools.cache
def _fibonacci_directions(count: int) -> FloatArray:
    """``count`` unit vectors spread evenly over the sphere (a Fibonacci lattice).

    Kept once computed (read-only).
    """
    i = np.arange(count, dtype=np.float64) + 0.5
    z = 1.0 - 2.0 * i / count
    radius = np.sqrt(1.0 - z * z)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    out = np.stack([radius * np.cos(phi), radius * np.sin(phi), z], axis=1)
    out.flags.writeable = False
    return out


_CANDIDATES = 32
"""Number of candidate offsets examined by :func:`choose_reference_point`."""


def choose_reference_point(
    directions: ArrayLike, points: ArrayLike, prismatic: ArrayLike
) -> FloatArray:
    """A deterministic point (metres, shape ``(3,)``) far from every revolute axis.

    Paper section 5, rule 1: the frame in which joint natures are expressed must have
    no joint axis through its origin. ``directions`` and ``points`` are ``(N, 3)``,
    ``prismatic`` ``(N,)``; prismatic joints (no axis) are ignored.

    Candidates are the centroid ``c`` of the revolute points and ``c + L u_k`` for 32
    fixed directions ``u_k`` spread over the sphere (``L`` the :func:`length_scale` of
    the revolute points); the candidate with the largest minimum distance to the
    revolute axes wins (the first on ties). With no revolute joint the origin is
    returned. Raises ``ValueError`` if every candidate lies on an axis (only possible
    with very many axes).
    """
    d, p, pris = _joint_arrays(directions, points, prismatic)
    if pris.all():  # no revolute joint (or no joint)
        return np.zeros(3)
    if pris.any():
        d, p = d[~pris], p[~pris]
    return _reference_point(unit(d), _as_points(p, "points of revolute joints"))


def reference_natures(
    directions: ArrayLike, points: ArrayLike, prismatic: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(origin, n_hat, m_hat, w)``: the reference point of :func:`choose_reference_point`
    and the joint locations of :func:`joint_nature` about it, the same values, with
    the directions normalised once.

    ``directions``, ``points`` ``(N, 3)``, ``prismatic`` ``(N,)``; ``origin`` ``(3,)``
    (metres, in the frame of the points) and ``(N, 3)``, ``(N, 3)``, ``(N,)`` as
    :func:`joint_nature` returns them for the points relative to ``origin``.
    """
    d, p, pris = _joint_arrays(directions, points, prismatic)
    n = unit(d) if len(d) else np.zeros((0, 3))
    if pris.all():
        origin = np.zeros(3)
    elif pris.any():
        origin = _reference_point(n[~pris], _as_points(p[~pris], "points of revolute joints"))
    else:
        origin = _reference_point(n, _as_points(p, "points of revolute joints"))
    return (origin, *_natures(n, p - origin, pris, None))


def _joint_arrays(
    directions: ArrayLike, points: ArrayLike, prismatic: ArrayLike
) -> tuple[FloatArray, FloatArray, BoolArray]:
    d = _as_vectors(directions, "directions").reshape(-1, 3)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    pris = np.asarray(prismatic, dtype=bool).reshape(-1)
    if p.shape != d.shape or pris.shape != (len(d),):
        raise ValueError("directions, points and prismatic must describe the same joints")
    return d, p, pris


def _reference_point(n: FloatArray, pts: FloatArray) -> FloatArray:
    """:func:`choose_reference_point` of revolute axes (at least one) along the unit
    directions ``n`` ``(R, 3)`` (:func:`unit` of the given ones) through the finite
    points ``pts`` ``(R, 3)``."""
    m = cross(pts, n)
    centre = pts.mean(axis=0)
    scale = _length_scale(pts, centre)
    candidates = np.empty((_CANDIDATES + 1, 3))
    candidates[0] = centre
    np.add(centre, scale * _fibonacci_directions(_CANDIDATES), out=candidates[1:])
    # distance of candidate x from line (n, m): |x × n - m|, by components (candidate, line);
    # the square root of the least square is the least distance
    x = candidates.T[:, :, None]
    nt, mt = n.T, m.T
    g0 = x[1] * nt[2] - x[2] * nt[1] - mt[0]
    g1 = x[2] * nt[0] - x[0] * nt[2] - mt[1]
    g2 = x[0] * nt[1] - x[1] * nt[0] - mt[2]
    squares = g0 * g0
    squares += g1 * g1
    squares += g2 * g2
    nearest = np.sqrt(squares.min(axis=1))
    best = int(nearest.argmax())
    if nearest[best] <= _NEAR_ORIGIN * scale:
        raise ValueError("no candidate reference point avoids every revolute axis")
    chosen: FloatArray = candidates[best]
    return chosen


# -------------------------------------------------------------------------- relations


class Relation(StrEnum):
    """The six, and only six, situations of two joint axes (paper Fig. 6), in the
    order of the figure's legend.

    Each is an orientation (:attr:`orientation`: parallel, perpendicular or general)
    and whether the lines meet (:attr:`intersects`); the serial code's bits
    (:mod:`catalog.topology.serial_code`), the declared constraints
    (:mod:`catalog.model`), the diagrams' glyphs and the characteristic-constraint
    equations are all read from these two.
    """

    GENERAL = "general"
    PERPENDICULAR = "perpendicular"
    PARALLEL = "parallel"
    INTERSECTING = "intersecting"
    PERPENDICULAR_INTERSECTING = "perpendicular-intersecting"
    COAXIAL = "coaxial"

    @property
    def orientation(self) -> str:
        """``parallel``, ``perpendicular`` or ``general``: how the directions stand."""
        return _ORIENTATION[self]

    @property
    def intersects(self) -> bool:
        """Whether the two lines meet (coaxial lines meet everywhere)."""
        return self in (Relation.INTERSECTING, Relation.PERPENDICULAR_INTERSECTING,
                        Relation.COAXIAL)  # fmt: skip

    @classmethod
    def of(cls, orientation: str, intersects: bool) -> Relation:
        """The situation of an orientation and whether the lines meet."""
        return next(r for r in cls if r.orientation == orientation and r.intersects == intersects)


_ORIENTATION = {
    Relation.GENERAL: "general",
    Relation.PERPENDICULAR: "perpendicular",
    Relation.PARALLEL: "parallel",
    Relation.INTERSECTING: "general",
    Relation.PERPENDICULAR_INTERSECTING: "perpendicular",
    Relation.COAXIAL: "parallel",
}


def _normalise_lines(n: ArrayLike, m: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Scale Plücker pairs ``(n, m)`` so that ``|n| = 1`` (the line is unchanged)."""
    nn = _as_vectors(n, "n")
    mm = _as_vectors(m, "m")
    biggest = np.abs(nn).max(axis=-1, keepdims=True)
    if nn.size and biggest.min() >= _TINY_NORM:  # (finite): unit(nn) takes its fast path
        scaled = nn / biggest
        lengths = _norms(scaled, keepdims=True)
        return scaled / lengths, mm / (lengths * biggest)
    n_hat = unit(nn)
    norms = np.linalg.norm(nn / biggest, axis=-1, keepdims=True) * biggest
    return n_hat, mm / norms


def _pair_measures(
    n1: FloatArray, m1: FloatArray, n2: FloatArray, m2: FloatArray, angle: float
) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
    """``(s, c, d, parallel)`` of line pairs with unit directions (all shape ``(...)``)."""
    s = _norms(cross(n1, n2))
    dot = np.add.reduce(n1 * n2, axis=-1)
    c = np.abs(dot)
    parallel = s <= angle
    sign = np.where(dot < 0.0, -1.0, 1.0)
    d_par = _norms(m1 - sign[..., None] * m2)
    recip = np.abs(np.add.reduce(n1 * m2, axis=-1) + np.add.reduce(n2 * m1, axis=-1))
    d_gen = recip / np.where(parallel, 1.0, s)
    d = np.where(parallel, d_par, d_gen)
    return s, c, d, parallel


def _classify(c: FloatArray, d: FloatArray, parallel: BoolArray, tol: Tolerance) -> list[Relation]:
    near = d <= tol.length
    perp = c <= tol.angle
    out: list[Relation] = []
    for par, meet, right in zip(
        np.atleast_1d(parallel).tolist(),
        np.atleast_1d(near).tolist(),
        np.atleast_1d(perp).tolist(),
        strict=True,
    ):
        if par:
            out.append(Relation.COAXIAL if meet else Relation.PARALLEL)
        elif right and meet:
            out.append(Relation.PERPENDICULAR_INTERSECTING)
        elif right:
            out.append(Relation.PERPENDICULAR)
        elif meet:
            out.append(Relation.INTERSECTING)
        else:
            out.append(Relation.GENERAL)
    return out


def line_relation(
    n1: ArrayLike, m1: ArrayLike, n2: ArrayLike, m2: ArrayLike, tol: Tolerance
) -> Relation:
    """Relation of two lines given by Plücker coordinates ``(n, m)`` (each ``(3,)``).

    ``n`` should be unit (it is normalised, with ``m`` scaled alike, if not); ``m`` in
    metres. With ``s = |n1 × n2|`` and ``c = |n1 · n2|``: if ``s <= tol.angle`` the
    lines are parallel and ``d = |m1 - sign(n1·n2) m2|`` is their distance — coaxial
    when ``d <= tol.length``, else parallel. Otherwise ``d = |n1·m2 + n2·m1| / s``;
    the lines intersect when ``d <= tol.length`` and are perpendicular when
    ``c <= tol.angle``, giving perpendicular-intersecting, perpendicular,
    intersecting or general.
    """
    a, ma = _normalise_lines(n1, m1)
    b, mb = _normalise_lines(n2, m2)
    if a.shape != (3,) or b.shape != (3,):
        raise ValueError("line_relation takes single lines; use pair_relations for batches")
    _, c, d, parallel = _pair_measures(a, ma, b, mb, tol.angle)
    return _classify(c, d, parallel, tol)[0]


def direction_relation(n1: ArrayLike, n2: ArrayLike, tol: Tolerance | float) -> Relation:
    """Relation of two directions ``(3,)``, for pairs involving a prismatic joint.

    Only ``parallel`` (``|n1 × n2| <= angle``; opposite directions included),
    ``perpendicular`` (``|n1 · n2| <= angle``) and ``general`` are meaningful: a
    direction has no position, so intersection is not defined. ``tol`` is a
    :class:`Tolerance` or an angle in radians. For a prismatic joint pass its
    sliding direction.
    """
    angle = tol.angle if isinstance(tol, Tolerance) else float(tol)
    a = unit(n1)
    b = unit(n2)
    if a.shape != (3,) or b.shape != (3,):
        raise ValueError("direction_relation takes single directions")
    if float(np.linalg.norm(cross(a, b))) <= angle:
        return Relation.PARALLEL
    if abs(float(a @ b)) <= angle:
        return Relation.PERPENDICULAR
    return Relation.GENERAL


def line_distance(
    n1: ArrayLike, m1: ArrayLike, n2: ArrayLike, m2: ArrayLike, angle: float = ANGLE_TOL
) -> float:
    """Distance (metres) between two lines given by Plücker coordinates (each ``(3,)``).

    For non-parallel lines the length of the common perpendicular,
    ``|n1·m2 + n2·m1| / |n1 × n2|``; for lines within ``angle`` of parallel the
    separation ``|m1 - sign(n1·n2) m2|``.
    """
    return float(line_distances(n1, m1, n2, m2, angle))


def line_distances(
    n1: ArrayLike, m1: ArrayLike, n2: ArrayLike, m2: ArrayLike, angle: float = ANGLE_TOL
) -> FloatArray:
    """:func:`line_distance` of many pairs of lines: ``(..., 3)`` each, broadcast
    together; returns the distances (metres), shape ``(...)``."""
    a, ma = _normalise_lines(n1, m1)
    b, mb = _normalise_lines(n2, m2)
    _, _, d, _ = _pair_measures(a, ma, b, mb, angle)
    return d


def pair_relations(
    n: ArrayLike,
    m: ArrayLike,
    pairs: ArrayLike,
    tol: Tolerance,
    prismatic: ArrayLike | None = None,
) -> list[Relation]:
    """Relations of many pairs of lines at once.

    ``n`` and ``m`` are ``(N, 3)`` Plücker coordinates, ``pairs`` ``(K, 2)`` indices.
    Where ``prismatic`` ``(N,)`` flags either member of a pair, only the directions
    are compared (:func:`direction_relation`); for those rows ``n`` must hold the
    sliding direction and ``m`` is ignored. Returns ``K`` relations in pair order.
    """
    nn, mm = _normalise_lines(n, m)
    nn = nn.reshape(-1, 3)
    mm = mm.reshape(-1, 3)
    idx = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    if len(idx) == 0:
        return []
    if np.any(idx < 0) or np.any(idx >= len(nn)):
        raise ValueError("pair index out of range")
    pris = (
        np.zeros(len(nn), dtype=bool)
        if prismatic is None
        else np.asarray(prismatic, dtype=bool).reshape(-1)
    )
    if pris.shape != (len(nn),):
        raise ValueError("prismatic must have one flag per line")
    i, j = idx[:, 0], idx[:, 1]
    _, c, d, parallel = _pair_measures(nn[i], mm[i], nn[j], mm[j], tol.angle)
    out = _classify(c, d, parallel, tol)
    direction_only = pris[i] | pris[j]
    for k in np.flatnonzero(direction_only).tolist():
        if parallel[k]:
            out[k] = Relation.PARALLEL
        elif c[k] <= tol.angle:
            out[k] = Relation.PERPENDICULAR
        else:
            out[k] = Relation.GENERAL
    return out


# ------------------------------------------------------------------------------- sets

_SCAN = 16
"""Up to this many representatives (or clusters) are compared one by one; beyond,
a :class:`_Grid` of their positions finds the few near a new member."""

_SMALL_SET = 64
"""Up to this many directions :func:`parallel_groups` compares every pair at once, and
up to this many candidate points :func:`_clusters` does."""


class _Grid:
    """Points ``(3,)`` hashed into cubic cells of edge ``size``.

    Every point within ``size / 2`` of a query (in any norm up to the Euclidean one)
    lies in one of the 27 cells around the query's cell, so a neighbour search reads
    those cells only. The grid only narrows the search: callers decide with the
    exact test on what it returns.
    """

    def __init__(self, size: float) -> None:
        self.size = size
        self.cells: dict[tuple[int, int, int], list[int]] = {}

    def _cell(self, x: FloatArray) -> tuple[int, int, int]:
        s = self.size
        a, b, c = x.tolist()
        return (math.floor(a / s), math.floor(b / s), math.floor(c / s))

    def add(self, index: int, x: FloatArray) -> None:
        self.cells.setdefault(self._cell(x), []).append(index)

    def near(self, x: FloatArray) -> list[int]:
        """The indices in the 27 cells around ``x``, ascending."""
        i, j, k = self._cell(x)
        cells = self.cells
        found: list[int] = []
        for a in (i - 1, i, i + 1):
            for b in (j - 1, j, j + 1):
                for c in (k - 1, k, k + 1):
                    members = cells.get((a, b, c))
                    if members:
                        found.extend(members)
        found.sort()
        return found


def _cell_size(radius: float, top: float) -> float:
    """Cell edge of a :class:`_Grid` that finds the points within ``radius``.

    ``2 * radius``, enlarged where needed so that coordinates up to ``top`` in
    magnitude divided by it stay well inside the range of floats (a zero or tiny
    ``radius``).
    """
    return max(2.0 * radius, max(top, 1.0) * 2.0**-40)


def parallel_groups(directions: ArrayLike, tol: Tolerance | float = ANGLE_TOL) -> list[list[int]]:
    """Classes of parallel directions among ``directions`` ``(N, 3)``.

    Opposite directions are parallel. ``tol`` is a :class:`Tolerance` or an angle in
    radians. Directions are taken in index order; each joins the class whose
    representative (its first member) it is closest to, provided
    ``|n × n_rep| <= angle``, and otherwise starts a class. Comparing with a fixed
    representative keeps the partition deterministic and stops a slow drift from
    chaining unrelated directions together. Returns only classes of two or more, each
    sorted, ordered by first index.

    Up to 64 directions the sines of every pair are computed at once. Beyond, and
    beyond a few classes, the representatives are hashed into a grid on the unit
    sphere (cells of 3 × ``angle``, a representative within ``angle`` of ``±n`` has
    a chord of at most √2 × ``angle``), so each direction is compared with the
    representatives near ``n`` and ``-n`` only: O(N) for N directions in few
    directions per neighbourhood, with the same partition as the comparison with
    every representative.
    """
    angle = tol.angle if isinstance(tol, Tolerance) else float(tol)
    if np.size(directions) == 0:
        return []
    d = unit(_as_vectors(directions, "directions").reshape(-1, 3))
    if len(d) <= _SMALL_SET:
        return _parallel_small(d, angle)
    reps: list[int] = []
    classes: list[list[int]] = []
    grid: _Grid | None = None
    for i in range(len(d)):
        if grid is None:
            near = list(range(len(reps)))
        else:
            near = sorted(set(grid.near(d[i]) + grid.near(-d[i])))
        if near:
            s = np.linalg.norm(cross(d[[reps[k] for k in near]], d[i]), axis=1)
            k = int(np.argmin(s))
            if s[k] <= angle:
                classes[near[k]].append(i)
                continue
        reps.append(i)
        classes.append([i])
        if grid is not None:
            grid.add(len(reps) - 1, d[i])
        elif len(reps) > _SCAN:
            grid = _Grid(_cell_size(1.5 * angle, 1.0))
            for k, r in enumerate(reps):
                grid.add(k, d[r])
    return [sorted(c) for c in classes if len(c) >= 2]


def _parallel_small(d: FloatArray, angle: float) -> list[list[int]]:
    """:func:`parallel_groups` of a few unit directions ``d`` ``(N, 3)``: the sines of
    every pair at once (the same numbers as the comparisons one by one), then the
    same classes by the same rule, comparing with every representative."""
    sines = _norms(cross(d[:, None, :], d)).tolist()  # sines[r][i] = |d_r × d_i|
    reps: list[int] = []
    classes: list[list[int]] = []
    for i in range(len(d)):
        if reps:
            s = [sines[r][i] for r in reps]
            k = min(range(len(s)), key=s.__getitem__)  # the first of the smallest
            if s[k] <= angle:
                classes[k].append(i)
                continue
        reps.append(i)
        classes.append([i])
    return [c for c in classes if len(c) >= 2]


def _cross_matrices(n: FloatArray) -> FloatArray:
    """``[n]×`` for each row of ``n`` ``(N, 3)``: shape ``(N, 3, 3)``."""
    out = np.zeros((len(n), 3, 3))
    out[:, 0, 1], out[:, 0, 2] = -n[:, 2], n[:, 1]
    out[:, 1, 0], out[:, 1, 2] = n[:, 2], -n[:, 0]
    out[:, 2, 0], out[:, 2, 1] = -n[:, 1], n[:, 0]
    return out


def _common_point(n: FloatArray, m: FloatArray, q: FloatArray) -> FloatArray:
    """Least-squares point ``(3,)`` of lines ``(n, m)`` (unit ``n``) and points ``q``.

    Minimises ``sum |n_i × x + m_i|² + sum |x - q_j|²`` (the squared distances);
    the point must be determined (two lines not parallel, or a point).
    """
    point: FloatArray = _common_points(n, m, q, [(tuple(range(len(n))), tuple(range(len(q))))])[0]
    return point


def _common_points(
    n: FloatArray, m: FloatArray, q: FloatArray, sets: Sequence[SetKey]
) -> FloatArray:
    """:func:`_common_point` of each set ``(line indices, point indices)`` of the lines
    ``(n, m)`` ``(N, 3)`` (unit ``n``) and points ``q`` ``(P, 3)``: shape ``(S, 3)``.

    The sets' systems (``[n_i]× x = -m_i`` for each line, ``x = q_j`` for each point)
    are stacked, padded with zero rows (which change no least-squares solution), and
    solved together by QR: one factorisation of the stack instead of a solve a set.
    Each set's point must be determined (two lines not parallel, or a point), so its
    triangular factor is regular.
    """
    width = max(len(ls) + len(ps) for ls, ps in sets)
    a = np.zeros((len(sets), width, 3, 3))
    b = np.zeros((len(sets), width, 3))
    set_of: list[int] = []
    slot: list[int] = []
    line: list[int] = []
    point_set: list[int] = []
    point_slot: list[int] = []
    point: list[int] = []
    for k, (ls, ps) in enumerate(sets):
        set_of += [k] * len(ls)
        slot += range(len(ls))
        line += ls
        point_set += [k] * len(ps)
        point_slot += range(len(ls), len(ls) + len(ps))
        point += ps
    if line:
        chosen = n[line]
        a[set_of, slot] = _cross_matrices(chosen)
        b[set_of, slot] = -m[line]
    if point:
        a[point_set, point_slot] = _BASIS
        b[point_set, point_slot] = q[point]
    factor_q, factor_r = np.linalg.qr(a.reshape(len(sets), 3 * width, 3))
    projected = np.einsum("sri,sr->si", factor_q, b.reshape(len(sets), 3 * width))
    points: FloatArray = np.linalg.solve(factor_r, projected[..., None])[..., 0]
    return points


def _line_gaps(x: FloatArray, n: FloatArray, m: FloatArray) -> FloatArray:
    """Distances (metres) of point ``x`` ``(3,)`` from lines ``(n, m)`` ``(N, 3)``."""
    return _norms(cross(x, n) - m)


def _has_crossing(n: FloatArray, angle: float) -> bool:
    """Whether some two of the unit directions ``n`` ``(N, 3)`` are not parallel."""
    if len(n) < 2:
        return False
    # a first direction not parallel to some other is the usual witness
    if (_norms(cross(n[0], n)) > angle).any():
        return True
    return bool((_norms(cross(n[:, None, :], n)) > angle).any())


def concurrency_point(
    n_hat: ArrayLike, m: ArrayLike, angle: float = ANGLE_TOL
) -> tuple[FloatArray, float]:
    """Common point of lines ``(n̂, m)`` ``(N, 3)`` in least squares.

    Solves ``[n_i]× x = -m_i`` for all ``i`` (a point ``x`` on line ``i`` satisfies
    ``x × n_i = m_i``). Returns the point ``(3,)`` (metres) and the residual, the
    largest distance of the point from the lines (metres); the lines are concurrent
    when the residual is within the length tolerance. Needs at least two lines that
    are not parallel within ``angle`` (radians); raises ``ValueError`` otherwise.
    """
    nn, mm = _normalise_lines(n_hat, m)
    nn = nn.reshape(-1, 3)
    mm = mm.reshape(-1, 3)
    if not _has_crossing(nn, angle):
        raise ValueError("a concurrency point needs at least two non-parallel lines")
    x = _common_point(nn, mm, np.zeros((0, 3)))
    return x, float(np.max(_line_gaps(x, nn, mm)))


def _lines_and_points(
    line_n: ArrayLike, line_m: ArrayLike, points: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Normalised lines ``(N, 3)`` each and points ``(P, 3)`` (either may be empty)."""
    if np.size(line_n):
        n, m = _normalise_lines(line_n, line_m)
        return n.reshape(-1, 3), m.reshape(-1, 3), _as_points(points)
    return np.zeros((0, 3)), np.zeros((0, 3)), _as_points(points)


def common_point(
    line_n: ArrayLike, line_m: ArrayLike, points: ArrayLike, tol: Tolerance
) -> FloatArray | None:
    """The one point (metres, ``(3,)``) that every line and every point passes through,
    or None.

    ``line_n``, ``line_m`` ``(N, 3)`` Plücker coordinates of the lines, ``points``
    ``(K, 3)`` (either may be empty). The candidate is the least-squares common point of
    all the lines and points (as :func:`concurrent_groups` computes it for a set); it
    counts when there are two members or more, the point is determined (two lines that
    are not parallel within ``tol.angle``, or a point), and every line and point lies
    within ``tol.length`` of it. That is the set of all the lines and points that
    :func:`concurrent_groups` reports when they all meet, for one least-squares solve
    instead of the screen of every pair.
    """
    n, m, q = _lines_and_points(line_n, line_m, points)
    if len(n) + len(q) < 2 or _surely_apart(n, m, q, tol.length):
        return None
    if not (len(q) or _has_crossing(n, tol.angle)):
        return None
    x = _common_point(n, m, q)
    if len(n) and not _line_gaps(x, n, m).max() <= tol.length:
        return None
    if len(q) and not _norms(q - x).max() <= tol.length:
        return None
    return x


def _surely_apart(n: FloatArray, m: FloatArray, q: FloatArray, length: float) -> bool:
    """Whether no point can lie within ``length`` of every line ``(n, m)`` (unit ``n``)
    and point ``q``, told quickly: some line or point is further than ``2 * length``
    from the first line (or, without lines, from the first point). False when unsure:
    lines at less than about 6° from the first are not compared, and each bound is
    widened by far more than the rounding of its distance."""
    if len(n):
        n0, m0 = n[0], m[0]
        # 1e-12 times at least the sizes of the moments (or points) compared
        slack = 3.0 * length + 4e-12 * float(np.abs(m).max())
        if len(n) > 1:
            cosines = n @ n0
            sines2 = 1.0 - cosines * cosines
            reciprocal = np.abs(n @ m0 + m @ n0)  # distance x sine for crossing lines
            far = (sines2 >= 0.01) & (reciprocal * reciprocal > sines2 * (slack * slack))
            if far.any():
                return True
        if len(q):
            slack += 4e-12 * float(np.abs(q).max())
            return bool((_norms(cross(q, n0) - m0) > slack).any())
        return False
    slack = 3.0 * length + 4e-12 * float(np.abs(q).max())
    return bool((_norms(q - q[0]) > slack).any())


_PAIR_BLOCK = 1 << 16
"""Line pairs screened at once by :func:`_crossing_points` (bounds its memory)."""


def _pair_blocks(count: int) -> Iterator[tuple[IntArray, IntArray]]:
    """The index pairs ``i < j`` of ``count`` items in row-major order (the order of
    ``np.triu_indices(count, 1)``), in blocks of whole rows of about
    :data:`_PAIR_BLOCK` pairs."""
    start = 0
    while start < count - 1:
        stop, size = start, 0
        while stop < count - 1 and (size == 0 or size + count - 1 - stop <= _PAIR_BLOCK):
            size += count - 1 - stop
            stop += 1
        rows = np.arange(start, stop)
        i = np.repeat(rows, count - 1 - rows)
        j = np.concatenate([np.arange(r + 1, count) for r in range(start, stop)])
        yield i, j
        start = stop


def _crossing_points(n: FloatArray, m: FloatArray, tol: Tolerance) -> list[FloatArray]:
    """Intersection points of the pairs of non-parallel lines that meet, in pair order."""
    out: list[FloatArray] = []
    for i, j in _pair_blocks(len(n)):
        s, _, d, parallel = _pair_measures(n[i], m[i], n[j], m[j], tol.angle)
        keep = ~parallel & (d <= tol.length)
        i, j = i[keep], j[keep]
        if len(i) == 0:
            continue
        a, b = n[i], n[j]
        pa, pb = cross(a, m[i]), cross(b, m[j])
        w0 = pa - pb
        cos = np.sum(a * b, axis=1)
        da = np.sum(a * w0, axis=1)
        db = np.sum(b * w0, axis=1)
        denom = s[keep] ** 2
        ta = (cos * db - da) / denom
        tb = (db - cos * da) / denom
        mid = 0.5 * ((pa + ta[:, None] * a) + (pb + tb[:, None] * b))
        out.extend(mid)
    return out


def _clusters(candidates: list[FloatArray], radius: float) -> list[list[FloatArray]]:
    """Candidates in order, each joining the first cluster whose first candidate is
    within ``radius`` (metres) and otherwise starting one.

    Beyond a few clusters their first candidates are hashed into a :class:`_Grid` of
    cells of ``2 * radius``, so that a candidate is compared with the clusters near
    it only: O(K) for K candidates, the clusters the same as comparing with all. Up to
    :data:`_SMALL_SET` candidates the distances of every pair are taken at once and
    the candidates placed by reading them.
    """
    if len(candidates) <= _SMALL_SET:
        x = np.array(candidates).reshape(-1, 3)
        gap = x[:, None, :] - x[None, :, :]
        near = (np.sqrt(np.einsum("ijk,ijk->ij", gap, gap)) <= radius).tolist()
        firsts: list[int] = []
        placed: list[list[FloatArray]] = []
        for i, row in enumerate(near):
            for k, first in enumerate(firsts):
                if row[first]:
                    placed[k].append(candidates[i])
                    break
            else:
                firsts.append(i)
                placed.append([candidates[i]])
        return placed
    clusters: list[list[FloatArray]] = []
    grid: _Grid | None = None
    for x in candidates:
        near = range(len(clusters)) if grid is None else grid.near(x)
        for k in near:
            gap = x - clusters[k][0]
            if math.sqrt(float(gap.dot(gap))) <= radius:  # np.linalg.norm(gap)
                clusters[k].append(x)
                break
        else:
            clusters.append([x])
            if grid is not None:
                grid.add(len(clusters) - 1, x)
            elif len(clusters) > _SCAN:
                top = float(np.max(np.abs(np.array(candidates))))
                grid = _Grid(_cell_size(radius, top))
                for k, cluster in enumerate(clusters):
                    grid.add(k, cluster[0])
    return clusters


SetKey = tuple[tuple[int, ...], tuple[int, ...]]

_CROSSING_TABLE = 256
"""Up to this many lines :func:`concurrent_groups` tells which pairs are parallel once,
for every set it checks."""


def _maximal(keys: list[SetKey]) -> list[SetKey]:
    """The keys (distinct ``(lines, points)``) contained in no other, sorted.

    A key is compared only with the larger keys that share its rarest member, which
    are all the keys that could contain it.
    """
    members = [frozenset([("l", i) for i in ls] + [("p", k) for k in ps]) for ls, ps in keys]
    holding: dict[tuple[str, int], list[tuple[int, int]]] = {}
    for index, found in enumerate(members):
        for member in found:
            holding.setdefault(member, []).append((-len(found), index))
    for entries in holding.values():
        entries.sort()
    out = []
    for index, found in enumerate(members):
        size = len(found)
        # the larger keys holding each member come first in its list
        larger = {m: bisect.bisect_left(holding[m], (-size, -1)) for m in found}
        rarest = min(found, key=lambda m: (larger[m], m))
        entries = holding[rarest][: larger[rarest]]
        if not any(found < members[other] for _, other in entries):
            out.append(keys[index])
    out.sort()
    return out


def concurrent_groups(
    line_n: ArrayLike,
    line_m: ArrayLike,
    points: ArrayLike,
    tol: Tolerance,
) -> list[tuple[list[int], list[int], FloatArray]]:
    """Maximal sets of lines and points through one common point.

    Parameters
    ----------
    line_n, line_m:
        ``(N, 3)`` Plücker coordinates of the lines (``N`` may be 0).
    points:
        ``(K, 3)`` points (metres), e.g. centres of spherical joints (``K`` may be 0).
    tol:
        ``tol.length`` bounds the distance of a member from the common point,
        ``tol.angle`` decides which lines are parallel.

    Returns
    -------
    A list of ``(line indices, point indices, common point (3,))``, each index list
    sorted, the list sorted by ``(line indices, point indices)``.

    A set counts when it has two or more members and its common point is determined:
    two or more non-parallel lines, or at least one point. Candidates are the
    intersections of pairs of non-parallel lines and the points themselves;
    candidates within ``tol.length`` of a cluster's first candidate join that
    cluster. For each cluster the members are the lines within ``tol.length`` of the
    cluster mean and the points within ``tol.length`` of it; the common point is
    then recomputed in least squares over the members and the membership re-checked
    until it is stable. Duplicate sets and sets contained in another are dropped.
    Coincident points alone (two spherical centres at one place) form a set too.

    Cost: the pairs of lines are screened as arrays (N²/2 pairs, in blocks); the
    clustering hashes the clusters into a grid of cells of ``2 * tol.length``, the
    membership of a cluster is one array operation over the lines, and a set is
    compared only with the larger sets sharing its rarest member. So the work beyond
    the screen grows with the number of crossing points, not with its square: for
    coplanar axes, which all meet one another, that is linear in the N²/2 sets found.
    """
    n, m, q = _lines_and_points(line_n, line_m, points)
    clusters = _clusters(_crossing_points(n, m, tol) + list(q), tol.length)
    length = tol.length
    # members of many candidate points at once, in blocks of about _PAIR_BLOCK distances
    block = max(1, _PAIR_BLOCK // max(1, len(n) + len(q)))

    def members(xs: list[FloatArray]) -> list[SetKey]:
        """The lines and points within ``tol.length`` of each point of ``xs``."""
        out: list[SetKey] = []
        line_index, point_index = range(len(n)), range(len(q))
        for start in range(0, len(xs), block):
            x = np.array(xs[start : start + block])[:, None, :]
            none: list[list[bool]] = [[]] * len(x)
            on_lines = (_norms(cross(x, n) - m) <= length).tolist() if len(n) else none
            at_points = (_norms(q - x) <= length).tolist() if len(q) else none
            for line_in, point_in in zip(on_lines, at_points, strict=True):
                out.append(
                    (tuple(compress(line_index, line_in)), tuple(compress(point_index, point_in)))
                )
        return out

    crossing: dict[tuple[int, ...], bool] = {}
    # for a few lines, which pairs are not parallel, once (what _has_crossing tells a set)
    apart: list[list[list[bool]]] = []

    def determined(ls: tuple[int, ...], ps: tuple[int, ...]) -> bool:
        if ps:
            return True
        if ls not in crossing:
            if len(ls) < 2:
                crossing[ls] = False
            elif len(n) > _CROSSING_TABLE:
                crossing[ls] = _has_crossing(n[list(ls)], tol.angle)
            else:
                if not apart:
                    apart.append((_norms(cross(n[:, None, :], n)) > tol.angle).tolist())
                rows = apart[0]
                crossing[ls] = any(rows[i][j] for i in ls for j in ls)
        return crossing[ls]

    # each cluster's point: its mean, then the least-squares point of its members until
    # they are stable (8 rounds at most); the clusters go round by round together
    xs = [
        cluster[0] if len(cluster) == 1 else np.add.reduce(np.array(cluster)) / len(cluster)
        for cluster in clusters
    ]  # np.mean(cluster, axis=0), the same sum and division, without its dispatch
    keys = members(xs) if xs else []
    active = list(range(len(clusters)))
    for _ in range(8):
        moving = [k for k in active if determined(*keys[k])]
        if not moving:
            break
        solved = list(_common_points(n, m, q, [keys[k] for k in moving]))
        active = []
        for k, x, key in zip(moving, solved, members(solved), strict=True):
            xs[k] = x
            if key != keys[k]:
                keys[k] = key
                active.append(k)

    found: dict[SetKey, FloatArray] = {}
    for (ls, ps), x in zip(keys, xs, strict=True):
        if len(ls) + len(ps) >= 2 and (ls, ps) not in found and determined(ls, ps):
            found[(ls, ps)] = x

    return [(list(ls), list(ps), found[(ls, ps)]) for ls, ps in _maximal(list(found))]


# -------------------------------------------------------------------- rigid transforms


def rotation_about(
    axis: ArrayLike, point: ArrayLike, angle: float
) -> tuple[FloatArray, FloatArray]:
    """Rigid motion rotating by ``angle`` (radians) about the line through ``point``.

    ``axis`` ``(3,)`` (any non-zero length; right-hand rule), ``point`` ``(3,)``
    (metres). Returns ``(R, t)``, ``R`` ``(3, 3)`` from Rodrigues' formula and ``t``
    ``(3,)`` (metres), such that ``x' = R x + t`` (see :func:`apply_rigid`); ``point``
    is fixed.
    """
    k = unit(axis)
    p = _as_vectors(point, "point")
    if k.shape != (3,) or p.shape != (3,):
        raise ValueError("axis and point must have shape (3,)")
    kx = _cross_matrices(k[None, :])[0]
    R = np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)
    t = p - R @ p
    return R, t


def apply_rigid(R: ArrayLike, t: ArrayLike, points: ArrayLike) -> FloatArray:
    """Apply ``x' = R x + t`` to points of shape ``(..., 3)`` (metres)."""
    r = np.asarray(R, dtype=np.float64)
    tt = np.asarray(t, dtype=np.float64)
    p = _as_vectors(points, "points")
    result: FloatArray = p @ r.T + tt
    return result


def apply_rigid_lines(
    R: ArrayLike, t: ArrayLike, n: ArrayLike, m: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Move lines ``(n, m)`` ``(..., 3)`` by the rigid motion ``x' = R x + t``.

    ``n' = R n`` and ``m' = R m + t × n'`` (the moment of the moved line, metres).
    """
    r = np.asarray(R, dtype=np.float64)
    tt = np.asarray(t, dtype=np.float64)
    n_new = _as_vectors(n, "n") @ r.T
    m_new = _as_vectors(m, "m") @ r.T + cross(tt, n_new)
    return n_new, m_new
