"""Mobility of a mechanism: closure, instantaneous and finite DOF, DOM, motion type.

All functions are pure over a :class:`~catalog.kinematics.mechanism.Mechanism`
and a configuration ``q`` (shape ``(J,)``, normalised joint variables, metres;
``q = 0`` is the initial configuration of the design document).

Numerics (docs/KINEMATICS.md explains them): lengths are divided by the
design's length scale ``L`` before any singular value decomposition, so the
closure Jacobian is dimensionless; ranks, null spaces, least squares and the
closure tolerance follow the one policy of :mod:`catalog.kinematics.linalg`.
The finite check steps along directions derived from the axes' names, so its
answer is a function of the design alone (not of what ran before, nor of the
order in which the document lists its joints).
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from catalog import geometry
from catalog.errors import TimeBudgetExceededError
from catalog.kinematics import lie, linalg
from catalog.kinematics.linalg import CLOSURE_TOL
from catalog.kinematics.mechanism import Mechanism

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: a projection stops once the residual is this far below the closure tolerance
_CONVERGED = 1e-4 * CLOSURE_TOL


def body_motions(mech: Mechanism, q: FloatArray) -> FloatArray:
    """Displacements ``D`` ``(..., B, 4, 4)`` of the bodies from the initial configuration,
    for configurations ``q`` ``(..., J)``.

    Along the spanning tree: ``D_head = D_tail exp(l q)`` for every tree axis (and
    ``D_tail = D_head exp(-l q)`` where the tree runs from head to tail), one tree
    level at a time. Bodies not reached from the base keep the identity.
    """
    steps = lie.exp_parts(mech.twist_parts, q * mech.axis_signs)
    D = np.broadcast_to(np.eye(4), (*q.shape[:-1], len(mech.bodies), 4, 4)).copy()
    for bodies, parents, axes in mech.tree_levels:
        D[..., bodies, :, :] = D[..., parents, :, :] @ steps[..., axes, :, :]
    return D


def current_twists(mech: Mechanism, D: FloatArray) -> FloatArray:
    """Unit twists ``(..., J, 6)`` of the axes at the configurations of ``D``
    ``(..., B, 4, 4)`` (base frame, about the reference origin): ``Ad(D_tail) l``."""
    return lie.transform_twists(D[..., mech.tail, :, :], mech.twists)


def closure_jacobian(mech: Mechanism, twists: FloatArray) -> FloatArray:
    """The dimensionless closure Jacobian ``(..., 6 L, J)`` from current twists ``(..., J, 6)``.

    Loop k's rows: ``sum_j loops[k, j] * twist_j`` (angular rows times the length scale).
    """
    scaled = twists.copy()
    scaled[..., :3] *= mech.scale
    rows = np.einsum("kj,...ji->...kij", mech.loops, scaled)
    out: FloatArray = rows.reshape(*twists.shape[:-2], -1, mech.n_axes)
    return out


def closure_residual(mech: Mechanism, q: FloatArray, D: FloatArray | None = None) -> FloatArray:
    """Dimensionless residuals ``(..., 6 L)`` of the structure equations at ``q`` ``(..., J)``.

    For the chord axis of each loop (coupling ``tail`` to ``head``), the pose error of
    ``D_tail exp(l q) D_head^-1`` from the identity: rotation vector and translation / L.
    """
    lead = q.shape[:-1]
    if mech.n_loops == 0:
        return np.zeros((*lead, 0))
    motions = body_motions(mech, q) if D is None else D
    chords = mech.chords
    steps = lie.exp_parts(mech.twist_parts.take(chords), q[..., chords])
    E = (
        motions[..., mech.tail[chords], :, :]
        @ steps
        @ lie.invert(motions[..., mech.head[chords], :, :])
    )
    err = lie.pose_error(E)
    err[..., 3:] /= mech.scale
    out: FloatArray = err.reshape(*lead, -1)
    return out


def project_many(
    mech: Mechanism, q: FloatArray, max_iter: int = 30
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Gauss-Newton back onto the closure equations from each row of ``q`` ``(K, J)``.

    Returns the configurations reached ``(K, J)`` and whether each converged ``(K,)``.
    Minimum-norm steps are damped at the rank threshold (the policy of
    :mod:`catalog.kinematics.linalg`), so a step never runs far along a direction
    the analysis calls free. A row iterates until its residual is far below
    ``CLOSURE_TOL`` or stops shrinking, and has converged when it is below
    ``CLOSURE_TOL`` (a design rounded within the geometry's tolerance closes to about
    that tolerance times the step, not to machine precision).
    """
    q = np.array(q, dtype=np.float64)
    K = q.shape[0]
    done = np.zeros(K, dtype=bool)
    ok = np.zeros(K, dtype=bool)
    if mech.n_loops == 0:
        return q, np.ones(K, dtype=bool)
    previous = np.full(K, np.inf)
    for _ in range(max_iter):
        live = np.flatnonzero(~done)
        if live.size == 0:
            break
        ql = q[live]
        D = body_motions(mech, ql)
        r = closure_residual(mech, ql, D)
        size = np.max(np.abs(r), axis=1)
        converged = (size < _CONVERGED) | ((size < CLOSURE_TOL) & (size > 0.25 * previous[live]))
        failed = ~(size < 1e3 * previous[live]) | ~np.all(np.isfinite(ql), axis=1)
        ok[live[converged]] = True
        done[live[converged | failed]] = True
        step = ~(converged | failed)
        if not step.any():
            break
        rows = live[step]
        previous[rows] = np.minimum(previous[rows], size[step])
        J = closure_jacobian(mech, current_twists(mech, D[step]))
        q[rows] = ql[step] + linalg.solve_many(J, -r[step]) * mech.scale
    rest = np.flatnonzero(~done)
    if rest.size:
        r = closure_residual(mech, q[rest])
        ok[rest] = np.all(np.isfinite(r), axis=1) & (np.max(np.abs(r), axis=1) < CLOSURE_TOL)
    return q, ok


def project(mech: Mechanism, q: FloatArray, max_iter: int = 30) -> tuple[FloatArray, bool]:
    """:func:`project_many` for one configuration ``q`` ``(J,)``."""
    reached, ok = project_many(mech, q[None], max_iter)
    return reached[0], bool(ok[0])


@dataclass(frozen=True)
class State:
    """What the first-order analysis says at one configuration."""

    q: FloatArray  # (J,)
    D: FloatArray  # (B, 4, 4)
    twists: FloatArray  # (J, 6) current unit twists
    null: FloatArray  # (J, d) basis of the closure Jacobian's null space
    ee_twists: FloatArray  # (6, d) end-effector twists (about the reference origin) over it

    @property
    def dof(self) -> int:
        return int(self.null.shape[1])


def states(mech: Mechanism, q: FloatArray) -> list[State]:
    """Closure Jacobian null spaces and end-effector twists at each row of ``q`` ``(K, J)``."""
    if not q.any():  # the initial configuration: every body at rest, the twists as given
        D = np.broadcast_to(np.eye(4), (*q.shape[:-1], len(mech.bodies), 4, 4))
        tw = np.broadcast_to(mech.twists, (*q.shape[:-1], *mech.twists.shape))
    else:
        D = body_motions(mech, q)
        tw = current_twists(mech, D)
    K = q.shape[0]
    # the null spaces, and all of them at once (the same matrices) when they have one size
    stacked: FloatArray | None
    if mech.n_loops == 0:  # no closure equation: every direction is free
        eye = np.eye(mech.n_axes)
        nulls, stacked = [eye] * K, eye
    else:
        _, s, vt = np.linalg.svd(closure_jacobian(mech, tw))
        ranks = linalg.count(s).tolist()
        nulls = [vt[k, int(ranks[k]) :].T for k in range(K)]
        r = int(ranks[0]) if K else 0
        stacked = np.swapaxes(vt[:, r:, :], -1, -2) if ranks.count(r) == K else None
    if mech.ee is None:
        ees = [np.zeros((6, N.shape[1])) for N in nulls]
    else:
        # each (path * twists)ᵀ @ null, the products one stacked matmul when they can be
        A = np.swapaxes(mech.paths[mech.ee][:, None] * tw, -1, -2)
        ees = list(A @ stacked) if stacked is not None else [A[k] @ N for k, N in enumerate(nulls)]
    return [
        State(q[k], D[k], tw[k], N, ee) for k, (N, ee) in enumerate(zip(nulls, ees, strict=True))
    ]


def nullities(mech: Mechanism, q: FloatArray) -> list[int]:
    """The :attr:`State.dof` of :func:`states` at each row of ``q`` ``(K, J)``, the same
    numbers, without the states' other fields."""
    if mech.n_loops == 0:
        return [mech.n_axes] * q.shape[0]
    if not q.any():
        return [st.dof for st in states(mech, q)]
    tw = current_twists(mech, body_motions(mech, q))
    _, s, _ = np.linalg.svd(closure_jacobian(mech, tw))
    return [mech.n_axes - int(r) for r in linalg.count(s).tolist()]


def state(mech: Mechanism, q: FloatArray) -> State:
    """Closure Jacobian null space and end-effector twists at ``q`` ``(J,)``."""
    return states(mech, q[None])[0]


def ee_point_twists(mech: Mechanism, st: State) -> FloatArray:
    """End-effector twists ``(6, d)`` as (velocity of the end-effector point; ω)."""
    D_ee = st.D[mech.ee] if mech.ee is not None else np.eye(4)
    p = D_ee[:3, :3] @ (mech.ee_point - mech.origin) + D_ee[:3, 3]  # about the origin
    omega = st.ee_twists[:3]
    v = st.ee_twists[3:] + geometry.cross(omega.T, p).T
    return np.vstack([v, omega])


def twist_ranks(mech: Mechanism, twists: FloatArray) -> tuple[IntArray, IntArray]:
    """(ranks, angular ranks) ``(K,)`` of stacked sets of twists ``(K, 6, d)``.

    Lengths are scaled; both ranks are measured against the largest singular value
    of the whole set and against 1, the size of a unit twist
    (:mod:`catalog.kinematics.linalg`), so rounding noise in a zero angular part is
    no rotation and a set of noise is no motion.
    """
    K = twists.shape[0]
    if twists.shape[-1] == 0:
        return np.zeros(K, dtype=np.int64), np.zeros(K, dtype=np.int64)
    scaled = twists.copy()
    scaled[:, :3] *= mech.scale
    s = np.linalg.svd(scaled, compute_uv=False)
    s_ang = np.linalg.svd(scaled[:, :3], compute_uv=False)
    cut = linalg.cutoff(s, reference=1.0)
    full: IntArray = np.sum(s > cut, axis=-1).astype(np.int64)
    ang: IntArray = np.sum(s_ang > cut, axis=-1).astype(np.int64)
    return full, ang


def twist_rank(mech: Mechanism, twists: FloatArray) -> tuple[int, int]:
    """:func:`twist_ranks` of one set of twists ``(6, d)``."""
    full, ang = twist_ranks(mech, twists[None])
    return int(full[0]), int(ang[0])


@dataclass(frozen=True)
class FiniteMotion:
    """Points reached by following the motion from the initial configuration."""

    dof: int  # local dimension of the configuration set
    points: tuple[State, ...]  # regular states reached along the motion


@lru_cache(maxsize=8192)
def _probe(name: str, k: int) -> float:
    """A value in [-1, 1) fixed by an axis name and an index (SHA-256)."""
    digest = hashlib.sha256(f"{name}/{k}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**63 - 1.0


def probe_directions(mech: Mechanism, count: int) -> FloatArray:
    """``count`` generic directions ``(count, J)`` in joint space, fixed by the axes' names.

    They play the part of random directions without a random generator: the same
    design gives the same directions whatever ran before and whatever the order of
    its joints, and projecting them onto a null space does not depend on the basis
    the decomposition returned.
    """
    return np.array(_probe_rows(mech.names, count))


@lru_cache(maxsize=1024)
def _probe_rows(names: tuple[str, ...], count: int) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(_probe(name, k) for name in names) for k in range(count))


def row_norms(M: FloatArray) -> FloatArray:
    """``np.linalg.norm(M, axis=1)`` of a matrix ``(r, c)``: the same numbers (the same
    products and the same reduction), without its dispatch."""
    out: FloatArray = np.sqrt(np.add.reduce(M * M, axis=1))
    return out


def _along(null: FloatArray, g: FloatArray) -> FloatArray | None:
    """The unit direction of ``g`` ``(J,)`` projected onto the span of ``null`` ``(J, d)``."""
    u = null @ (null.T @ g)
    norm = math.sqrt(float(u.dot(u)))  # np.linalg.norm of a vector, without its checks
    return u / norm if norm > 1e-3 * math.sqrt(float(g.dot(g))) else None


def _unit_or_none(null: FloatArray, g: FloatArray) -> FloatArray | None:
    """:func:`_along` where ``null`` is the identity (the projection of ``g`` is ``g``,
    exactly): ``g`` made unit, the same numbers without the two products."""
    norm = math.sqrt(float(g.dot(g)))
    return g / norm if norm > 1e-3 * norm else None


def follow_motion(
    mech: Mechanism,
    start: State,
    *,
    directions: int | None = None,
    steps: tuple[float, float] = (3e-2, 3e-3),
    deadline: float | None = None,
) -> FiniteMotion:
    """Step along the null space, project back, and read the local dimension.

    From the initial state, ``directions`` generic directions of joint space (default
    ``min(d + 2, 8)``, :func:`probe_directions`) projected onto the null space are
    stepped by each of the two ``steps`` (relative to the length scale); Gauss-Newton
    brings each point back onto the closure equations. A point that converged away
    from the start is kept when the rank of the closure Jacobian holds there (the same
    nullity one step further on) and, where the start is regular, when the correction
    was short (a long one lands on another branch of the configuration set, near a
    singularity). The finite DOF is the largest nullity among the kept points, 0 when
    none moved (a rigid structure, possibly shaky at the start).
    """
    d0 = start.dof
    if d0 == 0:
        return FiniteMotion(0, (start,))
    count = directions if directions is not None else min(d0 + 2, 8)
    probes = probe_directions(mech, 2 * count)
    L = mech.scale

    def check_time() -> None:
        if deadline is not None and time.perf_counter() > deadline:
            raise TimeBudgetExceededError("the finite-mobility check ran past its time budget")

    free = mech.n_loops == 0  # an open chain: every null space the identity, every q closed
    toward = _unit_or_none if free else _along
    # every trial point at once: each probe direction at each step size
    along = [(k, u) for k in range(count) if (u := toward(start.null, probes[k])) is not None]
    trials = [(h, k, u) for h in steps for k, u in along]
    if not trials:
        return FiniteMotion(0, ())
    h_of = np.array([h for h, _, _ in trials])
    q_try = start.q + (h_of * L)[:, None] * np.array([u for _, _, u in trials])
    check_time()
    q_new, ok = project_many(mech, q_try)
    moved = row_norms(q_new - start.q)
    ok &= moved >= 0.25 * h_of * L
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return FiniteMotion(0, ())
    check_time()
    reached = states(mech, q_new[idx])
    correction = row_norms(q_new[idx] - q_try[idx])
    kept_pairs: list[tuple[int, State]] = []
    for n, st, c in zip(idx.tolist(), reached, correction.tolist(), strict=True):
        if st.dof == d0 and c > 0.3 * h_of[n] * L:
            continue  # a long correction at a regular start: another branch, not this one
        kept_pairs.append((n, st))
    # the rank must hold one step further along each point's own null space
    further: list[tuple[int, State, FloatArray]] = []
    holds: set[int] = set()
    for n, st in kept_pairs:
        if st.dof and (v := toward(st.null, probes[count + trials[n][1]])) is not None:
            if free:  # the step closes, at the nullity of every point (the number of axes)
                holds.add(n)
            else:
                further.append((n, st, st.q + h_of[n] * L * v))
    if further:
        check_time()
        q2, ok2 = project_many(mech, np.array([q for _, _, q in further]))
        good = np.flatnonzero(ok2)
        if good.size:
            again = nullities(mech, q2[good])
            holds = {further[g][0] for g, dof2 in zip(good.tolist(), again, strict=True)
                     if dof2 == further[g][1].dof}  # fmt: skip
    # in the order of the trials (step size, then probe)
    kept = [st for n, st in kept_pairs if st.dof == 0 or n in holds]
    if not kept:
        return FiniteMotion(0, ())
    dof = max(st.dof for st in kept)
    return FiniteMotion(dof, tuple(st for st in kept if st.dof == dof))
