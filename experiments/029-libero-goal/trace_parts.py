"""Trace of one libero_goal episode recording around the articulated part it acts on: what the
"Session 4: part keypoints" notes in README.md were read from.

    MUJOCO_GL=egl python experiments/029-libero-goal/trace_parts.py RUN/episodes/0000/recording.h5

Per executed chunk: control step, stage, reward, gripper opening after it, the hand, its
distance to the part's true geom centre (the world's state replayed from the recorded qpos, not
what perception saw), and the part's joint (drawer slide [m], knob hinge [rad]); then the
closest approach, the joint's extreme, the steps at which the agent looked again and the stage
events. The part is the drawer of the instruction's level, else the stove knob.
"""

from __future__ import annotations

import json
import sys

import h5py
import mujoco
import numpy as np

from sim.libero import factory


def _text(x):
    """A recording's JSON string dataset, decoded."""
    return json.loads(x.decode() if isinstance(x, bytes) else str(x))


def main(path: str) -> None:
    with h5py.File(path, "r") as f:
        task, instruction = _text(f["meta/task"][()]), _text(f["meta/instruction"][()])
        qpos = f["steps/qpos"][:]
        chunks = [f["chunks"][k] for k in sorted(f["chunks"].keys())]
        rows = [(int(c["step"][()]), int(c["stage"][()]), float(c["reward"][()]),
                 float(c["gripper_after"][()]), c["ee_after"][()]) for c in chunks]
        looks = [int(f["perception"][k]["step"][()]) for k in sorted(f["perception"].keys())]
        events = [(int(e["chunk"][()]), int(e["stage"][()]), int(e["next_stage"][()]), _text(e["triggers"][()]))
                  for e in (f["stage_events"][k] for k in sorted(f["stage_events"].keys()))]
    world = factory(task, "none", 0)
    m, d = world.model, world.data
    level = next((w for w in ("top", "middle", "bottom") if w in instruction), None)
    part = f"wooden cabinet {level} drawer handle" if level else "stove knob"
    joint = f"wooden_cabinet_1_{level}_level" if level else "flat_stove_1_button"
    geoms = [g for g, n in world.geom_to_object.items() if n == part]
    adr = int(m.jnt_qposadr[m.joint(joint).id])
    print(f"{task} {instruction!r}: part {part!r}, joint {joint}")
    print(f"{'step':>4} {'stg':>3} {'reward':>8} {'grip':>5}  {'ee':<24} {'to part':>7} {'joint':>7}")
    best, extreme = (np.inf, 0), (0.0, 0)
    for step, stage, reward, grip, ee in rows:
        d.qpos[:] = qpos[min(step, len(qpos) - 1)]
        mujoco.mj_forward(m, d)
        centre = np.mean([d.geom_xpos[g] for g in geoms], axis=0)
        dist = float(np.linalg.norm(np.asarray(ee) - centre))
        q = float(d.qpos[adr])
        best = min(best, (dist, step))
        extreme = max(extreme, (abs(q), step))
        print(f"{step:>4} {stage:>3} {reward:>8.4f} {grip:>5.2f}  {str(np.round(ee, 3).tolist()):<24} "
              f"{dist:>7.3f} {q:>7.3f}")
    print(f"closest approach {best[0]:.3f} m at step {best[1]}; |joint| max {extreme[0]:.3f} at step {extreme[1]}")
    print("looks at steps:", looks)
    for chunk, stage, nxt, trig in events:
        print("event chunk", chunk, "stage", stage, "->", nxt, trig)
    world.close()


if __name__ == "__main__":
    main(sys.argv[1])
