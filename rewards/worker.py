"""The sandbox worker process (layer 2, and the tracing half of layer 3).

Started by ``rewards.pool`` as a fresh interpreter (``python -I -c <boot> ROOT CONFIG``, or by
hand as ``python -m rewards.worker CONFIG``), never forked from a process that has torch
loaded. Start-up: import torch and the tracer, run one built-in program end to end so every
lazy import and first-call cost is paid, then lock the process down
(``rewards.isolation.apply_isolation``) and print one ready line. After that it reads one JSON
request per line on stdin and answers one JSON line on its private copy of stdout:

    request:  {"id": 3, "source": "...", "num_keypoints": 15, "horizon": 16, "cpu_seconds": 10}
    answer:   {"id": 3, "ok": true, "num_stages": 2, "seconds": 0.08,
               "stages": [{"stage": 1, "graph": {...rewards.graph description...},
                           "probe": {"reward": -0.1, "grad_norm": 0.3, "form": "mean",
                                     "per_particle": [...]}}, ...]}
          or  {"id": 3, "ok": false, "rejection": {"reason": "contract", "message": ...}}

For each request the worker re-runs the static gate (it never executes an ungated program),
executes the module's top level (only ``num_stages`` and ``def``s) with the gate's restricted
``torch``, probes every stage (``rewards.probe``), traces it on one particle's batch into ATen
ops, checks the graph (ops, shapes, cost and index ranges, ``rewards.graph``), and replays its
own description on fresh inputs against direct execution, requiring finite values and a
gradient somewhere, before answering. Nothing but data leaves the process. The worker exits
when stdin closes.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import asdict

WARMUP_PROGRAM = """
num_stages = 1
def stage1_guidance(keypoints, action_sequence):
    w = torch.where(torch.arange(action_sequence.shape[1]) > 1, torch.tensor(2.0), torch.tensor(1.0))
    idx = torch.tensor([0], dtype=torch.long)
    d = torch.norm(action_sequence - keypoints[idx][0], dim=-1)
    s = torch.softmax(-d, dim=-1).max(dim=1).values
    c = torch.nn.functional.cosine_similarity(action_sequence[:, 0], action_sequence[:, -1], dim=-1)
    return (-(d ** 2 * w).sum(dim=1) + 0.1 * s + 0.01 * c).mean()
"""


def handle(request: dict, settings) -> dict:
    """Validate one program; return the answer dict (never raises for program faults)."""
    import torch

    from rewards.errors import ProgramRejected
    from rewards.graph import GraphError, graph_rejection, trace_stage
    from rewards.probe import (
        FORM_SCALE,
        is_memory_error,
        particle_batch,
        probe_scenes,
        probe_stage,
        rejection_from_exception,
    )
    from rewards.static_check import check_source, compile_checked

    started = time.perf_counter()
    source = request["source"]
    num_keypoints = int(request["num_keypoints"])
    horizon = int(request["horizon"])
    answer = {"id": request.get("id")}
    try:
        checked = check_source(source, settings.static)
        namespace = compile_checked(checked, torch)
        stages = []
        for index, name in enumerate(checked.stage_names, start=1):
            fn = namespace[name]
            probe = probe_stage(fn, index, name, source, num_keypoints, horizon, settings.probe)
            keypoints, traj = probe_scenes(num_keypoints, horizon, settings.probe)[0]
            one = particle_batch(traj[0]).contiguous()
            try:
                description = trace_stage(fn, keypoints, one, settings.graph,
                                          scale=FORM_SCALE[probe.form])
            except GraphError as exc:
                raise graph_rejection(exc, index, name) from None
            except Exception as exc:  # noqa: BLE001 - program code raised while tracing
                if "_local_scalar_dense" in str(exc) or "data-dependent" in str(exc):
                    raise ProgramRejected(
                        "contract", f"{name} turns a tensor into a Python value (float(), int(), "
                        "bool(), `if`/`and`/`or`/min()/range() on a tensor, a size or count "
                        "taken from a tensor): the reward would not follow the trajectory. Keep "
                        "values as tensors and use torch.where and torch.stack.",
                        stage=index) from None
                raise rejection_from_exception(exc, index, name, source, "tracing") from None
            _verify_replay(fn, index, name, source, description, probe.form, num_keypoints,
                           horizon, settings)
            stages.append({"stage": index, "graph": description, "probe": asdict(probe)})
        answer.update(ok=True, num_stages=checked.num_stages, stages=stages)
    except ProgramRejected as rej:
        answer.update(ok=False, rejection=rej.to_dict())
    except Exception as exc:  # noqa: BLE001 - report, never crash the protocol
        reason = "resource" if is_memory_error(exc) else "runtime"
        answer.update(ok=False, rejection=ProgramRejected(
            reason, f"sandbox worker failed: {type(exc).__name__}: {exc}"[:500]).to_dict())
    answer["seconds"] = time.perf_counter() - started
    return answer


def _verify_replay(fn, index, name, source, description, form, num_keypoints, horizon,
                   settings):
    """Replay the description on fresh inputs: it must match direct per-particle execution,
    and the graph itself must be finite with a gradient that is not zero everywhere."""
    import torch

    from rewards.errors import ProgramRejected
    from rewards.graph import GraphError, ReplayGraph, graph_rejection
    from rewards.probe import per_particle_direct, probe_scenes, rejection_from_exception

    try:
        graph = ReplayGraph.from_dict(description, settings.graph)
    except GraphError as exc:
        raise graph_rejection(exc, index, name) from None
    scenes = probe_scenes(num_keypoints, horizon, settings.probe, seed_offset=7919)
    any_grad = False
    for keypoints, traj in scenes:
        x = traj.clone().requires_grad_(True)
        try:
            direct = per_particle_direct(fn, keypoints, x, form)
            (g_direct,) = torch.autograd.grad(direct.sum(), x)
        except Exception as exc:  # noqa: BLE001 - program code raised on new inputs
            raise rejection_from_exception(exc, index, name, source, "probing new inputs") \
                from None
        y = traj.clone().requires_grad_(True)
        try:
            replay = graph.per_particle_vmap(keypoints, y)
            (g_replay,) = torch.autograd.grad(replay.sum(), y)
        except Exception as exc:  # noqa: BLE001
            raise rejection_from_exception(exc, index, name, source,
                                           "replaying its traced graph per particle") from None
        if not (torch.isfinite(replay).all() and torch.isfinite(g_replay).all()):
            raise ProgramRejected("contract", f"{name}: its traced graph gives a non-finite "
                                  "reward or gradient on new inputs; guard divisions, logs and "
                                  "square roots with a small epsilon.", stage=index)
        any_grad = any_grad or bool((g_replay != 0).any())
        if not (torch.allclose(replay, direct, rtol=1e-5, atol=1e-6)
                and torch.allclose(g_replay, g_direct, rtol=1e-5, atol=1e-6)):
            raise ProgramRejected(
                "contract", f"{name}: its traced tensor graph does not reproduce it on new "
                "inputs (max reward difference "
                f"{(replay - direct).abs().max().item():.3g}); the result must follow from "
                "tensor operations on the inputs alone.", stage=index)
    if not any_grad:
        raise ProgramRejected("contract", f"{name}: its traced graph has a zero gradient on "
                              "every new probe trajectory, so it cannot steer.", stage=index)


def main(argv: list[str]) -> int:
    from rewards.pool import SandboxConfig

    settings = SandboxConfig.from_json(argv[0]) if argv else SandboxConfig()
    proto = os.fdopen(os.dup(1), "w", buffering=1)  # private protocol channel
    os.dup2(2, 1)  # anything else printed goes to stderr, never into the protocol
    sys.dont_write_bytecode = True

    import torch

    torch.set_num_threads(1)
    import torch.func  # noqa: F401
    import torch.fx.experimental.proxy_tensor  # noqa: F401 - loaded before lockdown

    from rewards.isolation import apply_isolation

    boot = time.perf_counter()
    warm = handle({"id": 0, "source": WARMUP_PROGRAM, "num_keypoints": 3, "horizon": 4}, settings)
    if not warm["ok"]:
        proto.write(json.dumps({"ready": False, "error": warm["rejection"]}) + "\n")
        return 3
    report = apply_isolation(settings.isolation)
    proto.write(json.dumps({"ready": True, "pid": os.getpid(), "isolation": report,
                            "warmup_seconds": time.perf_counter() - boot}) + "\n")
    from rewards.isolation import set_cpu_budget

    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            request = json.loads(line)
            set_cpu_budget(float(request.get("cpu_seconds", settings.cpu_seconds)))
        except (ValueError, TypeError, OSError) as exc:
            proto.write(json.dumps({"ok": False, "rejection": {
                "reason": "runtime", "message": f"bad request: {exc}"}}) + "\n")
            continue
        answer = handle(request, settings)
        try:
            text = json.dumps(answer, allow_nan=False)
        except (ValueError, TypeError) as exc:
            text = json.dumps({"id": answer.get("id"), "ok": False, "rejection": {
                "reason": "contract", "message": f"result cannot be encoded: {exc}"}})
        proto.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
