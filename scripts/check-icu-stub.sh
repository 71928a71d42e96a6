#!/usr/bin/env bash
# Shows that the ICU data stub of the rendering bundle (scripts/make-icu-stub.sh) changes
# nothing: renders one synthetic assembly with the system's libicudata and with the stub first
# on the loader's path, and compares every output file byte for byte.
#   scripts/check-icu-stub.sh [path/to/cadmate]   # a rendering build (default build/cadmate)
set -euo pipefail
cd "$(dirname "$0")/.."
CADMATE=${1:-build/cadmate}
ldd "$CADMATE" | grep -q libicudata ||
  { echo "check-icu-stub: $CADMATE does not load libicudata (not a rendering build?)" >&2; exit 1; }
w=$(mktemp -d)
trap 'rm -rf "$w"' EXIT
mkdir -p "$w/stub"
scripts/make-icu-stub.sh "$w/stub/libicudata.so.72"
"$CADMATE" synth --out "$w/data" --count 1 --seed 3 --parts 3-3 >/dev/null
id=$(head -1 "$w/data/manifest.jsonl" | sed -E 's/.*"id": *"([^"]+)".*/\1/')
args=(render --dataset "$w/data" --assembly "$id" --size 64 --supersample 1 --every 0)
"$CADMATE" "${args[@]}" --out "$w/system" >/dev/null
LD_LIBRARY_PATH="$w/stub${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" LD_DEBUG=libs "$CADMATE" "${args[@]}" --out "$w/stubbed" \
  >/dev/null 2> "$w/ld.log"
grep -q "$w/stub/libicudata.so.72" "$w/ld.log" || { echo "check-icu-stub: the stub was not loaded" >&2; exit 1; }
n=$(find "$w/system" -type f | wc -l)
[ "$n" -gt 0 ] || { echo "check-icu-stub: nothing rendered" >&2; exit 1; }
diff -r "$w/system" "$w/stubbed" >/dev/null || { echo "check-icu-stub: outputs differ with the stub" >&2; exit 1; }
echo "check-icu-stub: $n rendered files identical with the ICU data stub"
