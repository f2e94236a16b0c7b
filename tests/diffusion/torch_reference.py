#!/usr/bin/python3
"""The EDGE denoiser of core/diffusion written again in PyTorch 1.13, from its description
(docs/method.md "Denoiser and diffusion", core/diffusion/denoiser.hpp, core/nn/*.hpp), for
torch_reference_test.cpp: the C++ test writes weights and inputs, this script computes the
output x0_hat and the gradient of every parameter for L = sum(x0_hat * weights), in double.

Usage: /usr/bin/python3 torch_reference.py DIR [DIR ...]   (one case per folder)
  reads  DIR/config.txt    "key value" lines: frames, motion_channels, music_channels, width,
                           layers, heads, feedforward, music_encoder_layers,
                           time_hidden_multiplier, sequences, timesteps (S ints), keep (S 0/1)
         DIR/manifest.txt  ParamLayout::manifest(): "name offset rows cols" per tensor
         DIR/params.f64    the flat parameter buffer (little-endian float64)
         DIR/x_t.f64 (S*F x 151), DIR/music.f64 (S*F x 35), DIR/weights.f64 (S*F x 151)
  writes DIR/x0_hat.f64 (S*F x 151) and DIR/grads.f64 (the gradient in the manifest's layout)

The state_dict of this module is loaded with strict=True from the manifest, so every C++
tensor must exist here under the same name and shape and vice versa. Dropout is off (the
C++ test runs inference passes); the music of the sequences with keep = 0 is replaced by the
learned null embeddings, as in training with classifier-free guidance.

The same module is used by bench/diffusion_torch.py for the timings (--bench there).
"""

import math
import sys

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn


def rope_table(tokens, head_dim, dtype, theta=10000.0):
    """cos and sin (tokens x head_dim/2): angle of pair i at position n is n * theta^(-2i/d)."""
    i = torch.arange(head_dim // 2, dtype=torch.float64)
    freq = theta ** (-2.0 * i / head_dim)
    angle = torch.arange(tokens, dtype=torch.float64)[:, None] * freq[None, :]
    return torch.cos(angle).to(dtype), torch.sin(angle).to(dtype)


def apply_rope(x, cos, sin):
    """x (S, H, N, d): pairs (2i, 2i+1) rotated, rotary_embedding_torch's convention."""
    a = x[..., 0::2]
    b = x[..., 1::2]
    ra = a * cos - b * sin
    rb = b * cos + a * sin
    return torch.stack((ra, rb), dim=-1).flatten(-2)


def attend(q, k, v, heads):
    """q (S, N, W), k and v (S, M, W) -> (S, N, W); RoPE on each head of q and k."""
    s, n, w = q.shape
    m = k.shape[1]
    d = w // heads
    q = q.view(s, n, heads, d).transpose(1, 2)
    k = k.view(s, m, heads, d).transpose(1, 2)
    v = v.view(s, m, heads, d).transpose(1, 2)
    cos_q, sin_q = rope_table(n, d, q.dtype)
    cos_k, sin_k = rope_table(m, d, q.dtype)
    q = apply_rope(q, cos_q, sin_q)
    k = apply_rope(k, cos_k, sin_k)
    probs = torch.softmax(q @ k.transpose(-1, -2) / math.sqrt(d), dim=-1)
    return (probs @ v).transpose(1, 2).reshape(s, n, w)


class SelfAttention(nn.Module):
    """nn.MultiheadAttention's parameters (in_proj_weight rows [q; k; v]) with RoPE applied
    to the projected q and k."""

    def __init__(self, width, heads):
        super().__init__()
        self.heads = heads
        self.in_proj_weight = nn.Parameter(torch.empty(3 * width, width))
        self.in_proj_bias = nn.Parameter(torch.empty(3 * width))
        self.out_proj = nn.Linear(width, width)

    def forward(self, x):
        q, k, v = F.linear(x, self.in_proj_weight, self.in_proj_bias).chunk(3, dim=-1)
        return self.out_proj(attend(q, k, v, self.heads))


class CrossAttention(nn.Module):
    """Queries from x, keys and values from the context (kv_proj rows [k; v])."""

    def __init__(self, width, context_width, heads):
        super().__init__()
        self.heads = heads
        self.q_proj = nn.Linear(width, width)
        self.kv_proj = nn.Linear(context_width, 2 * width)
        self.out_proj = nn.Linear(width, width)

    def forward(self, x, context):
        k, v = self.kv_proj(context).chunk(2, dim=-1)
        return self.out_proj(attend(self.q_proj(x), k, v, self.heads))


class FiLM(nn.Linear):
    """EDGE's DenseFiLM without its Mish (applied once by the caller): [scale, shift] =
    Linear(cond), (scale+1)*x + shift; the Linear's weight and bias are the FiLM's own."""

    def __init__(self, width, cond_width):
        super().__init__(cond_width, 2 * width)

    def forward(self, x, cond):
        scale, shift = F.linear(cond, self.weight, self.bias)[:, None, :].chunk(2, dim=-1)
        return (scale + 1) * x + shift


class EncoderLayer(nn.Module):
    """Pre-norm: h = x + SA(norm1(x)); y = h + linear2(gelu(linear1(norm2(h))))."""

    def __init__(self, width, heads, feedforward):
        super().__init__()
        self.norm1 = nn.LayerNorm(width, eps=1e-5)
        self.self_attn = SelfAttention(width, heads)
        self.norm2 = nn.LayerNorm(width, eps=1e-5)
        self.linear1 = nn.Linear(width, feedforward)
        self.linear2 = nn.Linear(feedforward, width)

    def forward(self, x):
        h = x + self.self_attn(self.norm1(x))
        return h + self.linear2(F.gelu(self.linear1(self.norm2(h))))


class DecoderLayer(nn.Module):
    """EDGE's FiLMTransformerDecoderLayer (norm_first): SA -> FiLM1, CA -> FiLM2, FF -> FiLM3."""

    def __init__(self, width, heads, feedforward):
        super().__init__()
        self.norm1 = nn.LayerNorm(width, eps=1e-5)
        self.self_attn = SelfAttention(width, heads)
        self.film1 = FiLM(width, width)
        self.norm2 = nn.LayerNorm(width, eps=1e-5)
        self.cross_attn = CrossAttention(width, width, heads)
        self.film2 = FiLM(width, width)
        self.norm3 = nn.LayerNorm(width, eps=1e-5)
        self.linear1 = nn.Linear(width, feedforward)
        self.linear2 = nn.Linear(feedforward, width)
        self.film3 = FiLM(width, width)

    def forward(self, x, context, cond):
        x = x + self.film1(self.self_attn(self.norm1(x)), cond)
        x = x + self.film2(self.cross_attn(self.norm2(x), context), cond)
        return x + self.film3(self.linear2(F.gelu(self.linear1(self.norm3(x)))), cond)


class Stack(nn.Module):
    def __init__(self, layers):
        super().__init__()
        self.stack = nn.ModuleList(layers)


def sinusoidal(timesteps, width, dtype):
    """EDGE's SinusoidalPosEmb: [sin(t f_i), cos(t f_i)], f_i = exp(-i log(1e4) / (W/2 - 1))."""
    half = width // 2
    f = torch.exp(-torch.arange(half, dtype=torch.float64) * (math.log(10000.0) / (half - 1)))
    angle = timesteps.to(torch.float64)[:, None] * f[None, :]
    return torch.cat((torch.sin(angle), torch.cos(angle)), dim=-1).to(dtype)


class DanceDecoder(nn.Module):
    def __init__(self, c):
        super().__init__()
        w, ff, heads = c["width"], c["feedforward"], c["heads"]
        th = c["time_hidden_multiplier"] * w
        self.width = w
        self.input_projection = nn.Linear(c["motion_channels"], w)
        self.cond_projection = nn.Linear(c["music_channels"], w)
        self.cond_encoder = nn.ModuleList(
            [EncoderLayer(w, heads, ff) for _ in range(c["music_encoder_layers"])])
        self.null_cond_embed = nn.Parameter(torch.empty(c["frames"], w))
        self.null_cond_hidden = nn.Parameter(torch.empty(1, w))
        self.non_attn_cond_projection = nn.Sequential(
            nn.LayerNorm(w, eps=1e-5), nn.Linear(w, w), nn.SiLU(), nn.Linear(w, w))
        self.time_mlp = nn.Sequential(nn.Identity(), nn.Linear(w, th), nn.Mish())
        self.to_time_cond = nn.Sequential(nn.Linear(th, w))
        self.to_time_tokens = nn.Sequential(nn.Linear(th, 2 * w))
        self.norm_cond = nn.LayerNorm(w, eps=1e-5)
        self.seqTransEncoder = Stack([DecoderLayer(w, heads, ff) for _ in range(c["layers"])])
        self.final_layer = nn.Linear(w, c["motion_channels"])

    def encode_music(self, music, keep):
        """music (S, F, 35), keep (S) bool -> music tokens (S, F, W), music hidden (S, W)."""
        keep3 = keep[:, None, None]
        tokens = self.cond_projection(music)
        for layer in self.cond_encoder:
            tokens = layer(tokens)
        tokens = torch.where(keep3, tokens, self.null_cond_embed[None].expand_as(tokens))
        hidden = self.non_attn_cond_projection(tokens.mean(dim=1))
        hidden = torch.where(keep[:, None], hidden, self.null_cond_hidden.expand_as(hidden))
        return tokens, hidden

    def denoise(self, x_t, timesteps, tokens, hidden):
        """x_t (S, F, 151), timesteps (S) long, the music condition of encode_music."""
        s = x_t.shape[0]
        t_hidden = self.time_mlp(sinusoidal(timesteps, self.width, x_t.dtype))
        film_cond = F.mish(self.to_time_cond(t_hidden) + hidden)
        time_tokens = self.to_time_tokens(t_hidden).view(s, 2, self.width)
        context = self.norm_cond(torch.cat((tokens, time_tokens), dim=1))
        h = self.input_projection(x_t)
        for layer in self.seqTransEncoder.stack:
            h = layer(h, context, film_cond)
        return self.final_layer(h)

    def forward(self, x_t, timesteps, music, keep):
        """x_t (S, F, 151), timesteps (S) long, music (S, F, 35), keep (S) bool."""
        tokens, hidden = self.encode_music(music, keep)
        return self.denoise(x_t, timesteps, tokens, hidden)


CONFIG_KEYS = ("frames", "motion_channels", "music_channels", "width", "layers", "heads",
               "feedforward", "music_encoder_layers", "time_hidden_multiplier", "sequences")


def read_config(path):
    config = {}
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            key, values = parts[0], [int(v) for v in parts[1:]]
            config[key] = values[0] if key in CONFIG_KEYS else values
    return config


def read_manifest(path):
    entries = []
    with open(path) as f:
        for line in f:
            name, offset, rows, cols = line.split()
            entries.append((name, int(offset), int(rows), int(cols)))
    return entries


def load_flat(model, entries, flat):
    """The C++ blob into the module: strict names, shapes checked ((1 x n) is a 1-D bias)."""
    state = {}
    params = dict(model.named_parameters())
    for name, offset, rows, cols in entries:
        if name not in params:
            sys.exit(f"torch_reference: C++ tensor {name} has no PyTorch peer")
        shape = tuple(params[name].shape)
        expected = (rows, cols) if len(shape) == 2 else (cols,) if rows == 1 else None
        if shape != expected:
            sys.exit(f"torch_reference: {name} is {rows}x{cols} in C++, {shape} here")
        state[name] = flat[offset:offset + rows * cols].reshape(shape)
    model.load_state_dict(state, strict=True)


def run_case(folder):
    dtype = torch.float64
    c = read_config(f"{folder}/config.txt")
    entries = read_manifest(f"{folder}/manifest.txt")
    s, frames = c["sequences"], c["frames"]

    def load(name, cols):
        data = torch.from_numpy(np.fromfile(f"{folder}/{name}", dtype="<f8"))
        return data.reshape(s, frames, cols).to(dtype)

    model = DanceDecoder(c).to(dtype)
    flat = torch.from_numpy(np.fromfile(f"{folder}/params.f64", dtype="<f8"))
    load_flat(model, entries, flat.to(dtype))
    x_t = load("x_t.f64", c["motion_channels"])
    music = load("music.f64", c["music_channels"])
    weights = load("weights.f64", c["motion_channels"])
    timesteps = torch.tensor(c["timesteps"], dtype=torch.long)
    keep = torch.tensor(c["keep"], dtype=torch.bool)

    x0_hat = model(x_t, timesteps, music, keep)
    (x0_hat * weights).sum().backward()

    x0_hat.detach().to(torch.float64).numpy().tofile(f"{folder}/x0_hat.f64")
    grads = torch.zeros_like(flat)
    named = dict(model.named_parameters())
    for name, offset, rows, cols in entries:
        grads[offset:offset + rows * cols] = named[name].grad.reshape(-1).to(torch.float64)
    grads.numpy().tofile(f"{folder}/grads.f64")
    print(f"torch_reference: torch {torch.__version__}, {len(entries)} tensors, "
          f"{sum(p.numel() for p in model.parameters())} parameters, {s} sequences x {frames} "
          f"frames, width {c['width']}, {c['heads']} heads, {c['layers']} layers")


def main():
    torch.set_num_threads(1)
    for folder in sys.argv[1:]:
        run_case(folder)


if __name__ == "__main__":
    main()
