#!/usr/bin/env python3
"""Golden fixture for the Qwen3-VL path (issue 11), from transformers itself.

Builds a tiny random Qwen3VLForConditionalGeneration (vision: 3 ViT blocks, hidden 32,
2 heads, patch 16, temporal patch 2, merge 2, 16 learned position embeddings (a 4x4 grid,
so other grids are interpolated), deepstack from vision layers 0 and 1; text: 3 layers,
hidden 64, 4 heads, 2 kv heads, head_dim 16, interleaved MRoPE with mrope_section [4, 2, 2],
vocab 300 with image/video/vision-start/vision-end ids 290..293), fixed seed, float32,
eager attention, on the CPU, and writes tests/fixtures/qwen3vl-tiny/:

  config.json, model.safetensors      save_pretrained
  preprocessor_config.json            the image processor (min/max pixels 32^2 / 128^2)
  image0.png (64x64), image1.png (64 high x 96 wide), image2.png (50 x 70: resized), and
  the same pixels as raw RGB8 (imageN.rgb)
  golden.json:
    smart_resize: [{h, w, min_pixels, max_pixels, out: [h, w]}]  (HF's smart_resize, factor 32)
    images: [{file, grid_thw, pixel_values [patches][3*2*16*16],
              embeds [tokens][64] (visual merger output), deepstack [2][tokens][64]}]
    cases: [{input_ids, images (indices into images), position_ids [3][L], rope_delta,
             logits [L][300], greedy [8 ids]}]

Needs torch + transformers >= 4.57 (Qwen3-VL) and Pillow; run it on the GPU machine:

  python3 scripts/make_qwen3vl_fixture.py [--out DIR]
"""
import argparse
import json
import os
import sys

import numpy as np
import torch
import transformers
from PIL import Image
from transformers import Qwen3VLConfig, Qwen3VLForConditionalGeneration

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
IMAGE_TOKEN, VIDEO_TOKEN, VISION_START, VISION_END = 290, 291, 292, 293
SIZES = [(64, 64), (64, 96), (50, 70)]  # (height, width)


def make_config():
    text = dict(vocab_size=300, hidden_size=64, intermediate_size=128, num_hidden_layers=3,
                num_attention_heads=4, num_key_value_heads=2, head_dim=16, rms_norm_eps=1e-6,
                max_position_embeddings=1024, attention_bias=False, tie_word_embeddings=False,
                hidden_act="silu")
    rope = {"rope_type": "default", "mrope_section": [4, 2, 2], "mrope_interleaved": True}
    # transformers 4.57 takes rope_theta + rope_scaling; 5.x takes rope_parameters.
    major = int(transformers.__version__.split(".")[0])
    if major >= 5:
        text["rope_parameters"] = dict(rope, rope_theta=5000000.0)
    else:
        text["rope_theta"] = 5000000.0
        text["rope_scaling"] = rope
    vision = dict(depth=3, hidden_size=32, hidden_act="gelu_pytorch_tanh", intermediate_size=64, num_heads=2,
                  in_channels=3, patch_size=16, spatial_merge_size=2, temporal_patch_size=2, out_hidden_size=64,
                  num_position_embeddings=16, deepstack_visual_indexes=[0, 1], initializer_range=0.02)
    return Qwen3VLConfig(text_config=text, vision_config=vision, image_token_id=IMAGE_TOKEN,
                         video_token_id=VIDEO_TOKEN, vision_start_token_id=VISION_START,
                         vision_end_token_id=VISION_END, tie_word_embeddings=False)


def spread_weights(model):
    # HF's init (std 0.02) makes near-uniform logits; spread the weights so greedy choices
    # have margins and every norm and bias matters.
    with torch.no_grad():
        for n, p in model.named_parameters():
            if n.endswith("norm.weight") or n.endswith("norm1.weight") or n.endswith("norm2.weight"):
                p.copy_(1 + 0.1 * torch.randn_like(p))
            elif p.dim() == 1:
                p.copy_(0.1 * torch.randn_like(p))
            elif "embed_tokens" in n or "pos_embed" in n:
                p.copy_(0.25 * torch.randn_like(p))
            else:
                fan_in = p.numel() // p.shape[0]
                p.copy_(torch.randn_like(p) * fan_in ** -0.5)


def make_images(out):
    rng = np.random.default_rng(7)
    files = []
    for i, (h, w) in enumerate(SIZES):
        # Smooth gradients plus noise: resizing then changes values, not only positions.
        y, x = np.mgrid[0:h, 0:w]
        base = np.stack([x * 255.0 / w, y * 255.0 / h, (x + y) * 127.0 / (h + w)], axis=-1)
        img = np.clip(base + rng.normal(0, 30, base.shape), 0, 255).astype(np.uint8)
        name = f"image{i}.png"
        Image.fromarray(img, "RGB").save(os.path.join(out, name))
        img.tofile(os.path.join(out, f"image{i}.rgb"))  # raw RGB8: the model tests need no PNG decoder
        files.append(name)
    return files


def image_processor():
    from transformers import Qwen2VLImageProcessor
    kw = dict(patch_size=16, temporal_patch_size=2, merge_size=2, image_mean=[0.5, 0.5, 0.5],
              image_std=[0.5, 0.5, 0.5], do_rescale=True, rescale_factor=1 / 255, do_normalize=True,
              do_resize=True, do_convert_rgb=True)
    try:
        return Qwen2VLImageProcessor(size={"shortest_edge": 32 * 32, "longest_edge": 128 * 128}, **kw)
    except (TypeError, ValueError):
        return Qwen2VLImageProcessor(min_pixels=32 * 32, max_pixels=128 * 128, **kw)


def smart_resize_cases():
    from transformers.models.qwen2_vl.image_processing_qwen2_vl import smart_resize
    cases = []
    for h, w, lo, hi in [(64, 64, 1024, 16384), (50, 70, 1024, 16384), (480, 640, 65536, 16777216),
                         (1080, 1920, 65536, 1003520), (33, 500, 1024, 16384), (100, 100, 65536, 16777216),
                         (31, 33, 1024, 16384), (2000, 40, 4096, 200000), (768, 768, 65536, 16777216),
                         (17, 4000, 1024, 50000)]:
        try:
            out = smart_resize(h, w, factor=32, min_pixels=lo, max_pixels=hi)
            cases.append({"h": h, "w": w, "min_pixels": lo, "max_pixels": hi, "out": [int(out[0]), int(out[1])]})
        except ValueError as e:  # aspect ratio over 200: HF refuses
            cases.append({"h": h, "w": w, "min_pixels": lo, "max_pixels": hi, "error": str(e)})
    return cases


def rounded(t):
    # 7 decimals: well inside the tests' 1e-4 and half the file size of full float32 text.
    return np.round(t.detach().double().numpy(), 7).tolist()


def visual_forward(model, pixel_values, grid_thw):
    res = model.model.visual(pixel_values, grid_thw=grid_thw)
    if isinstance(res, tuple):
        embeds, deepstack = res[0], res[1]
    else:  # a ModelOutput in newer versions
        embeds = res.pooler_output if getattr(res, "pooler_output", None) is not None else res.last_hidden_state
        deepstack = res.deepstack_features
    return embeds, list(deepstack)


def rope_index(model, ids, grid_thw, mask):
    """get_rope_index's arguments moved between versions: name them, and give 5.x the
    per-token modality (0 text, 1 image) it wants when it asks for one."""
    import inspect
    params = inspect.signature(model.model.get_rope_index).parameters
    kw = {"input_ids": ids, "image_grid_thw": grid_thw, "attention_mask": mask}
    for name in ("mm_token_type_ids", "token_type_ids"):
        if name in params:
            kw[name] = (ids == IMAGE_TOKEN).long()
    kw = {k: v for k, v in kw.items() if k in params}
    return model.model.get_rope_index(**kw)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "fixtures", "qwen3vl-tiny"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    torch.manual_seed(11)
    cfg = make_config()
    try:
        model = Qwen3VLForConditionalGeneration._from_config(cfg, attn_implementation="eager")
    except TypeError:
        cfg._attn_implementation = "eager"
        model = Qwen3VLForConditionalGeneration(cfg)
    model = model.float().eval()
    spread_weights(model)
    model.save_pretrained(args.out, safe_serialization=True)
    proc = image_processor()
    proc.save_pretrained(args.out)

    files = make_images(args.out)
    images = []
    with torch.no_grad():
        for name in files:
            arr = np.array(Image.open(os.path.join(args.out, name)).convert("RGB"))
            enc = proc(images=[arr], return_tensors="pt")
            pv, thw = enc["pixel_values"].float(), enc["image_grid_thw"]
            embeds, deepstack = visual_forward(model, pv, thw)
            images.append({"file": name, "grid_thw": thw[0].tolist(), "pixel_values": rounded(pv),
                           "embeds": rounded(embeds), "deepstack": [rounded(d) for d in deepstack]})

        def tokens(i):
            t, h, w = images[i]["grid_thw"]
            return [VISION_START] + [IMAGE_TOKEN] * (t * h * w // 4) + [VISION_END]

        prompts = [([5, 17, 42] + tokens(0) + [7, 8] + tokens(1) + [9, 250, 3], [0, 1]),
                   ([11] + tokens(2) + [12, 13], [2]),
                   ([3, 17, 250, 42, 7, 99], [])]
        cases = []
        for ids, used in prompts:
            x = torch.tensor([ids])
            mask = torch.ones_like(x)
            kw = {}
            if used:
                kw["pixel_values"] = torch.cat([torch.tensor(images[i]["pixel_values"]) for i in used])
                kw["image_grid_thw"] = torch.tensor([images[i]["grid_thw"] for i in used])
            import inspect
            if "mm_token_type_ids" in inspect.signature(model.forward).parameters:  # transformers 5.x
                kw["mm_token_type_ids"] = (x == IMAGE_TOKEN).int()
            pos, delta = rope_index(model, x, kw.get("image_grid_thw"), mask)
            logits = model(input_ids=x, attention_mask=mask, **kw).logits[0].float()
            # Greedy by full forwards over the growing sequence (what generate does without a
            # cache; version-proof): new text tokens get positions max+1, max+2, ...
            seq = x
            for _ in range(8):
                step_kw = dict(kw)
                if "mm_token_type_ids" in step_kw:
                    step_kw["mm_token_type_ids"] = torch.cat(
                        [(x == IMAGE_TOKEN).int(), torch.zeros(1, seq.shape[1] - x.shape[1], dtype=torch.int)], dim=1)
                nxt = model(input_ids=seq, attention_mask=torch.ones_like(seq), **step_kw).logits[0, -1].argmax()
                seq = torch.cat([seq, nxt.view(1, 1)], dim=1)
            gen = seq
            cases.append({"input_ids": ids, "images": used, "position_ids": pos[:, 0, :].tolist(),
                          "rope_delta": int(delta.reshape(-1)[0]), "logits": rounded(logits),
                          "greedy": gen[0, len(ids):].tolist()})
        # The batched vision pass of case 0 must equal the per-image passes (block-diagonal
        # attention): the C++ side may run images one at a time.
        pv = torch.cat([torch.tensor(images[i]["pixel_values"]) for i in (0, 1)])
        emb, _ = visual_forward(model, pv, torch.tensor([images[0]["grid_thw"], images[1]["grid_thw"]]))
        sep = torch.cat([torch.tensor(images[0]["embeds"]), torch.tensor(images[1]["embeds"])])
        assert torch.allclose(emb, sep, atol=1e-5), "batched vision pass differs from per-image passes"

    gold = {"source": f"scripts/make_qwen3vl_fixture.py, transformers {transformers.__version__}, "
                      f"torch {torch.__version__}, image processor {type(proc).__name__}",
            "smart_resize": smart_resize_cases(), "images": images, "cases": cases}
    with open(os.path.join(args.out, "golden.json"), "w") as f:
        json.dump(gold, f, separators=(",", ":"))
    print("wrote", args.out, gold["source"], file=sys.stderr)


if __name__ == "__main__":
    main()
