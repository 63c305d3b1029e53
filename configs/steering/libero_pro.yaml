# VLS paper, Table 2, LIBERO-PRO column: flow-matching base policy (pi0.5), action chunk horizon 10
# (the horizon belongs to the trained policy, not to steering).
steering:
  batch_size: 20          # sample batch size B
  num_steps: 50           # denoising / sampling steps
  mcmc_steps: 1           # MCMC refinement: N/A in Table 2 (one update per step)
  lambda_max: 80.0        # max guidance scale
  rbf_coef: 20.0          # RBF repulsion coefficient
controller:
  slope: 25.0             # sigmoid adaptive slope   (Eq. 8, see vls/controller.py)
  offset: 0.8             # sigmoid adaptive offset
  r_high: 0.8             # upper switching threshold (Eq. 9)
  r_low: 0.6              # lower switching threshold
