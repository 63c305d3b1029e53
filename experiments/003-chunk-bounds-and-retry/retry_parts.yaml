# issue 6: what each part of the retried grasp (retry.yaml) does on flow place_cube under
# `position`, one eval per combination, each into its own folder, e.g.
#   vls eval --suite experiments/003-chunk-bounds-and-retry/retry_parts.yaml --workers 2 --set open_on_retry=false --set reperceive_on_retry=false --set "perception.cameras=[front]" --out outputs/steering_eval/retry_parts_none
#   vls eval --suite experiments/003-chunk-bounds-and-retry/retry_parts.yaml --workers 2 --set reperceive_on_retry=false --set "perception.cameras=[front]" --out outputs/steering_eval/retry_parts_open
#   vls eval --suite experiments/003-chunk-bounds-and-retry/retry_parts.yaml --workers 2 --set "perception.cameras=[front]" --out outputs/steering_eval/retry_parts_open_look
name: retry_parts
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "steering.flow_noise=0.5"]
