#!/usr/bin/env bash
# Writes a stand-in for ICU's data library (libicudata.so.72) to $1: a shared object with the
# same soname and its one exported symbol, icudt72_dat, as an empty table. The rendering
# bundle needs it only so the loader can resolve LLVM -> libxml2 -> libicuuc -> libicudata;
# nothing on the rendering path reads ICU data (scripts/check-icu-stub.sh shows the rendered
# image is byte-identical with the stub). Saves 7.5 MB of the 64 MiB a device call carries.
set -euo pipefail
out=$1
src=$(mktemp --suffix=.c)
trap 'rm -f "$src"' EXIT
# An ICU data header starts with its size and magic bytes; an all-zero table is not a valid
# one, so code that did open ICU data would get an error, not these bytes taken as data
# (the stub is not meant to be read at all: check-icu-stub.sh shows rendering never does).
echo '__attribute__((aligned(16))) const char icudt72_dat[64] = {0};' > "$src"
cc -shared -fPIC -O2 -Wl,-soname,libicudata.so.72 -o "$out" "$src"
