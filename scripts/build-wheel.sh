#!/usr/bin/env bash
# Builds the msqs wheel for Linux x86-64, manylinux2014 (glibc 2.17), and prints its path last:
#   target/wheels/msqs-VERSION-py3-none-manylinux2014_x86_64.manylinux_2_17_x86_64.whl
# Run from the repository's root. It sets up .venv (scripts/venv.sh: maturin, ziglang,
# cargo-zigbuild, libclang for bindgen) and needs cargo (rustup) and a C compiler, as ./run-tests.
#
# maturin builds the msqs binary with cargo's `fmu` profile (stripped, LTO), linked by zig for
# glibc 2.17; the same cargo run builds the FMU's library (the cdylib), which the binary carries
# (build.rs) and writes into every FMU, and maturin packs the binary with python/msqs. The wheel
# needs no compiler at install or run time.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh
venv_bin="$PWD/.venv/bin"
target=x86_64-unknown-linux-gnu
profile=fmu
wheels=target/wheels
MSQS_COMMIT=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
export MSQS_COMMIT
# MSQS_FMU_LIBRARY would make the binary carry another library: this build carries its own.
unset MSQS_FMU_LIBRARY

# zig writes its include paths (which cargo-zigbuild hands to bindgen, for fmi-sys's build
# script) relative to the working directory when zig lies below it (.venv/...), and the build
# script runs elsewhere: run maturin from a folder other than the root.
rm -f "$wheels"/msqs-*.whl
(
    cd fmu-build
    PATH="$venv_bin:$PATH" maturin build --manifest-path ../Cargo.toml --profile "$profile" \
        --zig --target "$target" --compatibility manylinux2014 --out "../$wheels" >&2
)
library="target/$target/$profile/deps/libmsqs.so"
shopt -s nullglob
built=("$wheels"/msqs-*.whl)
if [ "${#built[@]}" -ne 1 ]; then
    echo "build-wheel: expected one wheel in $wheels, found ${#built[@]}" >&2
    exit 1
fi
echo "build-wheel: $(du -k "${built[0]}" | cut -f1) kB; the binary carries $library" >&2
echo "${built[0]}"
