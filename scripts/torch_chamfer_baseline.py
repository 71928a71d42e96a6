#!/usr/bin/env python3
"""torch.cdist Chamfer baseline for bench_chamfer_gpu (issue 5), on the same GPU.

The same workload: PAIRS pairs of N x N float32 clouds (default 4096 pairs of 2048), each
cloud placed by its own rigid pose in the timed region (a batched matmul), then
CD = mean_x min_y |x-y|^2 + mean_y min_x |y-x|^2 from one cdist per pair chunk. Two cdist
modes: torch's default ('use_mm_for_euclid_dist_if_necessary': the |x|^2+|y|^2-2xy matrix
product, fast, loses precision for near points) and the exact difference form
('donot_use_mm_for_euclid_dist', what our kernel computes). Prints one JSON line.
Usage: python3 scripts/torch_chamfer_baseline.py [--pairs 4096] [--points 2048] [--chunk 64]
"""
import argparse
import json
import sys

import torch


def chamfer(x, y, mode):
    d = torch.cdist(x, y, compute_mode=mode).square_()
    return d.min(dim=2).values.mean(dim=1) + d.min(dim=1).values.mean(dim=1)


def run(args, mode, pairs):
    dev = torch.device("cuda")
    g = torch.Generator(device=dev).manual_seed(1)
    x = torch.rand(pairs, args.points, 3, device=dev, generator=g) * 20 - 10
    y = torch.rand(pairs, args.points, 3, device=dev, generator=g) * 20 - 10
    rx = torch.linalg.qr(torch.randn(pairs, 3, 3, device=dev, generator=g)).Q
    ry = torch.linalg.qr(torch.randn(pairs, 3, 3, device=dev, generator=g)).Q
    tx = torch.randn(pairs, 1, 3, device=dev, generator=g)
    ty = torch.randn(pairs, 1, 3, device=dev, generator=g)
    out = torch.empty(pairs, device=dev)

    def once():
        for s in range(0, pairs, args.chunk):
            e = min(pairs, s + args.chunk)
            px = (torch.bmm(x[s:e], rx[s:e]) + tx[s:e]) / 20.0
            py = (torch.bmm(y[s:e], ry[s:e]) + ty[s:e]) / 20.0
            out[s:e] = chamfer(px, py, mode)

    once()
    torch.cuda.synchronize()
    times = []
    for _ in range(args.reps):
        a, b = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
        a.record()
        once()
        b.record()
        b.synchronize()
        times.append(a.elapsed_time(b))
    times.sort()
    ms = times[len(times) // 2]
    return {"mode": mode, "pairs": pairs, "median_ms": ms, "pairs_per_s": pairs / (ms * 1e-3)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--pairs", type=int, default=4096)
    p.add_argument("--points", type=int, default=2048)
    p.add_argument("--chunk", type=int, default=64)
    p.add_argument("--reps", type=int, default=5)
    args = p.parse_args()
    if not torch.cuda.is_available():
        print(json.dumps({"bench": "torch_chamfer", "skipped": "no CUDA device"}))
        return 0
    res = {"bench": "torch_chamfer", "device": torch.cuda.get_device_name(0), "torch": torch.__version__,
           "points": args.points}
    res["default"] = run(args, "use_mm_for_euclid_dist_if_necessary", args.pairs)
    # The exact form is slower: a quarter of the pairs is enough to time it.
    res["exact"] = run(args, "donot_use_mm_for_euclid_dist", max(args.chunk, args.pairs // 4))
    res["torch_pairs_per_s"] = res["default"]["pairs_per_s"]
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
