#!/usr/bin/env python3
"""Golden fixtures for tests/test_qwen3_golden.cpp, from transformers itself.

Builds two tiny random Qwen3ForCausalLM models (2 layers, hidden 64, 4 heads, 2 kv heads,
head_dim 16, intermediate 128, vocab 300; one with tied embeddings, one without), fixed
seed, float32, saves them with save_pretrained (safetensors) into
tests/fixtures/qwen3-tiny-{tied,untied}/ and writes golden.json beside each: for fixed id
prompts, the logits of every prompt position and 8 greedy new tokens (model.generate,
do_sample=False, no eos). Needs torch + transformers (run it on the GPU machine; CPU is fine):

  python3 scripts/make_qwen3_fixture.py            # writes the fixtures
  python3 scripts/make_qwen3_fixture.py --check    # also runs ./build*/cadmate lm on them

Eager attention, float32, on the CPU so the numbers do not depend on the GPU's kernels.
"""
import argparse
import json
import os
import subprocess
import sys

import torch
from transformers import Qwen3Config, Qwen3ForCausalLM

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
PROMPTS = [[3, 17, 250, 42, 7], [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 299], [100]]


def build(name, tied, seed):
    torch.manual_seed(seed)
    cfg = Qwen3Config(vocab_size=300, hidden_size=64, intermediate_size=128, num_hidden_layers=2,
                      num_attention_heads=4, num_key_value_heads=2, head_dim=16, max_position_embeddings=512,
                      rms_norm_eps=1e-6, rope_theta=10000.0 if tied else 1000000.0, tie_word_embeddings=tied,
                      attention_bias=False, use_sliding_window=False, torch_dtype="float32",
                      bos_token_id=None, eos_token_id=None, pad_token_id=None)
    cfg._attn_implementation = "eager"
    model = Qwen3ForCausalLM(cfg).eval()
    # HF's init (std 0.02, unit norms) makes near-uniform logits; spread the weights so the
    # greedy choice has a margin and the norms matter.
    with torch.no_grad():
        for n, p in model.named_parameters():
            if n.endswith("norm.weight"):
                p.copy_(1 + 0.1 * torch.randn_like(p))
            else:
                # Embeddings small: with std 1 the tied model just echoes its last input token.
                p.copy_(torch.randn_like(p) * (0.25 if "embed" in n else p.shape[-1] ** -0.5))
    out = os.path.join(ROOT, "tests", "fixtures", name)
    model.save_pretrained(out, safe_serialization=True)
    cases = []
    with torch.no_grad():
        for ids in PROMPTS:
            x = torch.tensor([ids])
            logits = model(x).logits[0].float()
            gen = model.generate(x, max_new_tokens=8, do_sample=False, eos_token_id=None, pad_token_id=0,
                                 attention_mask=torch.ones_like(x))
            cases.append({"prompt": ids, "logits": logits.tolist(), "greedy": gen[0, len(ids):].tolist()})
    import transformers
    with open(os.path.join(out, "golden.json"), "w") as f:
        json.dump({"source": f"scripts/make_qwen3_fixture.py, transformers {transformers.__version__}, "
                             f"torch {torch.__version__}", "cases": cases}, f)
    print("wrote", out, file=sys.stderr)
    return out


def check(out):
    """Compares `cadmate lm` (CPU) against golden.json; prints the max abs logit difference."""
    import glob
    clis = sorted(glob.glob(os.path.join(ROOT, "build*", "cadmate")))
    if not clis:
        print("no ./build*/cadmate to check with", file=sys.stderr)
        return True
    gold = json.load(open(os.path.join(out, "golden.json")))
    ok = True
    for c in gold["cases"]:
        res = subprocess.run([clis[0], "lm", "--model", out, "--ids", ",".join(map(str, c["prompt"])), "--greedy",
                              "--max-new", "8", "--ignore-eos", "--logits-out", "/tmp/cadmate_lm_logits.json"],
                             capture_output=True, text=True)
        if res.returncode != 0:
            print(res.stderr, file=sys.stderr)
            return False
        got = json.load(open("/tmp/cadmate_lm_logits.json"))
        diff = max(abs(a - b) for ra, rb in zip(got["prompt_logits"], c["logits"]) for a, b in zip(ra, rb))
        same = json.loads(res.stdout)["ids"] == c["greedy"]
        print(f"{os.path.basename(out)} prompt {c['prompt']}: max |dlogit| {diff:.2e}, greedy match {same}")
        ok = ok and diff < 1e-4 and same
    return ok


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    outs = [build("qwen3-tiny-tied", True, 1), build("qwen3-tiny-untied", False, 2)]
    if a.check:
        sys.exit(0 if all(check(o) for o in outs) else 1)
