"""The batch path: instantaneous DOF and DOM of many mechanisms of one shape at once.

Designs of the same shape (the same body graph, only the axes differ) share the
loop matrix; their unit twists stack into an array ``(B, J, 6)`` and one batched
SVD gives every design's closure-Jacobian nullity and end-effector ranks at the
initial configuration. ``bench/kinematics.py`` measures it against the
per-design path; the catalogue's analysis and the synthesis do not call it,
since their figures are those of the finite motion, of which the instantaneous
ones at the initial configuration are only a bound.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from catalog.kinematics import linalg
from catalog.kinematics.mechanism import Mechanism

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def stack(mechanisms: list[Mechanism]) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``twists (B, J, 6)``, ``scales (B,)``, ``loops (L, J)``, ``ee_path (J,)`` of
    mechanisms of one shape (checked)."""
    first = mechanisms[0]
    for m in mechanisms[1:]:
        if m.loops.shape != first.loops.shape or not np.array_equal(m.loops, first.loops):
            raise ValueError("the mechanisms do not have the same shape")
    twists = np.stack([m.twists for m in mechanisms])
    scales = np.array([m.scale for m in mechanisms])
    ee_path = first.paths[first.ee] if first.ee is not None else np.zeros(first.n_axes)
    return twists, scales, first.loops, ee_path


def instantaneous_batch(
    twists: FloatArray, scales: FloatArray, loops: FloatArray, ee_path: FloatArray
) -> tuple[IntArray, IntArray, IntArray]:
    """Instantaneous DOF, DOM and angular rank ``(B,)`` each at the initial configuration.

    ``twists`` ``(B, J, 6)`` unit twists, ``scales`` ``(B,)`` length scales (m),
    ``loops`` ``(L, J)`` loop signs, ``ee_path`` ``(J,)`` signs of the end-effector's
    tree path (all zero: no end-effector).
    """
    B, J, _ = twists.shape
    scaled = twists.copy()
    scaled[..., :3] *= scales[:, None, None]
    ee = np.einsum("j,bji->bij", ee_path, scaled)  # (B, 6, J) end-effector twists
    jac = np.einsum("kj,bji->bkij", loops, scaled).reshape(B, -1, J)
    if jac.shape[1] == 0:  # open chains: every joint moves freely
        ranks = linalg.ranks(ee, reference=1.0)
        return np.full(B, J, dtype=np.int64), ranks, linalg.ranks(ee[:, :3], of=ee, reference=1.0)
    _, s, vt = np.linalg.svd(jac)
    dof = J - linalg.count(s)
    dom = np.zeros(B, dtype=np.int64)
    ang = np.zeros(B, dtype=np.int64)
    for b in range(B):  # the null spaces differ in size; the products are small
        t = ee[b] @ vt[b, J - int(dof[b]) :].T
        if t.size:
            dom[b] = linalg.ranks(t[None], reference=1.0)[0]
            ang[b] = linalg.ranks(t[None, :3], of=t[None], reference=1.0)[0]
    return dof, dom, ang
