"""Contract probes: run a stage function on probe scenes and check what it returns.

Used inside the sandbox worker (and, with ``trust=True``, in the caller's process). For every
stage, on each probe scene (keypoints (K,3) and B trajectories (B,T,3) in a tabletop
workspace) the stage must

- return a 0-dim floating-point tensor (not a Python number, not a (B,) vector),
- be finite, and have a finite gradient w.r.t. the trajectories,
- be deterministic: a second run gives bit-identical value and gradient,
- treat particles independently: its value on the batch equals the mean (the paper's
  ``reward.mean()``) or the sum of its per-particle values, and so does its gradient (a
  program that branches on the batch size fails here),

and over all probe scenes its gradient must not be identically zero (a reward that cannot
steer is an error, not a no-op). Failures raise ProgramRejected with reason ``contract``,
``runtime`` (the program raised; the line and a short traceback are attached) or
``resource`` (memory).
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import dataclass

import torch

from rewards.errors import ProgramRejected
from rewards.static_check import PROGRAM_FILENAME

# A particle's own reward is the stage evaluated on a batch holding that one trajectory
# TRACE_BATCH times: f([x, x]) equals g(x) for a program returning the mean over the batch of
# independent per-particle terms g, and 2 g(x) for one returning the sum (scale 1/2). A batch
# of two, not one, keeps batch-shaped code working: `.squeeze()` would drop a batch of one.
TRACE_BATCH = 2
FORM_SCALE = {"mean": 1.0, "sum": 1.0 / TRACE_BATCH}


def particle_batch(traj_b: torch.Tensor) -> torch.Tensor:
    """(1,T,3) or (T,3) -> (TRACE_BATCH,T,3): one particle repeated (a view, gradients add up)."""
    return traj_b.reshape(1, *traj_b.shape[-2:]).expand(TRACE_BATCH, -1, -1)

# Probe workspace (metres): a tabletop in front of the robot base.
WORKSPACE_LOW = (0.25, -0.35, 0.0)
WORKSPACE_HIGH = (0.75, 0.35, 0.35)


@dataclass(frozen=True)
class ProbeConfig:
    """batch: particles per probe scene; scenes: probe scenes per stage; seed: probe RNG seed;
    rtol/atol: tolerance of the batch-separability check (float32)."""

    batch: int = 4
    scenes: int = 2
    seed: int = 0
    rtol: float = 1e-4
    atol: float = 1e-6

    def __post_init__(self):
        if self.batch < 2:
            raise ValueError(f"ProbeConfig.batch must be >= 2 to test separability, got {self.batch}")
        if self.scenes < 1:
            raise ValueError(f"ProbeConfig.scenes must be >= 1, got {self.scenes}")


def probe_scenes(num_keypoints: int, horizon: int, cfg: ProbeConfig,
                 dtype: torch.dtype = torch.float32, seed_offset: int = 0):
    """Deterministic probe inputs: list of (keypoints (K,3), traj (B,T,3)) on CPU.

    Keypoints are uniform in the workspace; each trajectory starts at a uniform point and
    walks in small random steps, so it looks like an end-effector path.
    """
    gen = torch.Generator().manual_seed(cfg.seed + seed_offset)
    low = torch.tensor(WORKSPACE_LOW, dtype=torch.float64)
    span = torch.tensor(WORKSPACE_HIGH, dtype=torch.float64) - low
    scenes = []
    for _ in range(cfg.scenes):
        keypoints = low + span * torch.rand(num_keypoints, 3, generator=gen, dtype=torch.float64)
        start = low + span * torch.rand(cfg.batch, 1, 3, generator=gen, dtype=torch.float64)
        steps = 0.02 * torch.randn(cfg.batch, horizon, 3, generator=gen, dtype=torch.float64)
        steps[:, 0] = 0.0
        traj = start + steps.cumsum(dim=1)
        scenes.append((keypoints.to(dtype), traj.to(dtype)))
    return scenes


def program_traceback(exc: BaseException, source: str | None, limit: int = 3) -> tuple[int | None, str]:
    """(line of the program that raised or None, short traceback of the program's frames)."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == PROGRAM_FILENAME]
    lines = source.splitlines() if source else []
    text = []
    for frame in frames[-limit:]:
        code = lines[frame.lineno - 1].strip() if frame.lineno and frame.lineno <= len(lines) else ""
        text.append(f"  line {frame.lineno}, in {frame.name}: {code}")
    text.append(f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:300])
    return (frames[-1].lineno if frames else None), "\n".join(text)


def is_memory_error(exc: BaseException) -> bool:
    if isinstance(exc, MemoryError):
        return True
    text = str(exc)
    return isinstance(exc, RuntimeError) and (
        "can't allocate memory" in text or "out of memory" in text or "not enough memory" in text)


def rejection_from_exception(exc: BaseException, stage: int, name: str, source: str | None,
                             during: str) -> ProgramRejected:
    """Classify an exception raised by program code into a ProgramRejected."""
    line, detail = program_traceback(exc, source)
    where = f"line {line}: " if line else ""
    if isinstance(exc, ProgramRejected):  # a guard of the program's torch refused a call
        return ProgramRejected(exc.reason, f"{where}{name}: {exc.message}", line=line,
                               stage=stage, detail=detail)
    if is_memory_error(exc):
        return ProgramRejected("resource", f"{where}{name} ran out of memory while {during} "
                               "(it allocates far more than a reward needs).", line=line,
                               stage=stage, detail=detail)
    if isinstance(exc, RecursionError):
        return ProgramRejected("resource", f"{where}{name} exceeded the recursion limit.",
                               line=line, stage=stage, detail=detail)
    first = str(exc).splitlines()[0] if str(exc) else ""
    return ProgramRejected("runtime", f"{where}{name} raised {type(exc).__name__} while "
                           f"{during}: {first}"[:500], line=line, stage=stage, detail=detail)


def _call(fn: Callable, stage: int, name: str, source: str | None, keypoints, traj, during: str):
    try:
        return fn(keypoints, traj)
    except Exception as exc:  # noqa: BLE001 - any failure of program code is a rejection
        raise rejection_from_exception(exc, stage, name, source, during) from None


def check_output(out, stage: int, name: str, what: str = "") -> torch.Tensor:
    """Reject anything but a finite 0-dim floating tensor."""
    suffix = f" {what}" if what else ""
    if not isinstance(out, torch.Tensor):
        kind = "None (missing return?)" if out is None else f"a {type(out).__name__}"
        raise ProgramRejected("contract", f"{name} returned {kind}{suffix}; it must return a "
                              "0-dim tensor such as reward.mean().", stage=stage)
    if out.dim() != 0:
        raise ProgramRejected("contract", f"{name} returned a tensor of shape {tuple(out.shape)}"
                              f"{suffix}; it must return a scalar: end with `return reward.mean()`.",
                              stage=stage)
    if not out.is_floating_point():
        raise ProgramRejected("contract", f"{name} returned a {out.dtype} tensor{suffix}; the "
                              "reward must be floating point.", stage=stage)
    if not bool(torch.isfinite(out.detach())):
        raise ProgramRejected("contract", f"{name} returned {out.item()}{suffix}; the reward must "
                              "be finite (guard divisions and logs with a small epsilon, clamp "
                              "acos/sqrt arguments).", stage=stage)
    return out


def _value_and_grad(fn, stage, name, source, keypoints, traj, one_particle: bool = False):
    """(value, gradient w.r.t. traj) of ``fn`` on the batch ``traj`` (B,T,3), or with
    ``one_particle`` on ``particle_batch(traj)`` for one trajectory (T,3)."""
    x = traj.clone().requires_grad_(True)
    what = "for a single particle" if one_particle else ""
    out = _call(fn, stage, name, source, keypoints, particle_batch(x) if one_particle else x,
                "probing one particle" if one_particle else "probing")
    out = check_output(out, stage, name, what)
    if not out.requires_grad:
        raise ProgramRejected("contract", f"{name}'s reward does not depend differentiably on "
                              "action_sequence (no gradient); compute it from action_sequence "
                              "with torch operations and do not detach it.", stage=stage)
    try:
        (grad,) = torch.autograd.grad(out, x, allow_unused=True)
    except RuntimeError as exc:
        raise rejection_from_exception(exc, stage, name, source, "differentiating") from None
    if grad is None:
        raise ProgramRejected("contract", f"{name}'s reward has no gradient w.r.t. "
                              "action_sequence.", stage=stage)
    if not bool(torch.isfinite(grad).all()):
        raise ProgramRejected("contract", f"{name}'s gradient is not finite (e.g. the norm of a "
                              "zero vector or sqrt at 0); add a small epsilon.", stage=stage)
    return out.detach(), grad


@dataclass
class StageProbe:
    """What probing found for one stage, on the first probe scene.

    reward: the program's value on the batch; grad_norm: norm of its gradient w.r.t. the
    batch; form: "mean" or "sum", how the program combines its particles; per_particle: each
    particle's own reward (see TRACE_BATCH).
    """

    reward: float
    grad_norm: float
    form: str
    per_particle: list[float]


def per_particle_direct(fn: Callable, keypoints: torch.Tensor, traj: torch.Tensor,
                        form: str) -> torch.Tensor:
    """Each particle's own reward by running ``fn`` once per particle: (B,T,3) -> (B,)."""
    return torch.stack([fn(keypoints, particle_batch(traj[b])) for b in range(traj.shape[0])]) \
        * FORM_SCALE[form]


def probe_stage(fn: Callable, stage: int, name: str, source: str | None, num_keypoints: int,
                horizon: int, cfg: ProbeConfig) -> StageProbe:
    """Run every contract check for one stage; raise ProgramRejected on the first failure."""
    any_grad = False
    result = None
    for scene, (keypoints, traj) in enumerate(probe_scenes(num_keypoints, horizon, cfg)):
        out, grad = _value_and_grad(fn, stage, name, source, keypoints, traj)
        out2, grad2 = _value_and_grad(fn, stage, name, source, keypoints, traj)
        if not (torch.equal(out, out2) and torch.equal(grad, grad2)):
            raise ProgramRejected("contract", f"{name} is not deterministic: two runs on the "
                                  "same input differ (random numbers are not allowed in a "
                                  "reward).", stage=stage)
        any_grad = any_grad or bool((grad != 0).any())
        raw, raw_grads = [], []
        for b in range(traj.shape[0]):
            value, grad_b = _value_and_grad(fn, stage, name, source, keypoints,
                                            traj[b], one_particle=True)
            raw.append(value)
            raw_grads.append(grad_b)
        raw = torch.stack(raw)
        form = _combination(out, raw, cfg)
        if form is None:
            raise ProgramRejected(
                "contract", f"{name} mixes particles: its value on a batch of {traj.shape[0]} "
                f"trajectories ({out.item():.6g}) is neither the mean ({raw.mean().item():.6g}) "
                "nor the sum of its per-trajectory values. Compute one reward per trajectory, "
                "shape (B,), and return reward.mean().", stage=stage)
        expected = torch.stack(raw_grads) * FORM_SCALE[form] / (
            traj.shape[0] if form == "mean" else 1)
        if (grad - expected).abs().max() > 1e-3 * expected.abs().max() + cfg.atol:
            raise ProgramRejected(
                "contract", f"{name} is not the same function at every batch size: the "
                "gradient of its batch value is not the gradient of its per-trajectory "
                "values (does it branch on action_sequence.shape[0]?). Compute the same "
                "reward for every trajectory and return reward.mean().", stage=stage)
        if scene == 0:
            per_particle = (raw * FORM_SCALE[form]).tolist()
            result = StageProbe(float(out), float(grad.norm()), form, per_particle)
    if not any_grad:
        raise ProgramRejected("contract", f"{name}'s gradient w.r.t. action_sequence is zero "
                              f"on every probe trajectory, so it cannot steer (saturated clamp, "
                              "detached or constant reward?).", stage=stage)
    return result


def _combination(out: torch.Tensor, raw: torch.Tensor, cfg: ProbeConfig) -> str | None:
    """'mean' if out = mean_b raw_b, 'sum' if out = sum_b raw_b * FORM_SCALE['sum'], else None."""
    out = out.double()
    raw = raw.double()
    for form, value in (("mean", raw.mean()), ("sum", raw.sum() * FORM_SCALE["sum"])):
        if torch.allclose(out, value, rtol=cfg.rtol, atol=cfg.atol):
            return form
    return None
