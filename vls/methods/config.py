"""Configs of the companion-method plug-ins (``RunConfig.methods``), one dataclass per method.

Checkpoint names may hold ``{task}``, filled with the run's task (``hybrid_ar_{task}`` ->
``hybrid_ar_touch_cube``); a name without ``/`` is a bundled checkpoint under ``checkpoints/``,
anything else a folder. Loads no torch.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class GPCConfig:
    """General Policy Composition (paper 000, Eq. 6 / Alg. 1): ``ε(w) = w ε_run + (1 - w) ε_partner``.

    partner: the second frozen policy: ``diffusion`` / ``flow`` (the bundled ``<kind>_<task>``),
        a bundled name or a folder. It must share the run policy's action space and chunk
        length. A flow partner of a diffusion run policy is converted to ε on the run policy's
        noise levels (``vls.methods.gpc.flow_as_epsilon``); the run policy sets the sampler.
    weight: w, the convex weight of the run policy (the partner gets 1 - w), in [0, 1].
    search_grid: weights the test-time search tries (Alg. 1: 0.0, 0.1, ..., 1.0).
    """

    partner: str = "flow"
    weight: float = 0.5
    search_grid: list[float] = field(default_factory=lambda: [round(0.1 * i, 1) for i in range(11)])

    def __post_init__(self) -> None:
        if not 0.0 <= self.weight <= 1.0:
            raise ValueError(f"methods.gpc.weight must be in [0, 1] (a convex weight), got {self.weight}")
        grid = [float(w) for w in self.search_grid]
        if not grid or any(not 0.0 <= w <= 1.0 for w in grid):
            raise ValueError(f"methods.gpc.search_grid must list weights in [0, 1], got {self.search_grid}")
        self.search_grid = grid
        if not self.partner:
            raise ValueError("methods.gpc.partner must name a policy ('flow', 'diffusion', a checkpoint)")


@dataclass
class HybridConfig:
    """HybridVLA's collaborative ensemble (paper 001, Sec. 3.3 / App. C.2).

    checkpoint: the autoregressive action head (``vls.methods.hybrid.ARHead``).
    threshold: θ; when the head's mean token confidence exceeds it, the chunk is the average of
        the AR and the diffusion chunk, else the diffusion chunk alone (the paper: 0.96).
    """

    checkpoint: str = "hybrid_ar_{task}"
    threshold: float = 0.96

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"methods.hybrid.threshold must be in [0, 1], got {self.threshold}")


@dataclass
class FMSteerConfig:
    """FM-Steer's value-guided selection with a lite denoiser (paper 002, supplement Sec. 7-8).

    checkpoint: the flow verifier Q(q, A) and the lite flow denoiser (``vls.methods.fm_steer``).
    candidates: N chunks sampled from the frozen policy per selection (the paper: 10).
    refine_from: flow time τ in (0, 1] the selected chunk is re-noised to before the lite
        denoiser finishes it on the newest observation (1 = no refinement).
    lite_steps: Euler steps of the lite denoiser from τ to 1.
    refresh: the frozen policy proposes new candidates every ``refresh`` chunks; in between the
        lite denoiser refines the rest of the previously selected chunk on the newest
        observation (the cascade: a slow proposer, a fast refiner). 1 = propose every chunk.
    """

    checkpoint: str = "fmsteer_{task}"
    candidates: int = 10
    refine_from: float = 0.7
    lite_steps: int = 2
    refresh: int = 2

    def __post_init__(self) -> None:
        if self.candidates < 1:
            raise ValueError(f"methods.fm_steer.candidates must be >= 1, got {self.candidates}")
        if not 0.0 < self.refine_from <= 1.0:
            raise ValueError(f"methods.fm_steer.refine_from must be in (0, 1], got {self.refine_from}")
        if self.lite_steps < 1 or self.refresh < 1:
            raise ValueError("methods.fm_steer.lite_steps and refresh must be >= 1")


@dataclass
class ResVLAConfig:
    """ResVLA's intent-anchored residual flow (paper 004, Eq. 8-11).

    checkpoint: the intent anchor μ(c) (lowest k DCT modes, regressed) and the residual flow.
    num_steps: Euler steps from the anchor (NFE); 0 = the run's ``steering.num_steps``.
    """

    checkpoint: str = "resvla_{task}"
    num_steps: int = 0

    def __post_init__(self) -> None:
        if self.num_steps < 0:
            raise ValueError(f"methods.resvla.num_steps must be >= 0 (0 = steering.num_steps), got {self.num_steps}")


@dataclass
class MethodsConfig:
    """The plug-in methods' own options (``--set methods.hybrid.threshold=0.94``)."""

    gpc: GPCConfig = field(default_factory=GPCConfig)
    hybrid: HybridConfig = field(default_factory=HybridConfig)
    fm_steer: FMSteerConfig = field(default_factory=FMSteerConfig)
    resvla: ResVLAConfig = field(default_factory=ResVLAConfig)
