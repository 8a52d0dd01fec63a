"""Inference-only forms of the network: ONNX Runtime sessions, TorchScript traces, and
a bfloat16 copy.

Two costs bound a chunk on a CPU, one per preset:

- The cpu preset's chunk is a few hundred small operations, bound by dispatch. Tracing
  the per-frame encoders, the fusion and the U-Net for one batch size (TorchScript)
  removes Python's share; exporting the same modules to ONNX and running them with ONNX
  Runtime (`OrtModule`), which fuses operations and dispatches each in about a
  microsecond, halves what remains. The numbers stay the same to float32 rounding.
- The paper preset's chunk is bound by its batch-1 convolutions and the reading of its
  ~90 M weights (a 1024-channel kernel-5 convolution over 4 positions reads 21 MB for
  21 M multiply-adds). ONNX Runtime's kernels run it about 3x faster than PyTorch's.
  `precision="bfloat16"` (torch backend) keeps a bfloat16 copy of the U-Net's and the
  camera encoder's weights: half the bytes, and on CPUs with AMX-BF16 (Intel Xeon since
  Sapphire Rapids) oneDNN's bfloat16 matmul and 2-d convolution run at 2-2.5x float32;
  on CPUs without bfloat16 arithmetic it is slower. The U-Net's convolutions along time
  go through unfold + matmul, because PyTorch's bfloat16 Conv1d at batch 1 is slower
  than its float32 one; normalisations and activations stay float32 between them. The
  transformers (IMU, fusion) stay float32: they are small. A bfloat16 chunk differs from
  the float32 one by about 1 % of the noise prediction (tests/policy/test_fast_inference.py
  bounds it), so it is an option, not the default.
"""

from __future__ import annotations

import copy
import io
import warnings

import torch
import torch.nn.functional as F
from torch import nn

PRECISIONS = ("float32", "bfloat16")
BACKENDS = ("auto", "torch", "onnxruntime")


def onnxruntime_available() -> bool:
    try:
        import onnx  # noqa: F401  (the exporter writes its protobuf)
        import onnxruntime  # noqa: F401
    except ImportError:
        return False
    return True


def choose_backend(backend: str, device: torch.device, precision: str) -> str:
    """"auto" -> "onnxruntime" for a float32 policy on the CPU where it is installed, else
    "torch"; an explicit choice is checked."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "auto":
        ok = device.type == "cpu" and precision == "float32" and onnxruntime_available()
        return "onnxruntime" if ok else "torch"
    if backend == "onnxruntime":
        if device.type != "cpu":
            raise ValueError("the onnxruntime backend runs on the CPU; use backend='torch' on a GPU")
        if precision != "float32":
            raise ValueError("the onnxruntime backend runs float32; bfloat16 is a torch-backend copy")
        if not onnxruntime_available():
            raise ImportError("the onnxruntime backend needs the onnx and onnxruntime packages")
    return backend


def compile_module(module: nn.Module, inputs: tuple, backend: str):
    """`module` for these input shapes: a TorchScript trace ("torch") or an ONNX Runtime
    session ("onnxruntime"), or None (with a warning) where it cannot be compiled, in
    which case inference runs eagerly."""
    if backend == "torch":
        return trace(module, inputs)
    try:
        return OrtModule(module, inputs)
    except Exception as exc:  # pragma: no cover - depends on the exporter's coverage
        warnings.warn(f"exporting {type(module).__name__} to ONNX failed ({exc}); it runs as a TorchScript trace",
                      RuntimeWarning)
        return trace(module, inputs)


class _UnfoldConv1d(nn.Module):
    """A Conv1d (no dilation, one group) as pad + unfold + matmul in `dtype`; float32 in and out."""

    def __init__(self, conv: nn.Conv1d, dtype: torch.dtype) -> None:
        super().__init__()
        if conv.dilation[0] != 1 or conv.groups != 1 or conv.padding_mode != "zeros":
            raise ValueError("only plain Conv1d layers are converted")
        self.kernel, self.stride, self.pad = conv.kernel_size[0], conv.stride[0], int(conv.padding[0])
        w = conv.weight.detach().permute(0, 2, 1).reshape(conv.out_channels, -1)  # (out, k * in), k outer
        self.register_buffer("weight", w.to(dtype).contiguous())
        self.register_buffer("bias", None if conv.bias is None else conv.bias.detach().to(dtype))

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, out, L')
        x = F.pad(x, (self.pad, self.pad)).to(self.weight.dtype).transpose(1, 2)  # (B, L, C)
        cols = x.unfold(1, self.kernel, self.stride)  # (B, L', C, k)
        cols = cols.transpose(2, 3).reshape(x.shape[0], cols.shape[1], -1)  # (B, L', k * C)
        return F.linear(cols, self.weight, self.bias).transpose(1, 2).float()


class _CastLinear(nn.Module):
    def __init__(self, lin: nn.Linear, dtype: torch.dtype) -> None:
        super().__init__()
        self.register_buffer("weight", lin.weight.detach().to(dtype))
        self.register_buffer("bias", None if lin.bias is None else lin.bias.detach().to(dtype))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.linear(x.to(self.weight.dtype), self.weight, self.bias).float()


class _CastModule(nn.Module):
    """A whole module in `dtype` and channels-last: float32 (N, C, H, W) in, float32 out."""

    def __init__(self, module: nn.Module, dtype: torch.dtype) -> None:
        super().__init__()
        self.module = copy.deepcopy(module).to(dtype).to(memory_format=torch.channels_last)
        self.dtype = dtype

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.module(x.to(self.dtype).contiguous(memory_format=torch.channels_last)).float()


def lowered_unet(unet: nn.Module, dtype: torch.dtype) -> nn.Module:
    """A copy of the U-Net whose Conv1d and Linear layers compute in `dtype`."""
    out = copy.deepcopy(unet)

    def swap(m: nn.Module) -> None:
        for name, child in m.named_children():
            if isinstance(child, nn.Conv1d):
                setattr(m, name, _UnfoldConv1d(child, dtype))
            elif isinstance(child, nn.Linear):
                setattr(m, name, _CastLinear(child, dtype))
            else:
                swap(child)

    swap(out)
    return out.eval()


def lowered_vision(vision: nn.Module, dtype: torch.dtype) -> nn.Module:
    """The camera encoder computing in `dtype`, channels-last."""
    return _CastModule(vision, dtype).eval()


class FrameEncoder(nn.Module):
    """One frame's observations -> the per-frame features (DiffusionPolicy.frame_features)."""

    def __init__(self, policy: nn.Module, vision: nn.Module | None) -> None:
        super().__init__()
        self.policy, self.vision = policy, vision

    def forward(self, obs: dict[str, torch.Tensor]) -> list[torch.Tensor]:
        return self.policy.frame_features(obs, steps=1, vision=self.vision)


class Conditioner(nn.Module):
    """The To frames' features and the proprioception -> the U-Net's condition."""

    def __init__(self, policy: nn.Module) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs: dict[str, torch.Tensor], *parts: torch.Tensor) -> torch.Tensor:
        return self.policy.condition(list(parts), obs)[0]


class ChunkSampler(nn.Module):
    """A whole chunk in one compiled graph, from the frames' features and the
    proprioception to SI targets: the fusion (DiffusionPolicy.condition), every sampler
    step and the unnormalisation. (state {pose, [gripper]}, noise (n, B, Ta, A),
    *parts) -> (B, Ta, A). Compiled, it takes the sampler's few dozen small operations
    per step, and one call into the backend per step, out of the chunk.

    kind "consistency": a student's multistep consistency sampling over `timesteps`
    (n = len(timesteps) noise draws). kind "ddim": a diffusion policy's deterministic
    DDIM over `timesteps`, step by step as diffusers' DDIMScheduler.step runs it with
    eta = 0 (n = 1: the starting noise; each step goes `stride` timesteps down, below
    0 to the clean end)."""

    def __init__(self, policy: nn.Module, unet: nn.Module, kind: str, timesteps, alphas_cumprod: torch.Tensor,
                 clip: bool, stride: int = 0) -> None:
        super().__init__()
        if kind not in ("consistency", "ddim"):
            raise ValueError(f"kind must be 'consistency' or 'ddim', got {kind!r}")
        self.policy, self.unet, self.kind = policy, unet, kind
        self.timesteps, self.clip, self.stride = [int(t) for t in timesteps], clip, stride
        self.register_buffer("alphas_cumprod", alphas_cumprod.clone().float(), persistent=False)

    def forward(self, state: dict[str, torch.Tensor], noise: torch.Tensor, *parts: torch.Tensor) -> torch.Tensor:
        from trantac.policy.config import ACTION_KEY, POSE_KEY
        from trantac.policy.consistency import consistency_sample, ddim_step

        cond = self.policy.condition(list(parts), state)[0]
        if self.kind == "consistency":
            x = consistency_sample(self.unet, cond, tuple(noise.shape[1:]), self.timesteps, self.alphas_cumprod,
                                   self.clip, noise=noise)
        else:
            x = noise[0]
            for t in self.timesteps:
                tt = torch.full((x.shape[0],), t, dtype=torch.long, device=x.device)
                x = ddim_step(x, self.unet(x, tt, cond), tt, tt - self.stride, self.alphas_cumprod, self.clip,
                              rederive_eps=False)
        return self.policy.from_model_actions(self.policy.normalizer.unnormalize(ACTION_KEY, x), state[POSE_KEY])


def trace(module: nn.Module, inputs: tuple) -> torch.jit.ScriptModule | None:
    """A TorchScript trace of `module` for these input shapes, or None (with a warning)
    where this torch build cannot trace it: inference then runs eagerly."""
    with torch.no_grad(), warnings.catch_warnings():
        # GroupNorm's batch-size check warns under tracing; the batch size is fixed here.
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        # torch.jit is deprecated in favour of torch.compile, whose CPU compile takes far
        # longer than an episode; should tracing ever go away, inference stays eager.
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            return torch.jit.trace(module, inputs, check_trace=False, strict=False)
        except Exception as exc:  # pragma: no cover - depends on the torch build
            warnings.warn(f"tracing {type(module).__name__} failed ({exc}); inference runs eagerly", RuntimeWarning)
            return None


class OrtModule:
    """A module exported to ONNX and run by ONNX Runtime on the CPU, called like the
    traced module it stands for: the same tensor and dict-of-tensor arguments, torch
    tensors out (one, or a list where the module returns a list). ONNX Runtime fuses the
    graph's small operations and dispatches each in about a microsecond, where a
    TorchScript trace still pays PyTorch's per-operator overhead: on a CPU a cpu-preset
    chunk is bound by that overhead, and a paper-preset one gains from ONNX Runtime's
    convolution kernels at batch 1."""

    def __init__(self, module: nn.Module, inputs: tuple, threads: int | None = None) -> None:
        import onnxruntime as ort

        self._layout = [tuple(a) if isinstance(a, dict) else None for a in inputs]
        flat = self._flatten(inputs)
        names = [f"input{i}" for i in range(len(flat))]
        with torch.no_grad():
            self._single = isinstance(module(*inputs), torch.Tensor)
        # the exporter sets the model to eval and afterwards back to its top module's mode,
        # recursively: a wrapper made here is "training", which would leave the policy so
        modes = [(m, m.training) for m in module.modules()]
        buf = io.BytesIO()
        # Under no_grad, as when a sampler is compiled on first use, a transformer layer in
        # eval mode takes PyTorch's fused fast path, an operator ONNX has no export for.
        fastpath = torch.backends.mha.get_fastpath_enabled()
        torch.backends.mha.set_fastpath_enabled(False)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the TorchScript-based exporter's deprecation and tracer notes
                torch.onnx.export(_FlatArgs(module, self._layout), tuple(flat), buf, dynamo=False,
                                  input_names=names, opset_version=17, do_constant_folding=True)
        finally:
            torch.backends.mha.set_fastpath_enabled(fastpath)
            for m, mode in modes:
                m.training = mode
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads or torch.get_num_threads()
        options.inter_op_num_threads = 1
        options.log_severity_level = 3
        self.session = ort.InferenceSession(buf.getvalue(), options, providers=["CPUExecutionProvider"])
        # an input the graph does not read (a frame's unused key) is not among the
        # InferenceSession's inputs, so it is not fed
        used = {i.name for i in self.session.get_inputs()}
        self._feed = [(i, name) for i, name in enumerate(names) if name in used]

    def _flatten(self, args: tuple) -> list[torch.Tensor]:
        flat: list[torch.Tensor] = []
        for a, keys in zip(args, self._layout):
            flat.extend([a[k] for k in keys] if keys is not None else [a])
        return flat

    def __call__(self, *args):
        flat = self._flatten(args)
        feed = {name: flat[i].detach().contiguous().numpy() for i, name in self._feed}
        out = [torch.from_numpy(o) for o in self.session.run(None, feed)]
        return out[0] if self._single else out


class _FlatArgs(nn.Module):
    """`module` called with its dict arguments flattened to tensors, for the exporter."""

    def __init__(self, module: nn.Module, layout: list) -> None:
        super().__init__()
        self.module, self.layout = module, layout

    def forward(self, *flat: torch.Tensor):
        args, i = [], 0
        for keys in self.layout:
            if keys is None:
                args.append(flat[i])
                i += 1
            else:
                args.append(dict(zip(keys, flat[i:i + len(keys)])))
                i += len(keys)
        return self.module(*args)
