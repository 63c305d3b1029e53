"""Test-time steering of frozen denoising policies (VLS paper, Sec. 4.2, Algorithm 1).

``steer(policy, cond, reward_fn, adapter, cfg, *, guidance_weight, generator) -> SteeringResult``
samples one action chunk with gradient guidance (``λ = guidance_weight · cfg.lambda_max``), RBF
repulsion, MCMC refinement and Feynman–Kac resampling; ``resolve_method`` maps method names (``vls``, ablations, baselines) to configs.
"""

from vls.steering.config import SteeringConfig
from vls.steering.methods import METHODS, register_method, resolve_method
from vls.steering.presets import PRESETS, load_preset
from vls.steering.sampler import SteeringResult, steer

__all__ = [
    "METHODS", "PRESETS", "SteeringConfig", "SteeringResult", "load_preset", "register_method",
    "resolve_method", "steer",
]
