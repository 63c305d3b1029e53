# Issue 29, session 4: vls on the articulated goals (and the push) once the drawer handles and the
# stove knob are perceived as parts (sim/libero/parts.py), grasped from the front, and keypoints
# follow the scene on every stage change (the libero preset's run.reperceive_on_stage). Official
# init states 10-11 (tuning states; the demos used 0-9). A smoke measurement, 2 episodes per cell.
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/suite_parts.yaml --workers 1 \
#       --out experiments/029-libero-goal/eval_parts
name: libero_goal_parts
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/7, instructions: ["turn on the stove"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
  - {task: libero_goal/5, instructions: ["push the plate to the front of the stove"]}
perturbations: [none]
methods: [vls]
policies: [diffusion]
episodes: 2
seed: 10
overrides: []
