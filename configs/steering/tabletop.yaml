# The project's default for its own task world (sim/: the 7-DoF arm on the tabletop, touch_cube
# and place_cube, diffusion policies trained on the scripted play data): `vls run` / `vls eval`
# use it unless told otherwise (--set preset=calvin for the paper's Table 2 CALVIN column).
# Tuned on touch_cube with the mock VLM (none / position, seeds 0-37; with the earlier, token-free
# checkpoints, not re-tuned since) and measured on seeds 1000+
# (README: touch_cube 92-100% vs base 18-34%, place_cube 80-98% vs base 2-24% with the current
# checkpoints). Why each value differs
# from Table 2:
# - Rewards here are negative squared distances in m^2 (about -0.1 .. -0.001) over FK positions
#   of normalized joint targets, so the gradient per action element is ~1e-2: lambda_max = 100
#   barely tilts the policy (it stalls at ~8 cm from an out-of-distribution target), 1e4 does.
#   The guidance clip bounds the early, high-noise steps (RMS 1 per element in epsilon units);
#   lambda_max then sets the strength of the late, low-noise steps, where the prior pulls back.
# - score_on x0_direct: the reward of a noisy chunk of joint angles says little about where the
#   arm will go; scoring the clean estimate does (without a backward pass through the network).
# - clip_x0 / clip_output 2.0 on the arm joints, clip_gripper 1.0: normalized actions span the
#   demonstrations' range [-1, 1]; the scripted expert's joint targets for cubes beside the robot
#   reach 1.7-1.9 under `position` (the touch data span less base rotation than the place data:
#   +-0.27 against +-0.39 rad). The gripper command keeps its own range [0, 1]: with 2.0 on it
#   too, place_cube lost 6 of 46 placements under `position` (5 dropped the cube on the carry);
#   bounded at 1.0 it kept 5 of those 6 (README). Base and best-of-n keep 1.0 everywhere.
# - fk_tau 0.003 m^2: with tau = 1 the potentials exp(R / tau) are flat (ESS ~ B, FK never acts).
# - Schmitt thresholds 0.95 / 0.85 and Eq. 8 offset 0.9: the normalized progress of a touch is
#   relative to the first chunk's reward, and at 0.8 the hand is still 5-10 cm away; the mock
#   VLM turns guidance off on "reward high", so the trigger must wait until contact is near.
# - guidance_x0_clip stays off: 0.1 (diffusion) gives demonstration-like joint speeds (<= 0.09
#   rad per step instead of ~0.19) and guards the last low-noise steps against overshoot, at
#   ~50% longer touch episodes under `position`; 0.05 is too slow for flow policies (M = 1).
# - precondition task_space (not in the paper; vls/steering/task_space.py): the reward's gradient
#   over joint targets moves the arm's stiffest joints first; the damped least-squares step moves
#   the gripper along the reward's gradient in space. With the joint-speed limit, measured on
#   seeds 1000+ before the place program's release gate (README): place_cube 100 / 90 / 80 / 96%
#   (none / position / distractor / swap) against 98 / 84 / 68 / 94% with the plain gradient;
#   touch_cube the same successes, in 27 instead of 34 steps under position. With the flow
#   policies (M = 1) it matters more: touch 100 / 100% against 86 / 74% (none / position),
#   place 92 / 72% against 50 / 28%.
# - flow_noise 1.0 (the dataclass default is 0.5): with the flow policies (M = 1), re-drawing all
#   of the forward posterior's noise each step placed 46 / 46 / 42 / 48 of 50 (none / position /
#   distractor / swap) against 47 / 41 / 38 / 46 at 0.5, and touched 199 against 200 of 200
#   (flow_noise.yaml, README).
# - grasp_hold 0.05 m^2 (not in Table 2; vls/steering/grasp_hold.py): while the fingers hold an
#   object and the stage's normalized reward is below controller.release_progress (0.8), a chunk
#   that opens the gripper fully costs as much as a 22 cm miss, so the steered place policy
#   does not drop the cube on the way to the plate.
# - mcmc_window [0.8, 1.0] (the paper: every step): the M = 4 MCMC updates of the diffusion
#   policies only on the last two of the 10 steps, 16 network passes per chunk instead of 40
#   (2.3-2.6x the unsteered chunk instead of 5.7x). Paired by seed on seeds 1000-1009
#   (experiments/030-latency): place_cube position 8 / 10 against 8 / 10 with M = 4 on every
#   step, place_cube none 10 / 10 against 10 / 10, touch_cube position 9 / 10 against 10 / 10,
#   touch_cube none 10 / 10 against 10 / 10 (touches take ~25% more control steps), place_cube
#   distractor 6 / 10 against 6 / 10: 43 against 44 of 50;
#   M = 4 on the first 20% instead placed 0 / 4, on the first step 2 / 4, M = 2 everywhere 2 / 4
#   (the default 3 / 4). Small samples; swap not re-measured. The flow policies run
#   M = 1, which a window does not change (identical chunks). `vls-mcmc-all` is the old schedule.
# - guidance_window / fk_window [0.5, 1.0] (the paper: every step): reward gradients and FK
#   reweighting only on the last half of the denoising steps, where the clean estimate the
#   reward scores is settled: the steered chunk costs 1.9x the unsteered one instead of 2.1x,
#   guidance without MCMC 1.16x instead of 1.32x (experiments/030-latency). Paired by seed, vls,
#   both tasks, both policies, all four conditions, seeds 1000-1019 (320 episodes): 297 against
#   303 successes with every step guided, 3 against 9 discordant pairs (sign test p = 0.15),
#   every loss in an out-of-distribution cell.
steering:
  batch_size: 20          # sample batch size B (Table 2)
  num_steps: 10           # DDIM steps (Table 2: 100; 10 keeps a chunk ~0.5 s on one CPU core)
  mcmc_steps: null        # MCMC refinement: null = the paper's 4 (diffusion) / 1 (flow)
  mcmc_window: [0.8, 1.0] # ... on the last 20% of the denoising steps only (see below)
  guidance_window: [0.5, 1.0]  # reward gradients on the last half of the steps (see below)
  fk_window: [0.5, 1.0]   # FK reweighting / resampling on the last half too (see below)
  lambda_max: 10000.0     # max guidance scale, for rewards in m^2 (Table 2: 100)
  guidance_clip: 1.0      # RMS bound of the guidance correction per element (epsilon units)
  score_on: x0_direct     # reward on the clean estimate, network output held constant
  precondition: task_space  # guidance moves the gripper along the reward's gradient (see above)
  rbf_coef: 20.0          # RBF repulsion coefficient (Table 2)
  fk_tau: 0.003           # FK temperature, m^2 (the paper: 1)
  clip_x0: 2.0            # bound on x0 estimates of the arm joints, normalized (data range = 1)
  clip_output: 2.0        # bound on the returned chunk's arm joints, normalized units
  clip_gripper: 1.0       # both bounds on the gripper channel: its command range [0, 1]
  grasp_hold: 0.05        # keep a held object held until the stage's goal, m^2 (0 = off; see below)
  flow_noise: 1.0         # flow policies: the DDPM-like stochastic sampler, as eta = 1 for diffusion
controller:
  slope: 25.0             # sigmoid adaptive slope   (Eq. 8, see vls/controller.py; Table 2)
  offset: 0.9             # sigmoid adaptive offset  (Table 2: 0.8)
  r_high: 0.95            # upper switching threshold (Eq. 9; Table 2: 0.8)
  r_low: 0.85             # lower switching threshold (Table 2: 0.6)
