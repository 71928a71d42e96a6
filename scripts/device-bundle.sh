#!/usr/bin/env bash
# Builds the device machine's binaries HERE (docs/gpu.md) and packs them into .device/ for
# the device call to carry (`carry: [".device"]`): CUDA on, rendering off (no Mesa there),
# Release, in build-device/. The device machine has nvcc and cmake but none of Debian's
# -dev packages, so the engine is built here and its shared libraries travel with it:
# every library ldd names except the C/C++ runtime (glibc, libstdc++, libgcc_s, libm),
# which the device machine has; a copy of libstdc++/libgcc_s goes in lib/compat in case its
# are older. Everything is one xz-compressed tarball (libembree3 alone is 43 MB raw; the
# whole call may carry 64 MiB).
#   scripts/device-bundle.sh            # build and pack
#   JOBS=2 scripts/device-bundle.sh     # parallel build jobs (default 2: shared machine)
#   RENDER=1 scripts/device-bundle.sh   # with rendering (OSMesa, llvmpipe + LLVM carried): `cadmate`,
#                                       # cadmate_tests and the model benches, into .device-render/ (carry
#                                       # that instead: the two bundles do not fit one call together),
#                                       # for vision-mode `cadmate rollout` and the VL GPU tests in one call
#                                       # (and sweep_gpu_check: the sweep stage's synthetic parity; the real
#                                       # data does not fit beside it)
# In the rendering bundle libicudata (31 MB, 7.5 MB packed) is replaced by a stub holding only
# its one symbol: LLVM needs libxml2, which needs ICU's common library, which needs the data
# library to load; llvmpipe never converts text, so the data are never read (checked here:
# rendering with the stub gives the same image, scripts/check-icu-stub.sh). That keeps the
# bundle plus the tree under the 64 MiB a call carries.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
RENDER=${RENDER:-0}
if [ "$RENDER" = 1 ]; then
  B=build-device-render OUTDIR=.device-render RENDER_FLAG=ON XZ_LEVEL=-9 LIMIT_MIB=56
  TARGETS=${TARGETS:-cadmate cadmate_tests bench_qwen3_gpu bench_vision_gpu bench_chamfer_gpu sweep_gpu_check}
else
  B=build-device OUTDIR=.device RENDER_FLAG=OFF XZ_LEVEL=-6 LIMIT_MIB=48
fi

[ -x /usr/local/cuda/bin/nvcc ] || { echo "device-bundle: no nvcc at /usr/local/cuda/bin" >&2; exit 1; }
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCADMATE_CUDA=ON -DCADMATE_RENDER=$RENDER_FLAG \
  -DCADMATE_TESTS=ON -DCADMATE_BENCH=ON -DCADMATE_FUZZ=OFF >/dev/null
# (Through a file: grep -q closing the pipe early would fail the pipeline under pipefail.)
ninja -C "$B" -t targets all > "$B/targets.txt"
grep -q '^libcadmate_cuda.a' "$B/targets.txt" ||
  { echo "device-bundle: CUDA was not enabled in $B (see its CMake output)" >&2; exit 1; }
# TARGETS="cadmate cadmate_tests ..." builds only those (a loaded build machine).
cmake --build "$B" -j"$JOBS" ${TARGETS:+--target $TARGETS}

# (A worktree's .git is a file: the exclude list lives in the common git directory.)
exclude="$(git rev-parse --git-common-dir)/info/exclude"
mkdir -p "$(dirname "$exclude")"
grep -qxF "/$OUTDIR/" "$exclude" 2>/dev/null || echo "/$OUTDIR/" >> "$exclude"
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/bin" "$stage/lib/compat"
bins=("$B/cadmate")
if [ "$RENDER" = 1 ]; then
  for f in "$B"/cadmate_tests "$B"/bench_qwen3_gpu "$B"/bench_vision_gpu "$B"/bench_chamfer_gpu "$B"/sweep_gpu_check; do
    [ -x "$f" ] && [ -f "$f" ] && bins+=("$f")
  done
else
  bins+=("$B/cadmate_tests")
  for f in "$B"/bench_*; do [ -x "$f" ] && [ -f "$f" ] && bins+=("$f"); done
  for f in "$B"/sweep_*_check "$B"/rollouts_around_gt; do [ -x "$f" ] && [ -f "$f" ] && bins+=("$f"); done
fi
for f in "${bins[@]}"; do
  cp "$f" "$stage/bin/"
  strip --strip-unneeded "$stage/bin/$(basename "$f")"
done
# Shared libraries, resolved by the loader here, minus the runtime the device machine has.
# cuBLAS (hundreds of MB) stays behind too: the device machine has CUDA 13's in /usr/local/cuda.
system_re='/(ld-linux[^/]*|libc|libm|libmvec|libpthread|libdl|librt|libutil|libresolv|libstdc\+\+|libgcc_s|libcublas|libcublasLt)\.so'
for f in "${bins[@]}"; do ldd "$f"; done | awk '/=> \// {print $3}' | sort -u | while read -r lib; do
  if [[ "$lib" =~ $system_re ]]; then continue; fi
  cp -L "$lib" "$stage/lib/"
done
if [ "$RENDER" = 1 ] && [ -f "$stage/lib/libicudata.so.72" ]; then
  scripts/make-icu-stub.sh "$stage/lib/libicudata.so.72"
fi
for lib in libstdc++.so.6 libgcc_s.so.1; do
  # (awk exits at the first match: ldconfig's SIGPIPE must not fail the script.)
  p=$(ldconfig -p | awk -v l="$lib" '$1 == l && /x86-64/ {print $NF; exit}') || true
  [ -n "$p" ] && cp -L "$p" "$stage/lib/compat/"
done
git rev-parse HEAD > "$stage/COMMIT" 2>/dev/null || true
git status --short > "$stage/DIRTY" 2>/dev/null || true
ls -l "$stage/bin" "$stage/lib" "$stage/lib/compat" > "$stage/MANIFEST"

# Packed inside the (ignored) build folder and moved into place at the end, so a device
# call that carries $OUTDIR while this runs still gets the previous, whole bundle.
packing="$B/bundle-packing"
rm -rf "$packing"
mkdir -p "$packing"
tar -C "$stage" -cf - . | xz -T"$JOBS" "$XZ_LEVEL" > "$packing/bundle.tar.xz"
size=$(stat -c %s "$packing/bundle.tar.xz")
cp "$stage/MANIFEST" "$packing/MANIFEST"
# The real data (../shared/data/real) for the GPU tests and the sweep stage, which
# device-check.sh unpacks from .device/real.tar.xz: packed with the plain bundle.
if [ "$OUTDIR" = .device ] && [ -d ../shared/data/real ]; then
  tar -C ../shared/data/real -cf - . | xz -T"$JOBS" -6 > "$packing/real.tar.xz"
  echo "device-bundle: $OUTDIR/real.tar.xz $(( $(stat -c %s "$packing/real.tar.xz") / 1024 / 1024 )) MiB"
fi
rm -rf "$OUTDIR"
mv "$packing" "$OUTDIR"
echo "device-bundle: $OUTDIR/bundle.tar.xz $((size / 1024 / 1024)) MiB ($size bytes):"
cat "$stage/MANIFEST"
if [ "$size" -gt $((LIMIT_MIB * 1024 * 1024)) ]; then
  echo "device-bundle: the bundle is over $LIMIT_MIB MiB: with the working tree it may pass the 64 MiB a call carries" >&2
  exit 1
fi
