"""Chunk table of one LIBERO episode recording: what the traces in README.md were read from.

    python experiments/028-libero/trace.py outputs/RUN/episodes/0000/recording.h5

Per executed chunk: control step, stage, λ, grasp-hold goal, gripper opening after it, the
stage reward, the hand's position, and the true centre of every object slot (the world's own
state, not what perception saw); then the steps at which the agent looked again.
"""

from __future__ import annotations

import sys

import h5py
import numpy as np


def main(path: str) -> None:
    with h5py.File(path, "r") as f:
        objs = f["steps/obs/objects"][:]
        names = [k for k in f["meta/objects"].keys()]
        print("slots (x y z of each object's state; names in the recording's order):", names)
        print(f"{'chunk':>5} {'step':>4} {'stg':>3} {'lam':>7} {'hold':>6} {'grip':>5} {'reward':>8}  ee_after")
        for k in sorted(f["chunks"].keys()):
            c = f["chunks"][k]
            step = int(c["step"][()])
            goal = c["grasp_goal"][()]
            goal = goal.decode() if isinstance(goal, bytes) else str(goal)
            ee = np.round(c["ee_after"][()], 3)
            row = objs[min(step, len(objs) - 1)][:, :3]
            print(f"{int(c['index'][()]):>5} {step:>4} {int(c['stage'][()]):>3} {float(c['lam'][()]):>7.0f} "
                  f"{goal if float(c['grasp_hold'][()]) > 0 else '-':>6} {float(c['gripper_after'][()]):>5.2f} "
                  f"{float(c['reward'][()]):>8.4f}  {ee.tolist()}  objs {np.round(row[:3], 3).tolist()}")
        print("looks at steps:", [int(f["perception"][k]["step"][()]) for k in sorted(f["perception"].keys())])
        for k in sorted(f["stage_events"].keys()):
            e = f["stage_events"][k]
            trig = e["triggers"][()]
            print("event chunk", int(e["chunk"][()]), "stage", int(e["stage"][()]), "->",
                  int(e["next_stage"][()]), trig.decode() if isinstance(trig, bytes) else trig)


if __name__ == "__main__":
    main(sys.argv[1])
