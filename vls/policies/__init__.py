"""Frozen base policies: diffusion and flow-matching chunk policies on a temporal U-Net.

``load_policy(path_or_name, device)`` loads a checkpoint folder or a bundled reference
checkpoint (``"diffusion_touch_cube"``, ``"flow_place_cube"`` ...). The denoising interface the
samplers drive is ``vls.policies.base.DenoisingPolicy``; schedules and their time conventions are
in ``vls.policies.schedulers``; the plain sampling loops in ``vls.policies.sampling``.
"""

from vls.policies import diffusion, flow  # noqa: F401  (register the built-in kinds)
from vls.policies.base import ActionToTrajectory, DenoisingPolicy
from vls.policies.checkpoint import CheckpointError, load_policy, save_checkpoint
from vls.policies.config import PolicyConfig
from vls.policies.model import POLICIES, ChunkPolicy, make_policy, register_policy
from vls.policies.schedulers import DiffusionSchedule, FlowSchedule

__all__ = [
    "POLICIES", "ActionToTrajectory", "CheckpointError", "ChunkPolicy", "DenoisingPolicy", "DiffusionSchedule",
    "FlowSchedule", "PolicyConfig", "load_policy", "make_policy", "register_policy", "save_checkpoint",
]
