#!/usr/bin/env bash
# Configures and builds the Release tree in ./build (pass extra CMake flags as arguments,
# e.g. -DCADMATE_CUDA=OFF).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build -j"$(nproc)"
