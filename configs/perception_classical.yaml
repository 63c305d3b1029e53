# Perception without simulator labels: RANSAC table removal + color/shape naming + DBSCAN.
# vls perceive --task place_cube --seed 0 --config perception_classical.yaml
segmentation:
  name: classical
  classical:
    plane_distance: 0.004     # m, RANSAC inlier band around the table plane
    min_height: 0.004         # m above the table; lower points are table
    flat_height: 0.025        # m; lower segments read as plates
    tall_height: 0.07         # m; higher segments read as mugs, cans, bottles
keypoints_per_object: 5       # k of the per-object k-means (VLS Appendix B.1)
merge_radius: 0.05            # m, Mean-Shift merge of near keypoints (VLS Appendix B.1)
