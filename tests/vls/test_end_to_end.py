"""The main claim as a test: the bundled frozen checkpoints, steered by the mock VLM's reward
programs, succeed on named targets. Slow (minutes): ``make test-slow``."""

import pytest

from vls.run_config import build_run_config
from vls.runner import run_episodes

SEEDS = 3


@pytest.mark.slow
@pytest.mark.parametrize("task, instruction", [
    ("touch_cube", "touch the red cube"),
    ("place_cube", "put the red cube on the green plate"),
])
def test_bundled_policies_steered_by_the_mock_vlm_succeed(task, instruction, tmp_path):
    cfg = build_run_config(None, [f"task={task}", f"instruction={instruction}", "method=vls",
                                  "policy=diffusion", f"episodes={SEEDS}", "seed=1000",
                                  "video.enabled=false", "record=false"])
    summary = run_episodes(cfg, tmp_path, progress=False)
    rows = [(e["seed"], e["success"], e["outcome"], e["notes"]) for e in summary["episodes"]]
    assert all(e["steered"] for e in summary["episodes"]), rows
    assert sum(e["success"] for e in summary["episodes"]) >= 2, rows
