# VLS paper, Table 2, CALVIN column: diffusion base policy (U-Net, DDIM), action chunk horizon 16
# (the horizon belongs to the trained policy, not to steering; ours is 16 as well).
steering:
  batch_size: 20          # sample batch size B
  num_steps: 100          # denoising / sampling steps
  mcmc_steps: 4           # MCMC refinement steps
  lambda_max: 100.0       # max guidance scale
  rbf_coef: 20.0          # RBF repulsion coefficient
controller:
  slope: 25.0             # sigmoid adaptive slope   (Eq. 8, see vls/controller.py)
  offset: 0.8             # sigmoid adaptive offset
  r_high: 0.8             # upper switching threshold (Eq. 9)
  r_low: 0.6              # lower switching threshold
