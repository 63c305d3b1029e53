"""Toy multimodal reaching demos in the ``vls demos`` file layout, without the simulator.

Each demo places three cubes and up to two plates at random on a table, picks one cube at
random and moves a point "end effector" toward it at constant speed. The actions are the next
end-effector position padded to 7 "joint targets" (a fixed linear map) plus the gripper command,
so a policy trained on them must pick one mode per episode, as with the real play data. Used by
the tests and for developing the training code before real demos exist; not a robot model.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

MAX_OBJECTS = 6
_MIX = np.array([  # (7, 3) fixed map from an EE position to fake joint targets
    [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.5, 0.5, 0.0],
    [0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [0.3, -0.3, 0.2],
])


def write_synthetic_demos(
    path: str | Path, num_demos: int = 20, seed: int = 0, *, speed: float = 0.05,
    max_steps: int = 40,
) -> Path:
    """Write ``num_demos`` toy demos to ``path`` (HDF5); returns the path.

    Per demo of ``N`` steps: ``obs/qpos (N,7)``, ``obs/gripper (N,1)``, ``obs/ee_pos (N,3)``,
    ``obs/objects (N,6,4)``, ``obs/object_mask (N,6)``, ``actions (N,8)``; ``attrs["target"]``
    names the chosen slot.
    """
    rng = np.random.default_rng(seed)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["env_args"] = '{"task": "synthetic_reach"}'
        total = 0
        for i in range(num_demos):
            n_plates = int(rng.integers(0, 3))
            objects = np.zeros((MAX_OBJECTS, 4), np.float32)
            mask = np.zeros(MAX_OBJECTS, np.float32)
            for s in range(3 + n_plates):
                objects[s, :2] = rng.uniform([0.35, -0.25], [0.65, 0.25])
                objects[s, 2] = 0.02 if s < 3 else 0.005
                objects[s, 3] = 0.0 if s < 3 else 1.0
                mask[s] = 1.0
            order = rng.permutation(MAX_OBJECTS)  # slots in random order, as a scene may list them
            objects, mask = objects[order], mask[order]
            cubes = [s for s in range(MAX_OBJECTS) if mask[s] > 0 and objects[s, 3] == 0.0]
            target = int(rng.choice(cubes))
            goal = objects[target, :3] + np.array([0.0, 0.0, 0.03], np.float32)
            ee = np.array([0.45, 0.0, 0.35]) + rng.normal(0, 0.01, 3)
            ees = [ee.copy()]
            while len(ees) < max_steps and np.linalg.norm(goal - ee) > 1e-3:
                step = goal - ee
                dist = np.linalg.norm(step)
                ee = ee + step * min(1.0, speed / max(dist, 1e-9))
                ees.append(ee.copy())
            ees = np.asarray(ees, np.float32)  # (N+1, 3)
            n = len(ees) - 1 if len(ees) > 1 else 1
            ee_obs = ees[:n]
            next_ee = ees[1: n + 1] if len(ees) > 1 else ees[:1]
            joints = next_ee @ _MIX.T.astype(np.float32)
            grip = np.ones((n, 1), np.float32)
            g = data.create_group(f"demo_{i}")
            g.attrs["target"] = target
            g.attrs["num_samples"] = n
            g.create_dataset("actions", data=np.concatenate([joints, grip], axis=1).astype(np.float32))
            obs = g.create_group("obs")
            obs.create_dataset("qpos", data=(ee_obs @ _MIX.T).astype(np.float32))
            obs.create_dataset("gripper", data=grip)
            obs.create_dataset("ee_pos", data=ee_obs)
            obs.create_dataset("objects", data=np.repeat(objects[None], n, axis=0))
            obs.create_dataset("object_mask", data=np.repeat(mask[None], n, axis=0))
            total += n
        data.attrs["total"] = total
    return path
