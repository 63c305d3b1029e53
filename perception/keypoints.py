"""Keypoint selection from per-object features: k-means, nearest member, bounds, merge, order.

Per object (VLS Appendix B.1, after ReKep): k-means with k clusters (seeded) on the (N, 6)
features; each cluster's keypoint is the object point whose feature is nearest the cluster
centre, so keypoints always lie on observed surface points. Candidates outside the workspace
bounds are dropped; candidates of one object closer than ``merge_radius`` are merged with
Mean-Shift (bandwidth = merge_radius), each mode represented by the candidate nearest to it.
Merging is per object, so every object that keeps a candidate keeps at least one keypoint
and keypoints of different objects are never fused.
"""

from __future__ import annotations

import numpy as np


def cluster_candidates(features: np.ndarray, k: int, seed: int, n_init: int = 1) -> np.ndarray:
    """Indices (k',) into the N rows of ``features`` (N, F): the member nearest each k-means
    centre. k' = min(k, number of distinct rows); the result is sorted and duplicate-free."""
    from sklearn.cluster import KMeans

    features = np.asarray(features, dtype=np.float64)
    n = len(features)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    distinct = len(np.unique(np.round(features, 9), axis=0))
    k = max(1, min(k, distinct))
    if k == 1:
        centre = features.mean(axis=0, keepdims=True)
        return np.array([int(np.argmin(((features - centre) ** 2).sum(1)))])
    km = KMeans(n_clusters=k, n_init=n_init, random_state=seed).fit(features)
    picks = []
    for c in range(k):
        members = np.nonzero(km.labels_ == c)[0]
        if len(members) == 0:
            continue
        d = ((features[members] - km.cluster_centers_[c]) ** 2).sum(1)
        picks.append(int(members[np.argmin(d)]))
    return np.unique(np.array(picks, dtype=np.int64))


def object_box(points: np.ndarray, percentile: float) -> tuple[np.ndarray, np.ndarray]:
    """``(centre (3,), extent (3,))`` of the box spanned by the ``percentile``-th and
    (100 - ``percentile``)-th percentiles of an object's fused points (N, 3) along each world
    axis.

    Keypoints are observed surface points, so they sit on the faces a camera sees (a cube's
    keypoint is ~2.6 cm from its centre, towards the front camera and up). The box of the
    points spans the object wherever a camera sees it end to end (a top face seen whole, a
    front face down to the table), so its centre lies inside the object, near its true centre,
    and its extent is the object's size where seen end to end; the percentiles drop stray
    mask-edge pixels.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lo, hi = np.percentile(pts, [percentile, 100.0 - percentile], axis=0)
    return (lo + hi) / 2, hi - lo


def object_centre(points: np.ndarray, percentile: float) -> np.ndarray:
    """(3,) centre of ``object_box``."""
    return object_box(points, percentile)[0]


def follow_centres(xyz: np.ndarray, labels: list[str], centres: dict[str, list[float]],
                   new_centres: dict[str, list[float]]) -> np.ndarray:
    """(K, 3) keypoints ``xyz`` with each object's points moved by the shift of its centre
    (``new_centres[name] - centres[name]``); objects without both centres stay put.

    A later look at the scene keeps the first one's keypoint layout (indices, count) that a
    reward program was written against, while objects that moved since are found again: a
    fresh clustering can yield another number of keypoints, the centre estimate does not.
    """
    out = np.asarray(xyz, dtype=np.float64).reshape(-1, 3).copy()
    for name in set(labels) & set(centres) & set(new_centres):
        rows = [i for i, label in enumerate(labels) if label == name]
        out[rows] += np.asarray(new_centres[name], np.float64) - np.asarray(centres[name], np.float64)
    return out


def in_workspace(xyz: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """(M,) bool: points (M, 3) inside the axis-aligned ``bounds`` (3, 2) [[lo, hi] per axis]."""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(bounds, dtype=np.float64)
    return np.all((xyz >= b[:, 0]) & (xyz <= b[:, 1]), axis=1)


def mean_shift(xyz: np.ndarray, bandwidth: float, max_iter: int = 300) -> tuple[np.ndarray, np.ndarray]:
    """Flat-kernel Mean-Shift (the algorithm of scikit-learn's ``MeanShift`` with every point
    as a seed), in numpy: cheaper than sklearn's for the handful of candidates per object.

    xyz: (M, 3). Returns (modes (C, 3), labels (M,) index of each point's nearest mode). Modes
    closer than ``bandwidth`` to a mode with more points within ``bandwidth`` are removed.
    """
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    modes = xyz.copy()
    for _ in range(max_iter):
        near = np.linalg.norm(modes[:, None] - xyz[None], axis=-1) <= bandwidth
        new = (near @ xyz) / near.sum(axis=1, keepdims=True)
        done = np.max(np.linalg.norm(new - modes, axis=1)) < 1e-3 * bandwidth
        modes = new
        if done:
            break
    support = (np.linalg.norm(modes[:, None] - xyz[None], axis=-1) <= bandwidth).sum(axis=1)
    kept: list[int] = []
    for i in np.lexsort((np.arange(len(modes)), -support)):  # most support first, stable
        if all(np.linalg.norm(modes[i] - modes[j]) >= bandwidth for j in kept):
            kept.append(int(i))
    centres = modes[kept]
    labels = np.argmin(np.linalg.norm(xyz[:, None] - centres[None], axis=-1), axis=1)
    return centres, labels


def merge_close(xyz: np.ndarray, radius: float) -> np.ndarray:
    """Indices (sorted) of the candidates (M, 3) kept after Mean-Shift merging with bandwidth
    ``radius``: one per mode, the candidate nearest the mode (so keypoints stay on observed
    surface points). M >= 1 gives >= 1 index; radius 0 keeps all."""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    if len(xyz) <= 1 or radius <= 0:
        return np.arange(len(xyz))
    centres, labels = mean_shift(xyz, radius)
    keep = []
    for c, centre in enumerate(centres):
        members = np.nonzero(labels == c)[0]
        if len(members):
            keep.append(int(members[np.argmin(((xyz[members] - centre) ** 2).sum(1))]))
    return np.unique(np.array(keep, dtype=np.int64))


def stable_order(xyz: np.ndarray, object_index: np.ndarray, decimals: int = 4) -> np.ndarray:
    """Permutation sorting keypoints by object order, then x, y, z (rounded to 0.1 mm so that
    float noise cannot swap two keypoints)."""
    xyz = np.round(np.asarray(xyz, dtype=np.float64).reshape(-1, 3), decimals)
    obj = np.asarray(object_index).reshape(-1)
    return np.lexsort((xyz[:, 2], xyz[:, 1], xyz[:, 0], obj))
