"""Today's mock programs before and after specs: byte-identical replies on random tabletop scenes.

Loads rewards/vlm/mock.py as it was at commit e90d9ae (the last commit before specs; read with
`git show`, not imported as a package) and compares its reply with the new mock's (a planned
spec compiled by rewards.vlm.spec) for N random scenes and instructions.

    .venv/bin/python experiments/031-reward-specs/equivalence.py [N]
"""

import random
import subprocess
import sys

from rewards.vlm import RewardRequest, VLMConfig, make_vlm
from rewards.vlm.client import Query

BEFORE = "e90d9ae"
old_src = subprocess.run(["git", "show", f"{BEFORE}:rewards/vlm/mock.py"], capture_output=True, text=True,
                         check=True).stdout.replace('@register_backend("mock")', "")
ns = {"__name__": "mock_before_specs"}
exec(compile(old_src, "mock_before_specs", "exec"), ns)  # the old module's functions, not registered


def old_reply(req: RewardRequest) -> str:
    parsed = ns["parse_instruction"](req.instruction, list(dict.fromkeys(req.labels)))
    source = ns["touch_source"](parsed, req) if parsed.family == "touch" else ns["place_source"](parsed, req)
    return f"The instruction is a {parsed.family} task; the program follows.\n\n```python\n{source}```\n"


def main(n: int) -> int:
    new = make_vlm(VLMConfig(backend="mock"))
    rng = random.Random(0)
    colors = ["red", "green", "blue", "yellow", "purple"]
    same = 0
    for _ in range(n):
        cubes = rng.sample(colors, rng.randint(2, 4))
        plates = rng.sample(["green", "blue", "white"], rng.randint(1, 2))
        kp, labels, centres = [], [], {}
        for c in cubes:
            x, y = rng.uniform(0.3, 0.6), rng.uniform(-0.25, 0.25)
            for _ in range(rng.randint(2, 5)):
                kp.append([x + rng.uniform(-.02, .02), y + rng.uniform(-.02, .02), rng.uniform(0.0, 0.04)])
                labels.append(f"{c} cube")
            if rng.random() < 0.7:
                centres[f"{c} cube"] = [x, y, 0.02]
        for p in plates:
            x, y = rng.uniform(0.3, 0.6), rng.uniform(-0.25, 0.25)
            for _ in range(rng.randint(2, 5)):
                kp.append([x + rng.uniform(-.05, .05), y + rng.uniform(-.05, .05), 0.008])
                labels.append(f"{p} plate")
            if rng.random() < 0.7:
                centres[f"{p} plate"] = [x, y, 0.004]
        c = rng.choice(cubes)
        other = rng.choice([x for x in cubes if x != c])
        p = rng.choice(plates)
        text = rng.choice([f"touch the {c} cube", f"tap the {c} block", f"reach for the {c} cube",
                           f"put the {c} cube on the {p} plate", f"stack the {c} cube on top of the {other} cube",
                           f"pick up the {c} block and put it on the {p} plate", f"move the {c} cube to the {p} plate",
                           f"go to the {c} cube", f"place the {c} block onto the {p} dish"])
        if len(plates) == 1 and rng.random() < 0.3:
            text = text.replace(f"{p} plate", "plate").replace(f"{p} dish", "dish")
        req = RewardRequest(text, kp, labels, None, 16, centres)
        a, b = old_reply(req), new._complete(Query("reward", [], req, "-"))
        same += a == b
        if a != b:
            print(f"DIFFERENT: {text!r}")
    print(f"{same}/{n} replies byte-identical (before: {BEFORE}, after: the working tree)")
    return 0 if same == n else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 300))
