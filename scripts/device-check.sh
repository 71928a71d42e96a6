#!/usr/bin/env bash
# Runs ON the device machine, in the repository root, with .device/ carried (made here by
# scripts/device-bundle.sh): GPU tests, the same under compute-sanitizer, benchmarks, an
# end-to-end eval parity run. Logs and one figures JSON go under $OUT (at most 8 files
# come back, none deeper than 2 folders: this writes 5, flat).
#   scripts/device-check.sh all                 # = env tests sanitize bench eval
#   scripts/device-check.sh tests bench         # any list of stages, in that order
#   stages: env tests sanitize bench eval sweep reward (= all), cputests (the whole suite; not in all),
#   model (issue 8: bench_lm_kernels, bench_qwen3_gpu + transformers' generate; LM_SHAPE/LM_PROMPT/LM_NEW/LM_PROMPTS/
#   LM_SAMPLES, LM_TIMEOUT/HF_TIMEOUT), vision (issue 11: bench_vision_gpu, VIS_TIMEOUT), benchgpu (issue 6: `cadmate bench` GPU and 16-core rows),
#   throughput (issue 5: 4096-rollout reward bench on the GPU, reuse on/off, and the CPU; TP_*),
#   tuning (issue 5: GPU sweep schedules side by side on the throughput workload, then the CPU engine,
#   and with TUNE_BASELINE=FILE an earlier commit's cadmate on the CPU too; TUNE_*),
#   gemm (issue 8: a decode step's bf16 GEMMs alone, ours and cuBLASLt's fastest; GEMM_TARGET),
#   rollout4b (issue 11: vision-mode `cadmate rollout` at Qwen3-VL-4B's shape, random weights;
#   needs BUNDLE=.device-render, which also holds cadmate_tests and the model benches, so one call
#   can run `env tests rollout4b vision`; RO_* sizes below)
# Sizes of the sweep stages (environment): SWEEP_COUNT assemblies x SWEEP_PER rollouts
# (default 250 x 8), REWARD_ASSEMBLIES x 8 rollouts on the GPU (default 2), the CPU on
# REWARD_CPU_ASSEMBLIES x 8 of the same (default 1), REWARD_TRIANGLES a part (default 2000).
# On 2026-12-16 32 x 8 did not finish in 90 s on an H100 at 2000 triangles: keep these small
# until the pair test's contact cost comes down. Real data: .device/real.tar.xz if carried.
# A stage is a function stage_<name> below; add one (e.g. stage_sweep) and name it.
# Figures: stages add "key": value lines to $FIG (one JSON per line), merged at the end.
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-/tmp/device-check-out}
mkdir -p "$OUT"
LOG="$OUT/device-check.log"
FIG_LINES=$(mktemp)
STATUS=0
: > "$LOG"

say() { echo "[device-check] $*" | tee -a "$LOG"; }
# run NAME CMD...: runs a command with its output in the log; a failure marks the run.
run() {
  local name=$1; shift
  say "--- $name: $*"
  "$@" >> "$LOG" 2>&1
  local rc=$?
  say "--- $name: exit $rc"
  [ $rc -eq 0 ] || STATUS=1
  echo "{\"${name}_exit\": $rc}" >> "$FIG_LINES"
  return $rc
}

# Unpack the bundle into a temporary folder; the C++ runtime of the device machine is used
# unless the binaries need a newer one (then lib/compat from the build machine).
# BUNDLE=.device-render: the rendering build of `cadmate` alone (RENDER=1 device-bundle.sh),
# for the rollout4b stage.
BUNDLE=${BUNDLE:-.device}
[ -f "$BUNDLE/bundle.tar.xz" ] || { echo "no $BUNDLE/bundle.tar.xz: run scripts/device-bundle.sh here and carry $BUNDLE" >&2; exit 1; }
D=$(mktemp -d)
tar -C "$D" -xJf "$BUNDLE/bundle.tar.xz"
BIN="$D/bin"
# cuBLAS is not bundled (too big to carry): CUDA 13's own, wherever the machine keeps it.
CUDA_LIB=""
for d in /usr/local/cuda/lib64 /usr/local/cuda/targets/x86_64-linux/lib; do [ -d "$d" ] && CUDA_LIB="$CUDA_LIB:$d"; done
export LD_LIBRARY_PATH="$D/lib$CUDA_LIB${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
if ! "$BIN/cadmate" --version >/dev/null 2>"$D/ver.err"; then
  cat "$D/ver.err" >> "$LOG"
  export LD_LIBRARY_PATH="$D/lib:$D/lib/compat${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  say "using the bundled libstdc++/libgcc_s (lib/compat)"
fi
# The real data, when carried (.device/real.tar.xz), for the GPU tests and the sweep stage.
if [ -f .device/real.tar.xz ]; then
  mkdir -p "$D/real" && tar -C "$D/real" -xJf .device/real.tar.xz && export CADMATE_REAL_DATA="$D/real"
fi
# (CLI tests run the build machine's binary path: not here.)
GPU_FILTER="${GPU_FILTER:-*Gpu*:*Cuda*:-*Cli*}"
# Tests that read fixtures from the tree find them here, not at the build machine's path.
export CADMATE_SOURCE_DIR="$PWD"
# The sanitizers run the small GPU tests: racecheck is far too slow for the big batch.
SAN_FILTER="${SAN_FILTER:-ChamferGpu.SmallBatchForTheSanitizers:ChamferGpu.ManySmallPairsAndAnInvalidBatch:CudaDevice*:GpuSweep.PoseIntegration*:GpuSweep.EmptyBatches*:GpuSweep.GeometryCache*:GpuSweep.ChunkCertificatesMatchTheCpuTwin:GpuSweep.SplitPairTests*:Qwen3GpuKernels.*:Qwen3Gpu.ForksOf*:Qwen3Gpu.ForkedSamples*:VisionGpuKernels.*:Qwen3Gpu.GraphsAndGemv*}"

stage_env() {
  say "commit $(cat "$D/COMMIT" 2>/dev/null) (dirty files at bundling: $(wc -l < "$D/DIRTY" 2>/dev/null))"
  run nvidia_smi nvidia-smi
  run version "$BIN/cadmate" --version
  local name
  name=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)
  echo "{\"gpu\": \"$name\"}" >> "$FIG_LINES"
}

# TESTS_TIMEOUT (seconds, default 900): a stuck test must not eat the stages after it.
stage_tests() {
  # The CLI tests among them run the bundle's binary, not the build machine's path.
  export CADMATE_CLI="$BIN/cadmate"
  run gpu_tests timeout "${TESTS_TIMEOUT:-900}" "$BIN/cadmate_tests" --gtest_filter="$GPU_FILTER"
}

# Not in `all`: the whole suite on the device machine. Tests that run the CLI or read files
# by the build machine's compiled-in paths (CADMATE_CLI_PATH, CADMATE_SOURCE_DIR) fail there.
stage_cputests() {
  run all_tests "$BIN/cadmate_tests" --gtest_brief=1
}

stage_sanitize() {
  local S="$OUT/sanitizer.log"
  : > "$S"
  # SAN_TOOLS: which tools (default both); racecheck takes ~15x memcheck's time, so a call
  # may give it a SAN_FILTER of its own (e.g. the tests after the ones a previous call reached).
  for tool in ${SAN_TOOLS:-memcheck racecheck}; do
    say "--- compute-sanitizer $tool"
    timeout "${SAN_TIMEOUT:-150}" compute-sanitizer --tool "$tool" --error-exitcode 3 \
      "$BIN/cadmate_tests" --gtest_filter="$SAN_FILTER" >> "$S" 2>&1
    local rc=$?
    say "--- compute-sanitizer $tool: exit $rc (124 = timed out)"
    grep -E "ERROR SUMMARY|RACECHECK SUMMARY|hazard" "$S" | tail -3 | tee -a "$LOG"
    [ $rc -eq 0 ] || STATUS=1
    echo "{\"sanitizer_${tool}_exit\": $rc}" >> "$FIG_LINES"
  done
}

stage_bench() {
  local J="$OUT/bench.jsonl"
  : > "$J"
  say "--- bench_chamfer_gpu"
  "$BIN/bench_chamfer_gpu" --pairs 4096 --points 2048 --mmd 1000 --reps 5 >> "$J" 2>> "$LOG" || STATUS=1
  tail -1 "$J" | tee -a "$LOG"
  say "--- torch baseline"
  PYTHONUNBUFFERED=1 python3 scripts/torch_chamfer_baseline.py --pairs 4096 --points 2048 >> "$J" 2>> "$LOG" || STATUS=1
  tail -1 "$J" | tee -a "$LOG"
  python3 - "$J" >> "$FIG_LINES" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
ours = next((r for r in rows if r.get("bench") == "chamfer_gpu"), {})
torch = next((r for r in rows if r.get("bench") == "torch_chamfer"), {})
fig = {k: ours.get(k) for k in ("device", "chamfer_pairs_per_s", "chamfer_fraction_of_fp32_peak",
                                "chamfer_fraction_of_fp32_peak_both_directions", "fp32_peak_tflops",
                                "chamfer_max_rel_diff_vs_cpu_twin", "chamfer_dpx_speedup",
                                "chamfer_dpx_results_identical", "mmd_s", "mmd_sets")}
fig["torch_cdist_pairs_per_s"] = torch.get("torch_pairs_per_s")
fig["torch_cdist_exact_pairs_per_s"] = (torch.get("exact") or {}).get("pairs_per_s")
if ours.get("chamfer_pairs_per_s") and torch.get("torch_pairs_per_s"):
    fig["chamfer_ratio_to_torch_cdist"] = ours["chamfer_pairs_per_s"] / torch["torch_pairs_per_s"]
print(json.dumps(fig))
PY
}

# Issue 8: the CUDA Qwen3 forward's speed (random Qwen3-8B-shaped bf16 weights) and
# transformers' generate on the same GPU, same work (scripts/hf_generate_baseline.py).
stage_model() {
  local J="$OUT/model.jsonl" args="--prompt ${LM_PROMPT:-128} --new ${LM_NEW:-128} --prompts ${LM_PROMPTS:-64} --samples ${LM_SAMPLES:-8}"
  : > "$J"
  say "--- bench_lm_kernels (attention and GEMV kernels alone, one layer's shapes)"
  for own in 128 16; do
    timeout 120 "$BIN/bench_lm_kernels" --own $own >> "$OUT/lm_kernels.jsonl" 2>> "$LOG" || STATUS=1
    tail -1 "$OUT/lm_kernels.jsonl" | tee -a "$LOG"
  done
  say "--- bench_qwen3_gpu $args"
  timeout "${LM_TIMEOUT:-200}" "$BIN/bench_qwen3_gpu" --shape "${LM_SHAPE:-8b}" $args >> "$J" 2>> "$LOG" || STATUS=1
  tail -1 "$J" | tee -a "$LOG"
  if [ "${HF_SKIP:-0}" = 1 ]; then
    say "--- transformers generate: skipped (HF_SKIP=1)"
  else
    say "--- transformers generate"
    PYTHONUNBUFFERED=1 timeout "${HF_TIMEOUT:-240}" python3 scripts/hf_generate_baseline.py --shape "${LM_SHAPE:-8b}" $args >> "$J" 2>> "$LOG" || STATUS=1
    tail -1 "$J" | tee -a "$LOG"
  fi
  python3 - "$J" >> "$FIG_LINES" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
ours = next((r for r in rows if "batch1_roofline_fraction" in r), {})
hf = next((r for r in rows if "transformers" in r), {})
fig = {"lm_" + k: v for k, v in ours.items()}
fig.update({"hf_" + k: v for k, v in hf.items()})
for k in ("batch1_tokens_per_s", "batch_decode_tokens_per_s", "batch_end_to_end_tokens_per_s"):
    if ours.get(k) and hf.get(k):
        fig["ratio_to_hf_" + k] = ours[k] / hf[k]
print(json.dumps(fig))
PY
}

# Issue 8: the bf16 GEMMs of a 512-row decode step alone, as the forward runs them and with
# the fastest cuBLASLt algorithm of each shape, against the step time of GEMM_TARGET tokens/s.
stage_gemm() {
  say "--- bench_lm_gemm --target-tokens-per-s ${GEMM_TARGET:-0}"
  timeout 120 "$BIN/bench_lm_gemm" --target-tokens-per-s "${GEMM_TARGET:-0}" > "$OUT/gemm.jsonl" 2>> "$LOG" || STATUS=1
  tail -1 "$OUT/gemm.jsonl" | tee -a "$LOG"
  python3 -c "import json,sys; r=[json.loads(l) for l in open(sys.argv[1]) if l.startswith('{')]; print(json.dumps({'gemm_' + k: v for k, v in (r[-1] if r else {}).items() if k != 'shapes'}))" "$OUT/gemm.jsonl" >> "$FIG_LINES"
}

# Issue 5: GPU sweep schedules side by side (gpu::GpuSweepTuning via CADMATE_GPU_SWEEP_TUNING;
# results do not depend on them): the throughput workload at TUNE_ROLLOUTS rollouts once per
# setting in TUNE_SETTINGS, each run's per-round line in the log, then the CPU's cores on the
# same rollouts.
stage_tuning() {
  local J="$OUT/tuning.jsonl" base="--workload reward --rollouts ${TUNE_ROLLOUTS:-64} --parts 10-10 --triangles 2000 --seed 1 --eps 0.01 --repeats 1 --warmup 0"
  : > "$J"
  for t in ${TUNE_SETTINGS:-1024,256,64,16,4,1/16 64,16,4,1/1}; do
    say "--- cadmate bench $base --device cuda, CADMATE_GPU_SWEEP_TUNING=$t"
    CADMATE_GPU_SWEEP_TUNING=$t timeout "${TUNE_TIMEOUT:-120}" "$BIN/cadmate" --log-level info bench $base --device cuda \
      > "$OUT/tune.json" 2> "$OUT/tune.err"
    local rc=$?
    say "--- exit $rc"
    [ $rc -eq 0 ] || STATUS=1
    grep "gpu sweep" "$OUT/tune.err" | tee -a "$LOG"
    tail -1 "$OUT/tune.json" | python3 -c "import json,sys; b=json.loads(sys.stdin.read() or '{}'); b['tuning']=sys.argv[1]; print(json.dumps(b))" "$t" >> "$J"
  done
  rm -f "$OUT/tune.json" "$OUT/tune.err"
  say "--- cadmate bench $base --device cpu (all cores)"
  timeout "${TUNE_CPU_TIMEOUT:-120}" "$BIN/cadmate" --log-level warn bench $base --device cpu 2>> "$LOG" | tail -1 >> "$J" || STATUS=1
  # TUNE_BASELINE=FILE (a `cadmate` of an earlier commit, xz-compressed or not, carried under
  # .device/): the same CPU run with it, for a ratio measured in one call.
  if [ -n "${TUNE_BASELINE:-}" ]; then
    local old="$BIN/cadmate-baseline"
    case "$TUNE_BASELINE" in *.xz) xz -dc "$TUNE_BASELINE" > "$old" ;; *) cp "$TUNE_BASELINE" "$old" ;; esac
    chmod +x "$old"
    say "--- cadmate bench $base --device cpu (all cores), baseline $TUNE_BASELINE"
    timeout "${TUNE_CPU_TIMEOUT:-120}" "$old" --log-level warn bench $base --device cpu 2>> "$LOG" | tail -1 |
      python3 -c "import json,sys; b=json.loads(sys.stdin.read() or '{}'); b['baseline']=sys.argv[1]; print(json.dumps(b))" "$TUNE_BASELINE" >> "$J" || STATUS=1
  fi
  cut -c1-600 "$J" | tee -a "$LOG"
}

# Issue 11: the CUDA vision encoder at Qwen3-VL-4B's vision shape (bench_vision_gpu).
stage_vision() {
  local J="$OUT/vision.jsonl"
  : > "$J"
  say "--- bench_vision_gpu"
  timeout "${VIS_TIMEOUT:-90}" "$BIN/bench_vision_gpu" >> "$J" 2>> "$LOG" || STATUS=1
  tail -1 "$J" | tee -a "$LOG"
  python3 -c "import json,sys; r=[json.loads(l) for l in open(sys.argv[1]) if l.startswith('{')]; print(json.dumps({'vision_' + k: v for k, v in (r[-1] if r else {}).items()}))" "$J" >> "$FIG_LINES"
}

# Issue 6's GPU rows: `cadmate bench` on the inputs bench/run_baselines.sh uses (same flags
# and seed, so the same synthetic assembly and rollouts), on the GPU and on the 16 cores.
stage_benchgpu() {
  # The 16-core CPU rows run once (a run is ~10 s: repeats would not fit a call).
  local J="$OUT/benchgpu.jsonl" base="--rollouts ${BG_ROLLOUTS:-8} --parts ${BG_PARTS:-2-4} --triangles 0 --seed 1 --eps 0.01"
  : > "$J"
  for w in reward sweep; do
    for dev in cuda cpu; do
      local reps="--repeats 3 --warmup 1"
      [ "$dev" = cpu ] && reps="--repeats 1 --warmup 0"
      say "--- cadmate bench --workload $w --device $dev"
      timeout "${BG_TIMEOUT:-90}" "$BIN/cadmate" --log-level warn bench --workload "$w" $base $reps --device "$dev" >> "$J" 2>> "$LOG" || STATUS=1
      tail -1 "$J" | cut -c1-400 | tee -a "$LOG"
    done
  done
  for w in chamfer eval; do
    for dev in cuda cpu; do
      say "--- cadmate bench --workload $w --device $dev"
      timeout "${BG_TIMEOUT:-90}" "$BIN/cadmate" --log-level warn bench --workload "$w" --rollouts 128 --assemblies 16 \
        --parts 2-15 --seed 1 --repeats 3 --warmup 1 --device "$dev" >> "$J" 2>> "$LOG" || STATUS=1
      tail -1 "$J" | cut -c1-400 | tee -a "$LOG"
    done
  done
}

# End to end: `cadmate eval` on a synthetic set, CPU (16 cores) and GPU, same numbers.
stage_eval() {
  local W
  W=$(mktemp -d)
  run synth "$BIN/cadmate" synth --out "$W/ds" --count 200 --seed 5 || return
  # GT poses with noise, one line per assembly (what `eval --poses` reads).
  python3 - "$W/ds" > "$W/poses.jsonl" <<'PY'
import json, os, random, sys
random.seed(3)
root = sys.argv[1]
for d in sorted(os.listdir(root)):
    p = os.path.join(root, d, "assembly.json")
    if not os.path.isfile(p):
        continue
    a = json.load(open(p))
    parts = a.get("parts", {})
    items = parts.items() if isinstance(parts, dict) else [(q.get("id"), q) for q in parts]
    poses = {}
    for pid, q in items:
        f = q.get("final_pose") or q.get("pose") or [0, 0, 0, 0, 0, 0]
        poses[pid] = [v + random.uniform(-0.05, 0.05) for v in f]
    print(json.dumps({"assembly": a.get("id", d), "poses": poses}))
PY
  for dev in cpu cuda; do
    local t0
    t0=$(date +%s%N)
    run "eval_$dev" "$BIN/cadmate" eval --dataset "$W/ds" --poses "$W/poses.jsonl" --device "$dev" --out "$W/eval_$dev.json"
    echo "{\"eval_${dev}_ms\": $(( ($(date +%s%N) - t0) / 1000000 ))}" >> "$FIG_LINES"
  done
  python3 - "$W/eval_cpu.json" "$W/eval_cuda.json" >> "$FIG_LINES" <<'PY'
import json, sys
c, g = (json.load(open(p)) for p in sys.argv[1:3])
def rel(a, b):
    return 0.0 if a == b else abs(a - b) / max(abs(a), abs(b))
worst = 0.0
for rc, rg in zip(c["assemblies"], g["assemblies"]):
    assert rc["id"] == rg["id"]
    vals = [(rc["cd"], rg["cd"]), (rc["mmd_cd"], rg["mmd_cd"])] + [(rc["part_cd"][k], rg["part_cd"][k]) for k in rc["part_cd"]]
    worst = max([worst] + [rel(a, b) for a, b in vals])
print(json.dumps({"eval_rows": len(c["assemblies"]), "eval_devices": [c.get("device"), g.get("device")],
                  "eval_max_rel_diff_cpu_cuda": worst,
                  "eval_pa_equal": all(a["pa"] == b["pa"] for a, b in zip(c["assemblies"], g["assemblies"]))}))
PY
  rm -rf "$W"
}

# GPU vs CPU sweeps on random rollouts (flags, contacts, depth bits), CPU dense vs default
# too (issue 3's parity), over small synthetic assemblies and the real set when carried.
stage_sweep() {
  local J="$OUT/sweep.jsonl" real=()
  : > "$J"
  if [ -n "${CADMATE_REAL_DATA:-}" ]; then
    real=("$CADMATE_REAL_DATA" "${SWEEP_REAL_PER:-2}")
    run gpu_sweep_real "$BIN/cadmate_tests" --gtest_filter='GpuSweep.MatchesCpuSweepOnRealAssemblies'
  fi
  say "--- sweep_gpu_check ${SWEEP_COUNT:-250} x ${SWEEP_PER:-8} ${real[*]}"
  CADMATE_CHECK_PARTS=2-6 CADMATE_CHECK_SEGMENTS=8 CADMATE_CHECK_DENSE=${SWEEP_DENSE:-1} \
    timeout "${SWEEP_TIMEOUT:-240}" "$BIN/sweep_gpu_check" "${SWEEP_SEED:-31}" "${SWEEP_COUNT:-250}" "${SWEEP_PER:-8}" \
    "${real[@]}" >> "$J" 2>> "$LOG"
  local rc=$?
  say "--- sweep_gpu_check: exit $rc"
  [ $rc -eq 0 ] || STATUS=1
  cat "$J" | tee -a "$LOG"
  python3 - "$J" >> "$FIG_LINES" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
print(json.dumps({"sweep_" + r["source"]: r for r in rows}))
PY
}

# End to end `cadmate reward` of 10-part synthetic assemblies (~2k triangles a part), GT
# rollouts with noise: the GPU on the whole set, the CPU (all cores) on a subset.
stage_reward() {
  local W n=${REWARD_ASSEMBLIES:-2} c=${REWARD_CPU_ASSEMBLIES:-1} tri=${REWARD_TRIANGLES:-2000}
  W=$(mktemp -d)
  run reward_synth "$BIN/cadmate" synth --out "$W/ds" --count "$n" --seed 9 --parts 10-10 --part-triangles "$tri" || return
  python3 - "$W/ds" "$c" <<'PY'
import json, os, sys
root, c = sys.argv[1], int(sys.argv[2])
ids = sorted(d for d in os.listdir(root) if os.path.isfile(os.path.join(root, d, "assembly.json")))
open(os.path.join(root, "..", "cpu_ids.txt"), "w").write("\n".join(ids[:c]))
PY
  "$BIN/rollouts_around_gt" "$W/ds" 8 > "$W/rollouts.jsonl" 2>> "$LOG" || { STATUS=1; return; }
  grep -F -f "$W/cpu_ids.txt" "$W/rollouts.jsonl" > "$W/rollouts_cpu.jsonl"
  for dev in cuda cpu; do
    local R="$W/rollouts.jsonl"
    [ $dev = cpu ] && R="$W/rollouts_cpu.jsonl"
    local t0=$(date +%s%N)
    timeout "${REWARD_TIMEOUT:-240}" "$BIN/cadmate" reward --dataset "$W/ds" --rollouts "$R" --collisions on --device $dev \
      --out "$W/rewards_$dev.jsonl" 2>> "$LOG"
    local rc=$?
    echo "{\"reward_${dev}_exit\": $rc, \"reward_${dev}_ms\": $(( ($(date +%s%N) - t0) / 1000000 )), \"reward_${dev}_rollouts\": $(wc -l < "$R")}" >> "$FIG_LINES"
    [ $rc -eq 0 ] || STATUS=1
  done
  python3 - "$W/rewards_cuda.jsonl" "$W/rewards_cpu.jsonl" >> "$FIG_LINES" <<'PY'
import json, os, sys
if not all(os.path.exists(p) for p in sys.argv[1:3]):
    print(json.dumps({"reward_compared": 0, "reward_note": "a device did not finish (see the exits)"}))
    sys.exit(0)
g = {(r.get("assembly"), r.get("rollout")): r for r in map(json.loads, open(sys.argv[1]))}
worst, diff, n = 0.0, 0, 0
for r in map(json.loads, open(sys.argv[2])):
    q = g.get((r.get("assembly"), r.get("rollout")))
    if q is None: continue
    n += 1
    worst = max(worst, abs(r.get("reward", 0) - q.get("reward", 0)))
    diff += json.dumps(r.get("parts"), sort_keys=True) != json.dumps(q.get("parts"), sort_keys=True)
print(json.dumps({"reward_compared": n, "reward_max_abs_diff": worst, "reward_part_records_differing": diff}))
PY
  rm -rf "$W"
}

# Issue 11's measurement: 64 synthetic assemblies x 8 multi-turn vision rollouts of a
# random-weight model of Qwen3-VL-4B's shape (configs/shapes/qwen3vl-4b; decoder and vision
# encoder on the GPU, views rendered by OSMesa on the CPU cores), scored with collisions on,
# and the same batch shape of *realistic* actions (rollouts around the GT, `cadmate bench`)
# for the sweep cost: random weights write no parsable action, so nothing moves and their
# own scoring sweeps nothing.
stage_rollout4b() {
  local W
  W=$(mktemp -d)
  xz -dc tests/fixtures/tokenizer/qwen3-tokenizer.json.xz > "$W/tokenizer.json"
  run ro_synth "$BIN/cadmate" synth --out "$W/ds" --count "${RO_ASSEMBLIES:-64}" --seed 11 --parts "${RO_PARTS:-3-6}" || return
  local args="--samples ${RO_SAMPLES:-8} --max-turns ${RO_TURNS:-3} --max-new ${RO_NEW:-256} --size ${RO_SIZE:-448} --batch ${RO_BATCH:-8}"
  say "--- cadmate rollout (4B shape, random weights) $args"
  timeout "${RO_TIMEOUT:-300}" "$BIN/cadmate" rollout --model configs/shapes/qwen3vl-4b --random-weights 1 \
    --tokenizer "$W/tokenizer.json" --dataset "$W/ds" $args --seed 5 --device cuda --out "$W/rollouts.jsonl" \
    --score --collisions on > "$OUT/rollout4b.log" 2>&1
  local rc=$?
  say "--- cadmate rollout: exit $rc"
  [ $rc -eq 0 ] || STATUS=1
  grep -E 'rollout: (model loaded|[0-9]+ conversations|time split|after batch|scoring)|score:' "$OUT/rollout4b.log" | tee -a "$LOG"
  # RO_BENCH_ROLLOUTS (default 64 x 8): fewer when the GT-like sweeps would outrun the stage's
  # timeout (contact poses: ~7 ms each on a CPU core); the report gives seconds a rollout.
  local nb=${RO_BENCH_ROLLOUTS:-$(( ${RO_ASSEMBLIES:-64} * 8 ))}
  say "--- cadmate bench --workload reward on the same assemblies, $nb rollouts around the GT (cuda)"
  timeout "${RO_BENCH_TIMEOUT:-150}" "$BIN/cadmate" --log-level warn bench --workload reward --dataset "$W/ds" \
    --rollouts "$nb" --device cuda --repeats 1 --warmup 0 > "$OUT/rollout4b_sweep.json" 2>> "$LOG" || STATUS=1
  cut -c1-600 "$OUT/rollout4b_sweep.json" | tee -a "$LOG"
  python3 - "$OUT/rollout4b.log" "$OUT/rollout4b_sweep.json" "$rc" >> "$FIG_LINES" <<'PY'
import json, re, sys
log = open(sys.argv[1], errors="replace").read()
fig = {"rollout4b_exit": int(sys.argv[3])}
m = re.search(r"rollout: (\d+) conversations, (\d+) turns, (\d+) new tokens \((\d+) input\) in ([\d.]+) s: ([\d.]+) turns/s, ([\d.]+) tokens/s", log)
if m:
    for k, v in zip(["conversations", "turns", "new_tokens", "input_tokens", "seconds", "turns_per_s", "tokens_per_s"], m.groups()):
        fig["rollout4b_" + k] = float(v)
m = re.search(r"time split: model ([\d.]+) s, inputs \(rendering \+ prompt text\) ([\d.]+) s, encoding \(tokenizer \+ vision encoder\) ([\d.]+) s, engine \(parse \+ execute\) ([\d.]+) s", log)
if m:
    for k, v in zip(["model_s", "inputs_s", "encode_s", "engine_s"], m.groups()):
        fig["rollout4b_" + k] = float(v)
# The running totals of the last batch that ended (all a run stopped by the timeout leaves).
after = re.findall(r"after batch (\d+)/(\d+): (\d+) conversations, (\d+) turns, (\d+) new tokens in ([\d.]+) s; time split so far: model ([\d.]+) s, inputs ([\d.]+) s, encoding ([\d.]+) s, engine ([\d.]+) s", log)
if after:
    keys = ["batch", "batches", "conversations", "turns", "new_tokens", "seconds", "model_s", "inputs_s", "encode_s", "engine_s"]
    fig["rollout4b_after_last_batch"] = dict(zip(keys, map(float, after[-1])))
m = re.search(r"rollout: scoring \(parse \+ execute \+ sweeps when collisions are on\) ([\d.]+) s", log)
if m:
    fig["rollout4b_scoring_s"] = float(m.group(1))
try:
    b = json.loads(open(sys.argv[2]).read().strip().splitlines()[-1])
    fig["rollout4b_gt_reward_bench"] = b
except Exception as e:
    fig["rollout4b_gt_reward_bench_error"] = str(e)
print(json.dumps(fig))
PY
  rm -rf "$W"
}

# Issue 5's throughput: `cadmate bench --workload reward` of 10-part synthetic assemblies,
# ~2k triangles a part, rollouts around the GT, on the GPU (two runs: the first builds and
# uploads the geometry, the second is the cached steady state), with identical moves swept
# once and, up to TP_OFF_MAX rollouts, without; then the CPU's cores on TP_CPU_ROLLOUTS of the
# same kind. Sizes (TP_SIZES) grow only while the last run, scaled to the next size, fits
# TP_TIMEOUT, so a slow sweep cannot eat the call. The JSON's "split" gives the time split.
stage_throughput() {
  local J="$OUT/throughput.jsonl" base="--parts 10-10 --triangles 2000 --seed 1 --eps 0.01"
  : > "$J"
  local n last_n=0 last_s=0
  for n in ${TP_SIZES:-256 1024 4096}; do
    if [ "$last_n" -gt 0 ] && [ $(( last_s * n / last_n )) -ge "${TP_TIMEOUT:-120}" ]; then
      say "--- $n rollouts skipped: $last_n took $last_s s"
      break
    fi
    local reuses="true"
    [ "$n" -le "${TP_OFF_MAX:-1024}" ] && reuses="true false"
    for reuse in $reuses; do
      say "--- cadmate bench --workload reward --rollouts $n --device cuda --move-reuse $reuse"
      local t0=$(date +%s)
      timeout "${TP_TIMEOUT:-120}" "$BIN/cadmate" --log-level info bench --workload reward --rollouts "$n" $base \
        --repeats 2 --warmup 0 --device cuda --move-reuse "$reuse" > "$OUT/tp.json" 2> "$OUT/tp.err"
      local rc=$?
      local wall=$(( $(date +%s) - t0 ))
      grep -E "gpu sweep" "$OUT/tp.err" | tail -2 | cut -c1-400 | tee -a "$LOG"
      say "--- exit $rc after $wall s"
      [ $rc -eq 0 ] || { STATUS=1; tail -5 "$OUT/tp.err" >> "$LOG"; break 2; }
      python3 - "$OUT/tp.json" "$OUT/tp.err" "$n" "$reuse" "$wall" >> "$J" <<'PY'
import json, sys
b = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
b["gpu_log"] = [l.strip()[-420:] for l in open(sys.argv[2], errors="replace") if "gpu sweep" in l][-2:]
b["tp_rollouts"], b["tp_move_reuse"], b["tp_wall_s"] = int(sys.argv[3]), sys.argv[4], int(sys.argv[5])
print(json.dumps(b))
PY
      tail -1 "$J" | cut -c1-700 | tee -a "$LOG"
      [ "$reuse" = true ] && last_n=$n last_s=$wall
    done
  done
  rm -f "$OUT/tp.json" "$OUT/tp.err"
  local c=${TP_CPU_ROLLOUTS:-256}
  say "--- cadmate bench --workload reward --rollouts $c --device cpu (all cores)"
  timeout "${TP_CPU_TIMEOUT:-150}" "$BIN/cadmate" --log-level warn bench --workload reward --rollouts "$c" $base \
    --repeats 2 --warmup 0 --device cpu 2>> "$LOG" | tail -1 >> "$J" || STATUS=1
  tail -1 "$J" | cut -c1-700 | tee -a "$LOG"
  python3 - "$J" >> "$FIG_LINES" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
print(json.dumps({"throughput": rows}))
PY
}

stages=("$@")
[ ${#stages[@]} -eq 0 ] && stages=(all)
[ "${stages[0]}" = all ] && stages=(env tests sanitize bench eval sweep reward)
for s in "${stages[@]}"; do
  if ! declare -F "stage_$s" >/dev/null; then echo "device-check: unknown stage '$s'" >&2; exit 2; fi
done
for s in "${stages[@]}"; do say "=== stage $s"; "stage_$s"; done

python3 - "$FIG_LINES" > "$OUT/figures.json" <<'PY'
import json, sys
fig = {}
for line in open(sys.argv[1]):
    line = line.strip()
    if line.startswith("{"):
        try:
            fig.update(json.loads(line))
        except ValueError:
            pass
print(json.dumps(fig, indent=1))
PY
cat "$OUT/figures.json"
rm -rf "$D" "$FIG_LINES"
exit $STATUS
