"""Distil the tiny teacher at argv[1] into argv[2], checkpointing every step; test_distill.py
kills it mid-run and runs it again."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from _policy_tiny import tiny_data, tiny_train  # noqa: E402
from trantac.training import Trainer  # noqa: E402
from trantac.training.distill import DistillObjective  # noqa: E402

STEPS = 16


def distill_trainer(teacher: str, out: str, steps: int = STEPS, checkpoint_every: int = 1,
                    head: str = "unet") -> Trainer:
    objective = DistillObjective(teacher, head=head)
    return Trainer(objective.config, tiny_train(steps=steps, checkpoint_every=checkpoint_every, ema_max_decay=0.95),
                   tiny_data(32), out, objective=objective)


if __name__ == "__main__":
    distill_trainer(sys.argv[1], sys.argv[2]).train()
