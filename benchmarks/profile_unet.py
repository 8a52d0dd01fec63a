"""Where a U-Net call's time goes under ONNX Runtime, and what int8 weights would give.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/profile_unet.py                  # cpu preset
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/profile_unet.py --preset paper --int8

Exports one variant's noise-prediction U-Net (batch 1) as the runner does, then prints
its node count by operator type before and after ONNX Runtime's graph optimisations,
each operator type's share of the kernel time from ONNX Runtime's profiler, and the
CPU time per call. --int8: the same graph with ONNX Runtime's dynamic int8 weight
quantisation, timed alternately with the float32 one, and how far its noise prediction
moves (relative L2 error against the float32 network).
"""

from __future__ import annotations

import argparse
import collections
import io
import json
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import torch


def session(model: bytes | str, optimized: str | None = None, profile: str | None = None):
    import onnxruntime as ort

    o = ort.SessionOptions()
    o.intra_op_num_threads, o.inter_op_num_threads, o.log_severity_level = 1, 1, 3
    if optimized:
        o.optimized_model_filepath = optimized
    if profile:
        o.enable_profiling, o.profile_file_prefix = True, profile
    return ort.InferenceSession(model, o, providers=["CPUExecutionProvider"])


def cpu_ms(s, feed: dict, reps: int) -> float:
    for _ in range(3):
        s.run(None, feed)
    t = time.thread_time()
    for _ in range(reps):
        s.run(None, feed)
    return (time.thread_time() - t) / reps * 1e3


def main() -> None:
    import onnx

    from trantac.policy import DiffusionPolicy
    from trantac.policy.config import VARIANTS, make_config

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="cpu", choices=["cpu", "paper"])
    ap.add_argument("--variant", default="proprio", choices=sorted(VARIANTS))
    ap.add_argument("--reps", type=int, default=0, help="timed calls (default 500 cpu, 20 paper)")
    ap.add_argument("--int8", action="store_true", help="also time dynamic int8 weights")
    args = ap.parse_args()
    reps = args.reps or (500 if args.preset == "cpu" else 20)
    torch.set_num_threads(1)
    torch.manual_seed(0)
    cfg = make_config(args.variant, args.preset)
    pol = DiffusionPolicy(cfg).eval()
    x = torch.randn(1, cfg.action_horizon, cfg.action_dim)
    k, c = torch.tensor([50]), torch.randn(1, pol.global_cond_dim)
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(pol.unet, (x, k, c), buf, dynamo=False, opset_version=17, input_names=["x", "k", "c"])
    tmp = Path(tempfile.mkdtemp())
    s = session(buf.getvalue(), optimized=str(tmp / "opt.onnx"))
    feed = {i.name: {"x": x, "k": k, "c": c}[i.name].numpy() for i in s.get_inputs()}
    ops = [n.op_type for n in onnx.load_from_string(buf.getvalue()).graph.node if n.op_type != "Constant"]
    opt = [n.op_type for n in onnx.load(str(tmp / "opt.onnx")).graph.node]
    print(f"{args.preset} preset, {args.variant} U-Net: {sum(p.numel() for p in pol.unet.parameters()) / 1e6:.2f} M "
          f"parameters, {len(ops)} exported nodes (constants aside), {len(opt)} after optimisation")
    print(f"CPU per call: {cpu_ms(s, feed, reps):.3f} ms")

    prof = session(buf.getvalue(), profile=str(tmp / "prof"))
    for _ in range(reps):
        prof.run(None, feed)
    kernel, count = collections.Counter(), collections.Counter()
    for e in json.loads(Path(prof.end_profiling()).read_text()):
        if e.get("cat") == "Node" and e["name"].endswith("_kernel_time"):
            kernel[e["args"]["op_name"]] += e["dur"]
            count[e["args"]["op_name"]] += 1
    total = sum(kernel.values())
    print("\n| operator | nodes | share of kernel time |\n| --- | ---: | ---: |")
    for op, us in kernel.most_common():
        print(f"| {op} | {count[op] // reps} | {100 * us / total:.1f} % |")

    if args.int8:
        from onnxruntime.quantization import QuantType, quantize_dynamic

        (tmp / "unet.onnx").write_bytes(buf.getvalue())
        quantize_dynamic(str(tmp / "unet.onnx"), str(tmp / "int8.onnx"), weight_type=QuantType.QInt8)
        q = session(str(tmp / "int8.onnx"))
        with torch.no_grad():
            ref = pol.unet(x, k, c).numpy()
        err = float(np.linalg.norm(q.run(None, feed)[0] - ref) / np.linalg.norm(ref))
        times = {"float32": [], "int8": []}
        for _ in range(2):  # alternated, so that a change in the machine's load hits both
            times["float32"].append(cpu_ms(s, feed, reps))
            times["int8"].append(cpu_ms(q, feed, reps))
        print(f"\nint8 weights: {' / '.join(f'{t:.1f}' for t in times['int8'])} ms against float32 "
              f"{' / '.join(f'{t:.1f}' for t in times['float32'])} ms; noise prediction off by {100 * err:.1f} %")


if __name__ == "__main__":
    main()
