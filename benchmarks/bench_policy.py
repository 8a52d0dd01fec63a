"""Policy benchmark: parameters, training samples/s and inference latency per chunk.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_policy.py            # both presets
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_policy.py --presets cpu --imu-patches 1,2,4,8

For each preset and variant: parameter count; training samples per second (forward,
backward, AdamW step on a synthetic batch of the contract shapes); and the latency of one
action chunk (batch 1, the last two observations) with
DDPM-100, DDIM-16 and DDIM-8, and a consistency student's (trantac.training.distill) 1, 2
and 4 steps, all through the runner's default compiled path (ONNX Runtime on the CPU);
"MLP student" is a student with the small head in place of the U-Net
(trantac.policy.mlp_head), the teacher's encoders otherwise.
Then the student's 1 step more ways: "new frame" encodes only the newest of the two
frames, as PolicyRunner does when the policy is asked every frame (24 Hz: the older
frame's features are kept from the call before); "TorchScript", the same network traced
instead, the baseline of the ratio; "bf16" with the bfloat16 inference copy
(trantac.policy.fast; a TorchScript trace, for CPUs with AMX-BF16). The student is the same network
with the teacher's weights, not distilled: the benchmark times the network, whose cost
per step does not depend on how well it was trained. Latencies are medians. A fixed
reference workload (a 256x256 float32 matmul) is timed in the same run so that figures
taken on a shared machine can be compared as ratios.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import TYPE_CHECKING

import torch

from trantac.policy.config import VARIANTS, make_config

if TYPE_CHECKING:  # the model (and diffusers) load in bench(), so that --help stays quick
    from trantac.policy import DiffusionPolicy

# (column key, header, sampler, steps, precision, backend, only the newest frame encoded,
# the student's head: "unet" or "mlp", trantac.policy.mlp_head)
COLUMNS = (("ddpm100", "DDPM-100", "ddpm", 100, "float32", "auto", False, "unet"),
           ("ddim16", "DDIM-16", "ddim", 16, "float32", "auto", False, "unet"),
           ("ddim8", "DDIM-8", "ddim", 8, "float32", "auto", False, "unet"),
           *((f"consistency{k}", f"student {k}", "consistency", k, "float32", "auto", False, "unet")
             for k in (1, 2, 4)),
           ("consistency1_new_frame", "student 1, new frame", "consistency", 1, "float32", "auto", True, "unet"),
           ("consistency1_torch", "student 1, TorchScript", "consistency", 1, "float32", "torch", False, "unet"),
           ("consistency1_torch_new_frame", "student 1, TorchScript, new frame", "consistency", 1, "float32",
            "torch", True, "unet"),
           ("consistency1_bf16", "student 1, bf16", "consistency", 1, "bfloat16", "torch", False, "unet"),
           ("consistency1_bf16_new_frame", "student 1, bf16, new frame", "consistency", 1, "bfloat16", "torch", True,
            "unet"),
           *((f"mlp{k}", f"MLP student {k}", "consistency", k, "float32", "auto", False, "mlp") for k in (1, 2)),
           ("mlp2_new_frame", "MLP student 2, new frame", "consistency", 2, "float32", "auto", True, "mlp"))


def reference_ms(n: int = 200) -> float:
    a = torch.randn(256, 256)
    for _ in range(10):
        a @ a
    t = time.perf_counter()
    for _ in range(n):
        a @ a
    return (time.perf_counter() - t) / n * 1e3


def batch_for(cfg, b: int) -> dict[str, torch.Tensor]:
    to = cfg.obs_horizon
    return {
        "observation.imu.left": torch.randn(b, to, cfg.imu_window, 6) * 0.1 + torch.tensor([0, 0, 9.81, 0, 0, 0]),
        "observation.imu.right": torch.randn(b, to, cfg.imu_window, 6) * 0.1 + torch.tensor([0, 0, 9.81, 0, 0, 0]),
        "observation.image.wrist": torch.rand(b, to, *cfg.image_shape),
        "observation.state.ee_pose": torch.randn(b, to, 9) * 0.01,
        "observation.state.wrench": torch.randn(b, to, 6),
        "action": torch.randn(b, cfg.action_horizon, cfg.action_dim) * 0.01,
    }


def train_rate(pol: DiffusionPolicy, batch_size: int, steps: int) -> float:
    pol.train()
    opt = torch.optim.AdamW(pol.parameters(), lr=1e-4)
    batch = batch_for(pol.config, batch_size)
    times = []
    for i in range(steps + 1):
        t = time.perf_counter()
        loss = pol.compute_loss(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if i:  # the first step pays one-off allocation costs
            times.append(time.perf_counter() - t)
    return batch_size / statistics.median(times)


def latency_ms(pol: DiffusionPolicy, sampler: str, steps: int, reps: int,
               new_frame_only: bool = False) -> tuple[float, float]:
    """-> (median wall ms, median CPU ms) per chunk. On a shared machine the process is
    descheduled part of the time; the CPU time (one thread) is what the chunk costs on
    a core of its own. new_frame_only: the older frame's features are given, as the
    runner keeps them when asked every frame; the newest frame is encoded in the chunk."""
    pol.eval()
    obs = {k: v for k, v in batch_for(pol.config, 1).items() if k != "action"}
    g = torch.Generator().manual_seed(0)
    with torch.inference_mode():
        older = pol.fast_frame_features({k: v[:, :1] for k, v in obs.items()}) if pol.frame_shapes() else []

    def chunk():
        features = None
        if new_frame_only and older:
            newest = pol.fast_frame_features({k: v[:, 1:] for k, v in obs.items()})
            features = [torch.cat([a, b], dim=1) for a, b in zip(older, newest)]
        pol.generate_actions(obs, sampler=sampler, num_inference_steps=steps, generator=g, features=features)

    wall, cpu = [], []
    with torch.inference_mode():
        chunk()
        for _ in range(reps):
            t, c = time.perf_counter(), time.thread_time()
            chunk()
            wall.append(time.perf_counter() - t)
            cpu.append(time.thread_time() - c)
    return statistics.median(wall) * 1e3, statistics.median(cpu) * 1e3


def bench(preset: str, variant: str, args, **overrides) -> dict:
    from trantac.policy import DiffusionPolicy, count_parameters
    from trantac.training.distill import student_config, student_state
    from trantac.training.synthetic_windows import SyntheticWindowDataset

    torch.manual_seed(0)
    cfg = make_config(variant, preset, **overrides)
    pol = DiffusionPolicy(cfg)
    pol.normalizer.fit(SyntheticWindowDataset(4, image_shape=cfg.image_shape).stats())
    row = {"preset": preset, "variant": variant, **overrides, "parameters": count_parameters(pol)}
    small = preset == "paper"
    row["train_batch"] = 8 if small else 64
    row["train_samples_s"] = round(train_rate(pol, row["train_batch"], 2 if small else args.train_steps), 1)
    student = DiffusionPolicy(student_config(cfg), load_pretrained=False)
    student.load_state_dict(student_state(pol.state_dict(), student))
    mlp = DiffusionPolicy(student_config(cfg, head="mlp"), load_pretrained=False)  # the teacher's encoders, a fresh head
    mlp.load_state_dict(student_state(pol.state_dict(), mlp))
    row["mlp_head_parameters"] = count_parameters(mlp.unet)
    row["unet_parameters"] = count_parameters(pol.unet)
    compiled = {}
    for key, _, sampler, steps, precision, backend, new_frame, head in COLUMNS:
        net = (mlp if head == "mlp" else student) if sampler == "consistency" else pol
        if compiled.get(id(net)) != (precision, backend):
            net.enable_fast_inference(1, precision, backend)
            compiled[id(net)] = (precision, backend)
        reps = 1 if (small and steps == 100) else (3 if small and steps > 4 else args.reps)
        wall, cpu = latency_ms(net, sampler, steps, reps, new_frame)
        row[f"{key}_ms"] = round(wall, 2)
        row[f"{key}_cpu_ms"] = round(cpu, 2)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--presets", default="cpu,paper")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--imu-patches", default="", help="also compare IMU patch sizes (tactile, cpu)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--train-steps", type=int, default=4)
    ap.add_argument("--json", help="write the rows here too")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    ref0 = reference_ms()
    rows = []
    for preset in args.presets.split(","):
        for variant in args.variants.split(","):
            rows.append(bench(preset, variant, args))
            print(json.dumps(rows[-1]), flush=True)
    for p in filter(None, args.imu_patches.split(",")):
        rows.append(bench("cpu", "tactile", args, imu_patch=int(p)))
        print(json.dumps(rows[-1]), flush=True)
    ref1 = reference_ms()
    print(f"\nthreads {args.threads}; reference 256x256 matmul {ref0:.3f} ms before, {ref1:.3f} ms after")
    print("\nlatency: median wall ms / median CPU ms per chunk (batch 1, To = 2)")
    print("\nparameters of the U-Net / of the MLP head: " +
          ", ".join(f"{r['preset']} {r['variant']} {r['unet_parameters'] / 1e6:.2f} M / "
                    f"{r['mlp_head_parameters'] / 1e6:.2f} M" for r in rows))
    print("\n| preset | variant | patch | params | train samples/s (batch) | " +
          " | ".join(c[1] for c in COLUMNS) + " |")
    print("| --- | --- | --- | ---: | ---: | " + " | ".join("---:" for _ in COLUMNS) + " |")
    for r in rows:
        patch = r.get("imu_patch", make_config(r["variant"], r["preset"]).imu_patch)
        print(f"| {r['preset']} | {r['variant']} | {patch} | {r['parameters'] / 1e6:.2f} M | "
              f"{r['train_samples_s']:.0f} ({r['train_batch']}) | " +
              " | ".join(f"{r[f'{c[0]}_ms']:.1f} / {r[f'{c[0]}_cpu_ms']:.1f}" for c in COLUMNS) + " |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"reference_ms": [ref0, ref1], "threads": args.threads, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
