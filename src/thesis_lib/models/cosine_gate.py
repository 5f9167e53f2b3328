"""The causal CGLSTM's cosine-gated output, fused (thesis Eq. 6.5–6.8, ``variant="cell"``).

After the LSTM has produced ``h_1..h_T``, every step is gated independently:

    g_co = cos(IM_t, h_t),  g_ic = cos(IM_t, h_{t-1}),  h̃_t = (IM_t · g_ic + h_t) · g_co,
    y_t = (W_1 h̃_t + W_2 h_t + b) · g_co          (W_o = [W_1 W_2] acting on [h̃ ; h])

Written as plain PyTorch this is ~40 passes over ``[B, T, H]`` memory forward and backward,
which made the cell twice as slow as ``nn.LSTM``. Two implementations with the same values
and gradients (tested against autograd on the formula):

- :class:`FusedCosineGate` — CPU: the per-row work in C++ kernels (``csrc/cosine_gate.cpp``,
  compiled once with ``torch.utils.cpp_extension`` on first use, or by ``make venv``
  through ``python -m thesis_lib.models build``), the
  matmuls in BLAS, rows in ``nn.LSTM``'s own time-major order so nothing is transposed.
- :class:`CosineGatedOutput` — anywhere (GPU, or a machine with no C++ compiler): the same
  maths in a few fused PyTorch ops with a hand-written backward.

:func:`cosine_gated_output` picks one. ``THESIS_NO_EXTENSION=1`` forces the PyTorch one.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import shutil
import sys
import warnings
from pathlib import Path
from types import ModuleType

import torch
from torch import Tensor, nn
from torch.autograd.function import once_differentiable

SOURCE = Path(__file__).with_name("csrc") / "cosine_gate.cpp"
NO_EXTENSION_ENV = "THESIS_NO_EXTENSION"
EXTENSIONS_DIR_ENV = "THESIS_EXTENSIONS_DIR"


def _build_flags() -> tuple[str, list[str]]:
    cap = torch.backends.cpu.get_cpu_capability()  # "AVX2", "AVX512", "DEFAULT", ...
    flags = ["-O3", "-fopenmp-simd"]
    if cap in ("AVX2", "AVX512"):
        flags += ["-mavx2", "-mfma"]  # what every AVX2 machine has; no -march=native
    return cap, flags


def extension_dir() -> Path:
    """Where the compiled kernel lives: one folder per Python, torch, CPU capability and
    kernel source (its digest), so checkouts at different paths share one build and never
    rebuild each other's."""
    cap, _ = _build_flags()
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:12]
    tag = (f"py{sys.version_info.major}{sys.version_info.minor}-torch{torch.__version__}"
           f"-{cap}-{digest}")
    root = os.environ.get(EXTENSIONS_DIR_ENV) or Path.home() / ".cache" / "thesis_lib"
    return Path(root) / tag.replace("+", "_")


@contextlib.contextmanager
def _building(build_dir: Path):
    """Hold ``build_dir``'s own lock (released by the kernel if this process dies) while
    torch builds or checks the kernel. Torch's ``lock`` file is left behind by a process
    killed mid-build, and then every later load waits for it forever; under our lock no
    one else is building, so such a file is stale and is removed. Where there are no POSIX
    locks (Windows) this raises, and the caller falls back to the PyTorch implementation."""
    import fcntl  # here, not at the top: the model must import where fcntl does not

    with open(build_dir / "build.flock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        (build_dir / "lock").unlink(missing_ok=True)
        yield


@functools.cache
def fused_kernels() -> ModuleType | None:
    """The compiled kernels, building them on first use (~40 s, once per machine); ``None``
    (with one warning) where they cannot be built, so callers fall back to PyTorch ops."""
    if os.environ.get(NO_EXTENSION_ENV, "") not in ("", "0"):
        return None
    from torch.utils import cpp_extension

    build_dir = extension_dir()
    try:
        build_dir.mkdir(parents=True, exist_ok=True)
        if not (build_dir / "thesis_cglstm_gate.so").exists():
            print(f"thesis_lib: compiling the fused CGLSTM kernel into {build_dir} "
                  "(once, about 40 s)", file=sys.stderr, flush=True)
        _, flags = _build_flags()
        with _building(build_dir):
            source = build_dir / SOURCE.name  # the same path from every checkout
            if not source.exists() or source.read_bytes() != SOURCE.read_bytes():
                shutil.copyfile(SOURCE, source)
            return cpp_extension.load("thesis_cglstm_gate", [str(source)],
                                      extra_cflags=flags, build_directory=str(build_dir),
                                      verbose=False)
    except Exception as err:  # no compiler, no ninja, read-only home, ...
        warnings.warn(f"The fused CGLSTM kernel could not be built ({type(err).__name__}: "
                      f"{str(err).strip()[:300]}); using the PyTorch implementation, which "
                      "gives the same numbers about 1.3x slower. Fix: install a C++ compiler "
                      f"and ninja, or set {NO_EXTENSION_ENV}=1 to silence this.",
                      RuntimeWarning, stacklevel=2)
        return None


def fused_forward(im: Tensor, h: Tensor, h0: Tensor, w1: Tensor, w2: Tensor, b: Tensor,
                  eps: float) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """:class:`FusedCosineGate`'s forward: ``y`` ``[T, B, H]`` and what its backward
    keeps (``ht``, ``stats``, ``z``). Called directly where no gradient is needed."""
    ext = fused_kernels()
    T, B, H = h.shape
    ht, stats = ext.gate_forward(im, h, h0, eps)
    z = torch.addmm(b, ht, w1.t()).addmm_(h.view(T * B, H), w2.t())
    return ext.gate_scale(z, stats).view(T, B, H), ht, stats, z


class FusedCosineGate(torch.autograd.Function):
    """CPU kernels. Time-major inputs: ``im``, ``h`` ``[T, B, H]`` contiguous, ``h0``
    ``[B, H]``; returns ``y`` ``[T, B, H]``."""

    @staticmethod
    def forward(ctx, im: Tensor, h: Tensor, h0: Tensor, w1: Tensor, w2: Tensor, b: Tensor,
                eps: float) -> Tensor:
        y, ht, stats, z = fused_forward(im, h, h0, w1, w2, b, eps)
        ctx.save_for_backward(im, h, h0, ht, stats, z, w1, w2)
        ctx.eps = eps
        return y

    @staticmethod
    @once_differentiable
    def backward(ctx, gy: Tensor):
        ext = fused_kernels()
        im, h, h0, ht, stats, z, w1, w2 = ctx.saved_tensors
        T, B, H = h.shape
        gz, s_co = ext.gate_scale_backward(gy, z, stats)
        h2 = h.view(T * B, H)
        gw1, gw2, gb = gz.t() @ ht, gz.t() @ h2, gz.sum(0)
        gim, gh, gh0 = ext.gate_backward(gz @ w1, s_co, im, h, h0, stats, ctx.eps)
        gh.view(T * B, H).addmm_(gz, w2)
        return gim, gh, gh0, gw1, gw2, gb, None


class CosineGatedOutput(torch.autograd.Function):
    """PyTorch ops, any device. Batch-major inputs: ``im``, ``h`` ``[B, T, H]``, ``h0``
    ``[B, 1, H]``; returns ``y`` ``[B, T, H]``."""

    @staticmethod
    def forward(ctx, im: Tensor, h: Tensor, h0: Tensor, w1: Tensor, w2: Tensor, b: Tensor,
                eps: float) -> Tensor:
        hp = torch.cat([h0, h[:, :-1]], dim=1)
        a = torch.linalg.vector_norm(im, dim=-1, keepdim=True)
        nb = torch.linalg.vector_norm(h, dim=-1, keepdim=True)
        c = torch.cat([torch.linalg.vector_norm(h0, dim=-1, keepdim=True), nb[:, :-1]], dim=1)
        d_co = torch.linalg.vecdot(im, h, dim=-1).unsqueeze(-1)
        d_ic = torch.linalg.vecdot(im, hp, dim=-1).unsqueeze(-1)
        den_co, den_ic = a * nb, a * c
        m_co, m_ic = den_co > eps, den_ic > eps
        g_co = d_co / den_co.clamp_min(eps)
        g_ic = d_ic / den_ic.clamp_min(eps)
        u = torch.addcmul(h, im, g_ic)
        ht = u * g_co
        shape = h.shape
        z = torch.addmm(b, ht.reshape(-1, shape[-1]), w1.t())
        z = z.addmm_(h.reshape(-1, shape[-1]), w2.t()).view(shape)
        ctx.save_for_backward(im, h, hp, a, nb, c, den_co, den_ic, m_co, m_ic, g_co, g_ic,
                              u, ht, z, w1, w2)
        ctx.eps = eps
        return z * g_co

    @staticmethod
    def backward(ctx, gy: Tensor):
        (im, h, hp, a, nb, c, den_co, den_ic, m_co, m_ic, g_co, g_ic, u, ht, z, w1,
         w2) = ctx.saved_tensors
        eps, H = ctx.eps, h.shape[-1]
        gz = gy * g_co
        s_co = torch.linalg.vecdot(gy, z, dim=-1).unsqueeze(-1)
        gz2 = gz.reshape(-1, H)
        gw1 = gz2.t() @ ht.reshape(-1, H)
        gw2 = gz2.t() @ h.reshape(-1, H)
        gb = gz2.sum(0)
        ght = (gz2 @ w1).view_as(h)
        gh = (gz2 @ w2).view_as(h)
        s_co = s_co + torch.linalg.vecdot(ght, u, dim=-1).unsqueeze(-1)
        gu = ght * g_co
        gh += gu
        s_ic = torch.linalg.vecdot(gu, im, dim=-1).unsqueeze(-1)
        # Where a vector is (near) zero its gate is held at ~0 and passes no gradient.
        k_co = torch.where(m_co, s_co / den_co.clamp_min(eps), 0.0)
        k_ic = torch.where(m_ic, s_ic / den_ic.clamp_min(eps), 0.0)
        r_co = torch.where(m_co, s_co * g_co, 0.0)
        r_ic = torch.where(m_ic, s_ic * g_ic, 0.0)
        a2 = (a * a).clamp_min(1e-30)
        gim = gu * g_ic
        gim.addcmul_(h, k_co).addcmul_(hp, k_ic).addcmul_(im, -(r_co + r_ic) / a2)
        gh.addcmul_(im, k_co).addcmul_(h, -r_co / (nb * nb).clamp_min(1e-30))
        ghp = torch.addcmul(im * k_ic, hp, -r_ic / (c * c).clamp_min(1e-30))
        gh[:, :-1] += ghp[:, 1:]
        return gim, gh, ghp[:, :1], gw1, gw2, gb, None


def cosine_gated_output(x: Tensor, h: Tensor, h0: Tensor, input_map: nn.Linear,
                        out: nn.Linear, eps: float, fused: bool | None = None) -> Tensor:
    """``y`` ``[B, T, H]`` from the input ``x`` ``[B, T, I]``, the LSTM's outputs ``h``
    ``[B, T, H]`` and its initial state ``h0`` ``[B, H]``. ``fused=None`` uses the C++
    kernels on CPU where they could be built; ``False`` forces the PyTorch ops."""
    n = h.shape[-1]
    w1, w2 = out.weight[:, :n], out.weight[:, n:]
    if fused is None:
        fused = h.device.type == "cpu" and fused_kernels() is not None
    if fused:
        # nn.LSTM(batch_first=True) returns a view of time-major memory: work in that order.
        im = input_map(x.transpose(0, 1)).contiguous()
        args = (im, h.transpose(0, 1).contiguous(), h0.contiguous(), w1.contiguous(),
                w2.contiguous(), out.bias, eps)
        if torch.is_grad_enabled():
            return FusedCosineGate.apply(*args).transpose(0, 1)
        return fused_forward(*args)[0].transpose(0, 1)  # no autograd wrapper to pay for
    return CosineGatedOutput.apply(input_map(x), h, h0.unsqueeze(1), w1, w2, out.bias, eps)
