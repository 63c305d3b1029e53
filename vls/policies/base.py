"""The contract between a frozen base policy and the samplers that drive it.

A ``DenoisingPolicy`` exposes one network evaluation at a time, so the plain sampler
(``vls.policies.sampling``) and the steering sampler (``vls.steering``) can unroll the
denoising loop themselves. Everything here works in the policy's *normalized* action space
(roughly [-1, 1]); ``unnormalize`` maps a chunk to environment actions.

Time conventions are those of ``vls.policies.schedulers``: diffusion steps ``k = K..1`` with
ε-prediction, flow time ``t = 0 (noise) .. 1 (action)`` with velocity prediction.
"""

from __future__ import annotations

from typing import Literal, Protocol, runtime_checkable

from torch import Tensor

from vls.policies.schedulers import DiffusionSchedule, FlowSchedule


@runtime_checkable
class DenoisingPolicy(Protocol):
    kind: Literal["diffusion", "flow"]
    horizon: int  # T, action-chunk length
    action_dim: int  # D (7 joint targets + 1 gripper for the arm policies)
    schedule: DiffusionSchedule | FlowSchedule

    def encode(self, obs: dict[str, Tensor]) -> Tensor:
        """Observation dict (unbatched or batch 1) -> conditioning tensor ``(1, C)``."""

    def model_output(self, x: Tensor, time: int | float, cond: Tensor) -> Tensor:
        """Network output for noisy chunks ``x (B, T, D)`` at diffusion step ``k`` (int) or flow
        time ``t`` (float): ε for diffusion, velocity for flow; ``cond (1, C)`` broadcasts."""

    def unnormalize(self, x: Tensor) -> Tensor:
        """Normalized chunk ``(B, T, D)`` -> environment actions ``(B, T, D)``, differentiable."""

    def normalize(self, actions: Tensor) -> Tensor:
        """Environment actions ``(..., D)`` -> the normalized space (``unnormalize``'s inverse)."""


class ActionToTrajectory(Protocol):
    """Adapter from environment actions to the end-effector trajectory that rewards score."""

    def __call__(self, actions: Tensor) -> Tensor:
        """``actions (B, T, D)`` -> EE positions ``(B, T, 3)``, world frame, metres; differentiable."""
