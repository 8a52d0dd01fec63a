"""Distil the tiny teacher at argv[1] into argv[2] for a few steps, with the head argv[3]
(unet by default); run as one process or under `torchrun --nproc_per_node 2` (DDP). Used by
test_distill.py."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from distill_kill_worker import distill_trainer  # noqa: E402

if __name__ == "__main__":
    head = sys.argv[3] if len(sys.argv) > 3 else "unet"
    distill_trainer(sys.argv[1], sys.argv[2], steps=4, checkpoint_every=4, head=head).train()
