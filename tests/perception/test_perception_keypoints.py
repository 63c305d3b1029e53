import numpy as np
import pytest

from perception.errors import CheckpointError
from perception.features import FeatureConfig, keypoint_features, make_extractor, minmax, pca
from perception.keypoints import (
    cluster_candidates,
    follow_centres,
    in_workspace,
    mean_shift,
    merge_close,
    object_centre,
    stable_order,
)


def test_object_centre_of_a_half_seen_cube_is_its_centre_where_the_point_mean_is_not():
    # a 4 cm cube at c seen from the front (+x) and above: its top face and front face only,
    # plus 1% stray points 10 cm off that the percentiles must ignore
    rng = np.random.default_rng(0)
    c, h = np.array([0.5, 0.1, 0.02]), 0.02
    u = rng.uniform(-h, h, size=(2, 600, 2))
    top = np.column_stack([c[0] + u[0, :, 0], c[1] + u[0, :, 1], np.full(600, c[2] + h)])
    front = np.column_stack([np.full(600, c[0] + h), c[1] + u[1, :, 0], c[2] + u[1, :, 1]])
    stray = c + np.array([0.10, 0.0, 0.10]) + 0.001 * rng.standard_normal((12, 3))
    pts = np.concatenate([top, front, stray])
    assert np.abs(object_centre(pts, percentile=2.0) - c).max() < 0.002
    assert np.abs(pts.mean(axis=0) - c).max() > 0.01  # the bias the centre removes
    with_strays = object_centre(pts, percentile=0.0)
    assert np.abs(with_strays - c).max() > 0.02  # percentile 0 is the raw bounding box


def test_follow_centres_moves_each_object_with_its_centre_and_keeps_the_layout():
    xyz = np.array([[0.5, 0.1, 0.04], [0.52, 0.1, 0.03], [0.3, -0.2, 0.01], [0.4, 0.0, 0.02]])
    labels = ["red cube", "red cube", "green plate", "blue cube"]
    centres = {"red cube": [0.5, 0.1, 0.02], "green plate": [0.3, -0.2, 0.0], "blue cube": [0.4, 0.0, 0.02]}
    later = {"red cube": [0.7, 0.15, 0.02], "green plate": [0.3, -0.2, 0.0]}  # the blue cube unseen
    out = follow_centres(xyz, labels, centres, later)
    assert out.shape == xyz.shape
    assert np.allclose(out[:2], xyz[:2] + [0.2, 0.05, 0.0])  # both red keypoints move rigidly
    assert np.allclose(out[2:], xyz[2:])  # the plate did not move; the hidden cube stays put
    assert np.array_equal(xyz[0], [0.5, 0.1, 0.04])  # the input is not modified


def test_cluster_candidates_are_members_nearest_each_centre():
    rng = np.random.default_rng(0)
    centres = np.array([[0, 0], [5, 0], [0, 5], [5, 5], [10, 10]], float)
    X = np.concatenate([c + 0.1 * rng.standard_normal((40, 2)) for c in centres])
    idx = cluster_candidates(X, k=5, seed=0)
    assert len(idx) == 5 and len(set(idx.tolist())) == 5
    picked = X[idx]
    # one candidate per blob, each within the blob
    d = np.linalg.norm(picked[:, None] - centres[None], axis=-1)
    assert sorted(d.argmin(axis=1).tolist()) == [0, 1, 2, 3, 4]
    assert d.min(axis=1).max() < 0.3
    np.testing.assert_array_equal(idx, cluster_candidates(X, k=5, seed=0))


def test_cluster_candidates_with_fewer_distinct_points_than_k():
    X = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    idx = cluster_candidates(X, k=5, seed=0)
    assert len(idx) == 2
    assert len(cluster_candidates(np.zeros((0, 6)), k=5, seed=0)) == 0
    assert len(cluster_candidates(np.ones((7, 6)), k=5, seed=0)) == 1


def test_merge_close_keeps_far_points_and_fuses_near_ones():
    near = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.015, 0.0]])
    far = np.array([[0.3, 0.0, 0.0]])
    keep = merge_close(np.concatenate([near, far]), 0.05)
    assert len(keep) == 2 and 3 in keep.tolist()
    # representative is an original candidate, the one nearest the mode
    assert keep[0] in (0, 1, 2)
    assert len(merge_close(near, 0.005)) == 3
    assert merge_close(near[:1], 0.05).tolist() == [0]
    assert len(merge_close(near, 0.0)) == 3


def test_mean_shift_modes_and_labels():
    X = np.array([[0, 0, 0], [0.01, 0, 0], [1, 1, 1], [1.01, 1, 1]], float)
    modes, labels = mean_shift(X, 0.05)
    assert len(modes) == 2
    assert labels[0] == labels[1] != labels[2] == labels[3]
    np.testing.assert_allclose(np.sort(modes[:, 0]), [0.005, 1.005], atol=1e-6)


def test_in_workspace():
    b = np.array([[0, 1], [-1, 1], [0, 0.5]])
    pts = np.array([[0.5, 0, 0.1], [1.5, 0, 0.1], [0.5, 0, -0.1]])
    assert in_workspace(pts, b).tolist() == [True, False, False]


def test_stable_order_by_object_then_position():
    xyz = np.array([[0.2, 0, 0], [0.1, 0, 0], [0.3, 0, 0], [0.1, 0.2, 0], [0.1, 0.1, 0]])
    obj = np.array([1, 1, 0, 0, 0])
    order = stable_order(xyz, obj)
    assert order.tolist() == [4, 3, 2, 1, 0]
    # float noise below 0.1 mm cannot swap keypoints that tie on x
    noisy = xyz + np.array([[0, 0, 0], [1e-6, 0, 0], [0, 0, 0], [-1e-6, 0, 0], [1e-6, 0, 0]])
    assert stable_order(noisy, obj).tolist() == order.tolist()


def test_features_pca_minmax_shapes_and_degenerate_cases():
    rng = np.random.default_rng(1)
    raw = rng.standard_normal((50, 6))
    xyz = rng.random((50, 3))
    f = keypoint_features(raw, xyz)
    assert f.shape == (50, 6)
    assert f.min() >= 0 and f.max() <= 1
    np.testing.assert_allclose(f.max(axis=0), 1.0)
    # constant colors and normals: PCA part is all zero, xyz part still spans [0, 1]
    f = keypoint_features(np.ones((50, 6)), xyz)
    assert np.all(f[:, :3] == 0) and np.allclose(f[:, 3:].max(axis=0), 1)
    assert pca(raw[:1]).shape == (1, 3)
    assert np.all(minmax(np.ones((4, 2))) == 0)


def test_dinov2_hook_needs_a_local_checkpoint(tmp_path):
    with pytest.raises(CheckpointError, match="features.dinov2_checkpoint"):
        make_extractor(FeatureConfig(name="dinov2"))
    with pytest.raises(CheckpointError, match="no config.json"):
        make_extractor(FeatureConfig(name="dinov2", dinov2_checkpoint=str(tmp_path)))
