#!/usr/bin/python3
"""Independent reference for the CPU Qwen3 forward (tests/test_qwen3_numpy.cpp).

Writes two tiny random Qwen3 checkpoints in the Hugging Face layout (config.json +
safetensors, written by hand: 8-byte little-endian header length, JSON header, raw data)
and, for fixed prompts, the logits of every position and 8 greedy tokens, computed here in
float64 numpy straight from the Qwen3 equations (no KV cache: each step reruns the whole
sequence), from the exact values stored in the files (f16 / bf16 rounded).

  tests/fixtures/qwen3-numpy-tied-f16/      tied embeddings, F16, one model.safetensors
  tests/fixtures/qwen3-numpy-untied-bf16/   lm_head, BF16, two shards + index, head_dim 24

Run with Debian's python3 (has numpy): /usr/bin/python3 tests/qwen3_ref/make_numpy_reference.py
"""
import json
import os
import struct
import sys

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures")


def to_bf16_bits(a):
    u = np.ascontiguousarray(a, dtype=np.float32).view(np.uint32).astype(np.uint64)
    u = (u + 0x7FFF + ((u >> 16) & 1)) >> 16
    return u.astype(np.uint16)


def bf16_bits_to_f64(b):
    return (b.astype(np.uint32) << 16).view(np.float32).astype(np.float64)


def quantize(a, dtype):
    """(bytes to store, the float64 values those bytes mean)."""
    if dtype == "F16":
        h = a.astype(np.float16)
        return h.tobytes(), h.astype(np.float64)
    if dtype == "BF16":
        b = to_bf16_bits(a)
        return b.tobytes(), bf16_bits_to_f64(b)
    f = a.astype(np.float32)
    return f.tobytes(), f.astype(np.float64)


def write_safetensors(path, tensors):
    """tensors: list of (name, dtype, shape, raw bytes)."""
    header, off, blobs = {}, 0, []
    for name, dtype, shape, raw in tensors:
        header[name] = {"dtype": dtype, "shape": list(shape), "data_offsets": [off, off + len(raw)]}
        off += len(raw)
        blobs.append(raw)
    header["__metadata__"] = {"format": "pt"}
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * ((8 - len(h) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        for b in blobs:
            f.write(b)


def make_weights(rng, c):
    H, I, V, D = c["hidden_size"], c["intermediate_size"], c["vocab_size"], c["head_dim"]
    NH, NKV = c["num_attention_heads"], c["num_key_value_heads"]
    w = {"model.embed_tokens.weight": rng.normal(0, 0.25, (V, H)),  # small: else a tied model echoes its input
         "model.norm.weight": 1 + rng.normal(0, 0.1, (H,))}
    if not c["tie_word_embeddings"]:
        w["lm_head.weight"] = rng.normal(0, H ** -0.5, (V, H))
    for l in range(c["num_hidden_layers"]):
        p = f"model.layers.{l}."
        w[p + "input_layernorm.weight"] = 1 + rng.normal(0, 0.1, (H,))
        w[p + "post_attention_layernorm.weight"] = 1 + rng.normal(0, 0.1, (H,))
        w[p + "self_attn.q_proj.weight"] = rng.normal(0, H ** -0.5, (NH * D, H))
        w[p + "self_attn.k_proj.weight"] = rng.normal(0, H ** -0.5, (NKV * D, H))
        w[p + "self_attn.v_proj.weight"] = rng.normal(0, H ** -0.5, (NKV * D, H))
        w[p + "self_attn.o_proj.weight"] = rng.normal(0, (NH * D) ** -0.5, (H, NH * D))
        w[p + "self_attn.q_norm.weight"] = 1 + rng.normal(0, 0.1, (D,))
        w[p + "self_attn.k_norm.weight"] = 1 + rng.normal(0, 0.1, (D,))
        w[p + "mlp.gate_proj.weight"] = rng.normal(0, H ** -0.5, (I, H))
        w[p + "mlp.up_proj.weight"] = rng.normal(0, H ** -0.5, (I, H))
        w[p + "mlp.down_proj.weight"] = rng.normal(0, I ** -0.5, (H, I))
    return w


def rms_norm(x, w, eps):
    return w * (x / np.sqrt(np.mean(x * x, axis=-1, keepdims=True) + eps))


def rope(x, theta):
    """x: [T, heads, D]; NeoX rotate_half, position t for row t."""
    T, _, D = x.shape
    inv = 1.0 / theta ** (np.arange(0, D, 2) / D)
    ang = np.arange(T)[:, None] * inv[None, :]
    cos = np.concatenate([np.cos(ang)] * 2, axis=-1)[:, None, :]
    sin = np.concatenate([np.sin(ang)] * 2, axis=-1)[:, None, :]
    x1, x2 = x[..., : D // 2], x[..., D // 2:]
    return x * cos + np.concatenate([-x2, x1], axis=-1) * sin


def forward(w, c, ids):
    """Logits [T, V] of a whole sequence (causal)."""
    eps, D = c["rms_norm_eps"], c["head_dim"]
    NH, NKV = c["num_attention_heads"], c["num_key_value_heads"]
    h = w["model.embed_tokens.weight"][ids]
    T = len(ids)
    mask = np.triu(np.full((T, T), -np.inf), 1)
    for l in range(c["num_hidden_layers"]):
        p = f"model.layers.{l}."
        x = rms_norm(h, w[p + "input_layernorm.weight"], eps)
        q = (x @ w[p + "self_attn.q_proj.weight"].T).reshape(T, NH, D)
        k = (x @ w[p + "self_attn.k_proj.weight"].T).reshape(T, NKV, D)
        v = (x @ w[p + "self_attn.v_proj.weight"].T).reshape(T, NKV, D)
        q = rope(rms_norm(q, w[p + "self_attn.q_norm.weight"], eps), c["rope_theta"])
        k = rope(rms_norm(k, w[p + "self_attn.k_norm.weight"], eps), c["rope_theta"])
        g = NH // NKV
        out = np.zeros((T, NH, D))
        for hh in range(NH):
            s = q[:, hh, :] @ k[:, hh // g, :].T / np.sqrt(D) + mask
            s = np.exp(s - s.max(axis=-1, keepdims=True))
            s /= s.sum(axis=-1, keepdims=True)
            out[:, hh, :] = s @ v[:, hh // g, :]
        h = h + out.reshape(T, NH * D) @ w[p + "self_attn.o_proj.weight"].T
        x = rms_norm(h, w[p + "post_attention_layernorm.weight"], eps)
        gt = x @ w[p + "mlp.gate_proj.weight"].T
        up = x @ w[p + "mlp.up_proj.weight"].T
        h = h + (gt / (1 + np.exp(-gt)) * up) @ w[p + "mlp.down_proj.weight"].T
    h = rms_norm(h, w["model.norm.weight"], eps)
    head = w["model.embed_tokens.weight"] if c["tie_word_embeddings"] else w["lm_head.weight"]
    return h @ head.T


def build(name, c, dtype, shards, seed, prompts):
    out = os.path.join(ROOT, name)
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(seed)
    raw_w = make_weights(rng, c)
    stored, exact = [], {}
    for n in sorted(raw_w):
        raw, val = quantize(raw_w[n], dtype)
        stored.append((n, dtype, raw_w[n].shape, raw))
        exact[n] = val
    cfg = dict(c, architectures=["Qwen3ForCausalLM"], model_type="qwen3", hidden_act="silu",
               torch_dtype={"F16": "float16", "BF16": "bfloat16"}[dtype], eos_token_id=c["vocab_size"] - 1)
    with open(os.path.join(out, "config.json"), "w") as f:
        json.dump(cfg, f, indent=2)
    if shards == 1:
        write_safetensors(os.path.join(out, "model.safetensors"), stored)
    else:
        weight_map, half = {}, len(stored) // 2
        for i, part in enumerate([stored[:half], stored[half:]]):
            fn = f"model-{i + 1:05d}-of-00002.safetensors"
            write_safetensors(os.path.join(out, fn), part)
            for t in part:
                weight_map[t[0]] = fn
        with open(os.path.join(out, "model.safetensors.index.json"), "w") as f:
            json.dump({"metadata": {"total_size": sum(len(t[3]) for t in stored)}, "weight_map": weight_map}, f,
                      indent=2)
    cases = []
    for ids in prompts:
        logits = forward(exact, c, ids)
        seq, greedy = list(ids), []
        for _ in range(8):
            nxt = int(np.argmax(forward(exact, c, seq)[-1]))
            greedy.append(nxt)
            seq.append(nxt)
        cases.append({"prompt": ids, "logits": [[float(f"{x:.9g}") for x in row] for row in logits],
                      "greedy": greedy})
    with open(os.path.join(out, "reference.json"), "w") as f:
        json.dump({"source": "tests/qwen3_ref/make_numpy_reference.py (float64 numpy)", "cases": cases}, f)
    print("wrote", out, file=sys.stderr)


BASE = dict(hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=4,
            num_key_value_heads=2, rms_norm_eps=1e-6, vocab_size=300, max_position_embeddings=512)
PROMPTS = [[3, 17, 250, 42, 7], [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 299]]

if __name__ == "__main__":
    build("qwen3-numpy-tied-f16", dict(BASE, head_dim=16, rope_theta=10000.0, tie_word_embeddings=True),
          "F16", 1, 1234, PROMPTS)
    build("qwen3-numpy-untied-bf16", dict(BASE, head_dim=24, rope_theta=1000000.0, tie_word_embeddings=False),
          "BF16", 2, 5678, PROMPTS)
