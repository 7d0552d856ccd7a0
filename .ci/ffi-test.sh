#!/usr/bin/env bash
# The C ABI from C: builds the ffi crate, compiles crates/ffi/tests/c/test.c with cc against
# the shared and against the static library, and runs both on the shipped limits.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
cargo build --release -p joint-limits-ffi
out="$target/ffi-test"
mkdir -p "$out"
flags=(-std=c11 -O2 -Wall -Wextra -Werror -Icrates/ffi/include)
# Shared: the cdylib, found at run time through the rpath.
cc "${flags[@]}" crates/ffi/tests/c/test.c -L"$target/release" -ljoint_limits_ffi -lm \
  -Wl,-rpath,"$(cd "$target/release" && pwd)" -o "$out/test-shared"
# Static: the staticlib with what the Rust standard library needs.
cc "${flags[@]}" crates/ffi/tests/c/test.c "$target/release/libjoint_limits_ffi.a" -lm -lpthread -ldl \
  -o "$out/test-static"
"$out/test-shared" assets/h36m/paper
"$out/test-static" assets/h36m/paper
