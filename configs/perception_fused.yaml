# Oracle segmentation with the front and wrist cameras fused; pixels refer to the front image.
# vls perceive --task touch_cube --seed 0 --config perception_fused.yaml
cameras: [front, wrist]
segmentation:
  name: oracle
