"""The reward-program contract: ``compile_program`` -> ``RewardProgram`` or ``ProgramRejected``.

    from rewards import compile_program, ProgramRejected
    prog = compile_program(source, num_keypoints=15, horizon=16)
    r = prog.reward(1, keypoints, traj)     # (K,3), (B,T,3) -> (B,), differentiable w.r.t. traj

Validation happens in three layers (see DESIGN.md and the modules named here):

1. ``rewards.static_check`` in this process, on the syntax tree only;
2. ``rewards.worker`` in a locked-down worker process (``rewards.pool``, ``rewards.isolation``),
   which runs each stage on probe inputs and checks the contract (``rewards.probe``);
3. ``rewards.graph``: the worker traces each stage into ATen ops and returns a plain-data
   graph; this process rebuilds it from its own op table and replays it with autograd.

Before accepting, this process replays every stage graph itself (``_check_in_parent``): on the
worker's first probe scene it must give the values the worker measured; at batch sizes 1, 3
and the deployment batch ``SandboxConfig.deployment_batch`` (20, Table 2) it must be finite
with a gradient somewhere; at the deployment batch the cached batched path (built here, once)
must equal the vmap path, and one reward+gradient call must take at most
``SandboxConfig.max_reward_ms``.

Parent-side bound. For an accepted program, the forward pass of one ``reward`` call at batch B
creates at most B * ``GraphLimits.max_total_elements`` tensor elements per stage (250k per
particle by default: at B = 20, 5e6 elements, 20 MB in float32, 40 MB in float64), costs at
most B * ``GraphLimits.max_work`` FLOP-equivalents (2e6 per particle, 4e7 at B = 20) and
dispatches at most ``GraphLimits.max_nodes`` (1000) ops of the particle graph; the backward
pass works on tensors of the same shapes (a small multiple, not a proven factor). All of it is
measured on the meta device from shapes alone before anything runs (``rewards.graph``), and
the timed reward+gradient call at the deployment batch must stay under
``SandboxConfig.max_reward_ms`` (100 ms). The first call for a new (B, dtype, device) also
traces the cached batched graph once, for graphs of at most ``rewards.graph.MAX_BATCHED_NODES``
(200) ops; larger ones always run through vmap, so no first call costs seconds. ``RewardProgram.costs``
holds what each stage measured; ``tests/rewards/bench_parent_bound.py`` measures programs
built at each limit.

``compile_program`` raises only ``ProgramRejected`` for anything a program can cause (and
ValueError/TypeError for bad arguments); a failure of the replay in this process is a
rejection, never a crash of the caller.

The generated source is never executed in this process, unless ``trust=True`` (the CLI's
``--trust-generated-code``), which skips layers 2-3 and runs the stage functions here directly;
it is meant for programs a user wrote, is off by default and logs a warning every time.

Per-particle rewards. ``reward`` returns each particle's own reward r_b: the stage evaluated
on a batch that holds only particle b's trajectory (twice, so batch-shaped code such as a bare
``.squeeze()`` keeps its meaning; see ``rewards.probe.TRACE_BATCH``), for all particles at once.
For a program in the paper's format (``return reward.mean()`` over independent per-particle
terms) r_b is exactly its term for particle b: mean_b r_b is the program's own value on the
batch, and the gradient of r_b w.r.t. traj[b] is B times the gradient of that batch mean
(programs returning the batch sum are scaled to the same r_b). The worker rejects programs
whose batch value is not the mean (or sum) of the per-particle values, so this reading is
never a silent reinterpretation of a program that couples its particles.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import torch

from rewards.errors import REASONS, ProgramRejected
from rewards.graph import GraphError, GraphLimits, ReplayGraph, graph_rejection
from rewards.probe import (
    FORM_SCALE,
    ProbeConfig,
    StageProbe,
    is_memory_error,
    particle_batch,
    per_particle_direct,
    probe_scenes,
    probe_stage,
)
from rewards.static_check import StaticLimits, check_source, compile_checked

logger = logging.getLogger(__name__)

TRUST_WARNING = ("TRUSTED MODE: the reward program runs unsandboxed inside this process "
                 "(--trust-generated-code / trust=True). Use it only for code you wrote yourself; "
                 "never for VLM output.")


class RewardProgram:
    """A validated reward program with ``num_stages`` stages.

    ``reward(stage, keypoints (K,3), traj (B,T,3)) -> (B,)`` for stage in 1..num_stages.
    Sandboxed programs replay traced graphs (``trusted`` False); trusted ones call the stage
    functions directly. ``probes[i]`` holds what validation measured for stage i+1 on the first
    probe scene; ``isolation`` the worker's isolation report (None when trusted);
    ``validation_seconds`` the wall time of compile_program; ``costs[i]`` what the parent
    measured for stage i+1 (``nodes``, ``elements`` and ``work`` per particle, ``reward_ms``
    of one reward+gradient call at ``batch``; empty when trusted or rebuilt from data).
    """

    def __init__(self, source: str, num_keypoints: int, horizon: int, stages: list,
                 probes: list[StageProbe], *, trusted: bool, isolation: dict | None = None,
                 validation_seconds: float = 0.0, costs: list[dict] | None = None):
        self.source = source
        self.num_keypoints = num_keypoints
        self.horizon = horizon
        self._stages = stages
        self.probes = probes
        self.trusted = trusted
        self.isolation = isolation
        self.validation_seconds = validation_seconds
        self.costs = costs or []

    @property
    def num_stages(self) -> int:
        return len(self._stages)

    def graph(self, stage: int) -> ReplayGraph:
        """The replay graph of a stage (sandboxed programs only)."""
        self._check_stage(stage)
        if self.trusted:
            raise ValueError("a trusted program has no traced graph; compile it with trust=False")
        return self._stages[stage - 1]

    def reward(self, stage: int, keypoints: torch.Tensor, traj: torch.Tensor) -> torch.Tensor:
        """Per-particle rewards of ``stage``: keypoints (K,3), traj (B,T,3) -> (B,).

        Differentiable w.r.t. traj (and keypoints); runs on traj's device, in the promoted
        floating dtype of keypoints and traj.
        """
        self._check_stage(stage)
        self._check_inputs(keypoints, traj)
        return self._stages[stage - 1].per_particle(keypoints, traj)

    def stage_fn(self, stage: int, keypoints: torch.Tensor) -> Callable[[torch.Tensor], torch.Tensor]:
        """``traj (B,T,3) -> (B,)`` for one stage and fixed keypoints (a steering reward_fn)."""
        self._check_stage(stage)
        return lambda traj: self.reward(stage, keypoints, traj)

    def _check_stage(self, stage: int) -> None:
        if type(stage) is not int or not 1 <= stage <= self.num_stages:
            raise ValueError(f"stage must be an int in 1..{self.num_stages} (as in "
                             f"stageN_guidance), got {stage!r}")

    def _check_inputs(self, keypoints: torch.Tensor, traj: torch.Tensor) -> None:
        if not isinstance(keypoints, torch.Tensor) or not isinstance(traj, torch.Tensor):
            raise TypeError("keypoints and traj must be torch tensors")
        if tuple(keypoints.shape) != (self.num_keypoints, 3):
            raise ValueError(f"keypoints must have shape ({self.num_keypoints}, 3) as compiled, "
                             f"got {tuple(keypoints.shape)}; recompile with "
                             f"num_keypoints={keypoints.shape[0] if keypoints.dim() else '?'}")
        if traj.dim() != 3 or traj.shape[1] != self.horizon or traj.shape[2] != 3 \
                or traj.shape[0] < 1:
            raise ValueError(f"traj must have shape (B, {self.horizon}, 3) as compiled, got "
                             f"{tuple(traj.shape)}; recompile with horizon=T for another T")
        if not (keypoints.is_floating_point() and traj.is_floating_point()):
            raise TypeError(f"keypoints and traj must be floating point, got {keypoints.dtype} "
                            f"and {traj.dtype}")
        if keypoints.device != traj.device:
            raise ValueError(f"keypoints are on {keypoints.device} but traj on {traj.device}")

    def to_dict(self) -> dict:
        """Plain data: the source and, when sandboxed, the graphs (``from_dict`` rebuilds it
        without re-running the sandbox: a graph holds no code)."""
        data = {"source": self.source, "num_keypoints": self.num_keypoints,
                "horizon": self.horizon, "trusted": self.trusted,
                "probes": [vars(p) for p in self.probes]}
        if not self.trusted:
            data["graphs"] = [g.description for g in self._stages]
        return data

    @classmethod
    def from_dict(cls, data: dict, limits: GraphLimits | None = None) -> RewardProgram:
        if data.get("trusted") or "graphs" not in data:
            raise ValueError("only sandboxed programs can be rebuilt from data; compile the "
                             "source again")
        try:
            stages = [ReplayGraph.from_dict(g, limits) for g in data["graphs"]]
        except GraphError as exc:
            raise ValueError(f"invalid reward graph: {exc}") from None
        probes = [StageProbe(**p) for p in data.get("probes", [])]
        return cls(data["source"], int(data["num_keypoints"]), int(data["horizon"]), stages,
                   probes, trusted=False)

    def __repr__(self) -> str:
        mode = "trusted, in-process" if self.trusted else "sandboxed graph replay"
        return (f"RewardProgram(num_stages={self.num_stages}, K={self.num_keypoints}, "
                f"T={self.horizon}, {mode})")


class _DirectStage:
    """A stage function run in this process (trusted mode), per particle as in
    ``rewards.probe.particle_batch``: vectorized with vmap, or one particle at a time."""

    def __init__(self, fn: Callable, form: str, vectorized: bool):
        self.fn = fn
        self.form = form
        self.vectorized = vectorized

    def per_particle(self, keypoints: torch.Tensor, traj: torch.Tensor) -> torch.Tensor:
        if not self.vectorized:
            return per_particle_direct(self.fn, keypoints, traj, self.form)
        scale = FORM_SCALE[self.form]

        def one(kp: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
            return self.fn(kp, particle_batch(x)) * scale

        return torch.func.vmap(one, in_dims=(None, 0))(keypoints, traj.unsqueeze(1))


def compile_program(source: str, num_keypoints: int, horizon: int, trust: bool = False, *,
                    pool=None, config=None) -> RewardProgram:
    """Validate a reward program and return it, or raise ProgramRejected.

    source: Python text in the paper's format (``num_stages = N`` and
    ``stageN_guidance(keypoints, action_sequence)`` functions, torch available as a name).
    num_keypoints, horizon: K and T of the inputs the program will see (probing uses them).
    trust: skip the worker and the graph handoff and run the code in this process (see the
    module docstring). pool: a ``rewards.pool.WorkerPool`` (default: the process-wide pool).
    config: a ``rewards.pool.SandboxConfig`` for the static limits and probes when no pool is
    given explicitly (the default pool uses the defaults).
    """
    started = time.perf_counter()
    for name, value in (("num_keypoints", num_keypoints), ("horizon", horizon)):
        if type(value) is not int or value < 1:
            raise ValueError(f"{name} must be a positive int, got {value!r}")
    if config is None and pool is not None:
        config = pool.config
    static = config.static if config is not None else StaticLimits()
    probe_cfg = config.probe if config is not None else ProbeConfig()
    checked = check_source(source, static)
    if trust:
        return _compile_trusted(checked, num_keypoints, horizon, probe_cfg, started)

    if pool is None:
        from rewards.pool import default_pool
        pool = default_pool()
    answer = pool.validate(source, num_keypoints, horizon)
    stages, probes, costs = [], [], []
    for item in answer["stages"]:
        index, graph, probe = _parse_stage(item, pool.config.graph)
        costs.append(_check_in_parent(graph, probe, index, num_keypoints, horizon,
                                      pool.config))
        stages.append(graph)
        probes.append(probe)
    if len(stages) != checked.num_stages:
        raise ProgramRejected("structure", f"the sandbox returned {len(stages)} stages, the "
                              f"program declares {checked.num_stages}")
    program = RewardProgram(source, num_keypoints, horizon, stages, probes, trusted=False,
                            isolation=pool.isolation_report,
                            validation_seconds=time.perf_counter() - started, costs=costs)
    logger.debug("accepted %r in %.3f s", program, program.validation_seconds)
    return program


def _parse_stage(item: dict, limits: GraphLimits) -> tuple[int, ReplayGraph, StageProbe]:
    """(stage number, validated graph, probe) from one stage of the worker's answer."""
    try:
        index = int(item["stage"])
        probe = StageProbe(**item["probe"])
        description = item["graph"]
    except (KeyError, TypeError, ValueError) as exc:
        raise ProgramRejected("runtime", f"the sandbox worker sent a malformed stage: {exc}") \
            from None
    try:
        return index, ReplayGraph.from_dict(description, limits), probe
    except GraphError as exc:
        raise graph_rejection(exc, index, f"stage {index}") from None


def _check_in_parent(graph: ReplayGraph, probe: StageProbe, index: int, num_keypoints: int,
                     horizon: int, config) -> dict:
    """Replay a stage here before accepting it (see the module docstring); return its costs.

    Every failure is a ProgramRejected: ``contract`` (values differ from the worker's, from
    the vmap path, not finite, zero gradient), ``resource`` (too slow, out of memory),
    ``runtime`` (the replay raised).
    """
    name = f"stage {index}"
    batch = config.deployment_batch
    try:
        keypoints, traj = probe_scenes(num_keypoints, horizon, config.probe)[0]
        with torch.no_grad():
            mine = graph.per_particle_vmap(keypoints, traj)
        theirs = torch.tensor(probe.per_particle, dtype=mine.dtype)
        if mine.shape != theirs.shape or not torch.allclose(mine, theirs, rtol=1e-4, atol=1e-6):
            raise ProgramRejected("contract", f"{name}: the replayed graph disagrees with "
                                  "the values the sandbox measured.", stage=index)
        deploy = ProbeConfig(batch=max(batch, 2), scenes=config.probe.scenes,
                             seed=config.probe.seed + 1)
        any_grad = False
        for keypoints, traj in probe_scenes(num_keypoints, horizon, deploy):
            for size in sorted({1, 3, batch}):
                any_grad |= _check_batch(graph, keypoints, traj[:size], name, index,
                                         batched=size == batch)
        if not any_grad:
            raise ProgramRejected("contract", f"{name}: the replayed graph's gradient is zero "
                                  f"on every trajectory at batch sizes 1, 3 and {batch}, so "
                                  "it cannot steer.", stage=index)
        reward_ms = _time_call(graph, keypoints, traj[:batch])
    except ProgramRejected:
        raise
    except Exception as exc:  # noqa: BLE001 - whatever the replay raised, reject cleanly
        reason = "resource" if is_memory_error(exc) else "runtime"
        raise ProgramRejected(reason, f"{name}: replaying its traced graph in this process "
                              f"failed: {type(exc).__name__}: {str(exc)[:300]}",
                              stage=index) from None
    if reward_ms > config.max_reward_ms:
        raise ProgramRejected("resource", f"{name}: one reward+gradient call at batch {batch} "
                              f"takes {reward_ms:.0f} ms here, more than the limit of "
                              f"{config.max_reward_ms:g} ms; use fewer and smaller tensor "
                              "operations.", stage=index)
    cost = graph.cost
    return {"nodes": cost.nodes, "elements": cost.elements, "work": cost.work,
            "batch": batch, "reward_ms": reward_ms}


def _check_batch(graph: ReplayGraph, keypoints: torch.Tensor, traj: torch.Tensor, name: str,
                 index: int, batched: bool) -> bool:
    """Rewards and gradient of the replay at this batch size must be finite (and with
    ``batched``, the cached batched path, built here once for the deployment batch, must
    equal the vmap path); True if the gradient is nonzero somewhere."""
    x = traj.clone().requires_grad_(True)
    rewards = graph.per_particle(keypoints, x) if batched else graph.per_particle_vmap(
        keypoints, x)
    (grad,) = torch.autograd.grad(rewards.sum(), x)
    with torch.no_grad():
        reference = graph.per_particle_vmap(keypoints, traj) if batched else rewards
    if not (torch.isfinite(rewards).all() and torch.isfinite(grad).all()):
        raise ProgramRejected("contract", f"{name}: the replayed graph gives a non-finite "
                              f"reward or gradient at batch {traj.shape[0]}; guard divisions, "
                              "logs and square roots with a small epsilon.", stage=index)
    if not torch.allclose(rewards.detach(), reference, rtol=1e-5, atol=1e-6):
        raise ProgramRejected("contract", f"{name}: the batched replay disagrees with the "
                              f"per-particle replay at batch {traj.shape[0]}.", stage=index)
    return bool((grad != 0).any())


def _time_call(graph: ReplayGraph, keypoints: torch.Tensor, traj: torch.Tensor,
               repeats: int = 3) -> float:
    """Fastest of ``repeats`` reward+gradient calls, in CPU milliseconds of this process (the
    graph is warm). CPU time, not wall time: a program's verdict must not depend on how busy
    the machine is while it is checked (a replay re-checks the recorded program)."""
    best = float("inf")
    for _ in range(repeats):
        x = traj.clone().requires_grad_(True)
        start = time.process_time()
        torch.autograd.grad(graph.per_particle(keypoints, x).sum(), x)
        best = min(best, 1e3 * (time.process_time() - start))
    return best


def _compile_trusted(checked, num_keypoints: int, horizon: int, cfg: ProbeConfig,
                     started: float) -> RewardProgram:
    logger.warning(TRUST_WARNING)
    namespace = compile_checked(checked, torch)
    stages, probes = [], []
    for index, name in enumerate(checked.stage_names, start=1):
        fn = namespace[name]
        probe = probe_stage(fn, index, name, checked.source, num_keypoints, horizon, cfg)
        keypoints, traj = probe_scenes(num_keypoints, horizon, cfg)[0]
        stage = _DirectStage(fn, probe.form, vectorized=True)
        try:
            ok = torch.allclose(stage.per_particle(keypoints, traj).detach(),
                                torch.tensor(probe.per_particle), rtol=1e-4, atol=1e-6)
        except Exception:  # noqa: BLE001 - vmap cannot run it: loop over particles instead
            ok = False
        if not ok:
            logger.info("stage %d: vmap unavailable, evaluating particles one by one", index)
            stage = _DirectStage(fn, probe.form, vectorized=False)
        stages.append(stage)
        probes.append(probe)
    return RewardProgram(checked.source, num_keypoints, horizon, stages, probes, trusted=True,
                         validation_seconds=time.perf_counter() - started)


__all__ = ["REASONS", "ProgramRejected", "RewardProgram", "compile_program", "TRUST_WARNING"]
