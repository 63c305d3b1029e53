# A first look at the libero_goal play policies (issue 29, session 3): base vs vls, every goal,
# official init states 10-11 (the demos used 0-9). A smoke measurement, 2 episodes per cell, not the
# issue's evaluation.
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/suite_first_look.yaml --workers 2 \
#       --out experiments/029-libero-goal/eval_first_look
name: libero_goal_first_look
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/1, instructions: ["put the bowl on the stove"]}
  - {task: libero_goal/2, instructions: ["put the wine bottle on top of the cabinet"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
  - {task: libero_goal/4, instructions: ["put the bowl on top of the cabinet"]}
  - {task: libero_goal/5, instructions: ["push the plate to the front of the stove"]}
  - {task: libero_goal/6, instructions: ["put the cream cheese in the bowl"]}
  - {task: libero_goal/7, instructions: ["turn on the stove"]}
  - {task: libero_goal/8, instructions: ["put the bowl on the plate"]}
  - {task: libero_goal/9, instructions: ["put the wine bottle on the rack"]}
perturbations: [none]
methods: [base, vls]
policies: [diffusion]
episodes: 2
seed: 10
overrides: []
