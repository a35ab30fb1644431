# Sourced by ./run-tests, ./demo and .ci/run (from the repository's root).
# 1. Makes .venv (git-ignored) with the Python requirements of tests/python (fmpy, numpy, pytest,
#    matplotlib), tests/other_masters (libcosimpy, fmutool), examples/requirements.txt (the
#    examples' packages) and the build
#    (scripts/requirements-build.txt: libclang, ziglang, cargo-zigbuild, maturin, auditwheel) if it is missing or the
#    requirements changed since it was made; sets PY to its python.
# 2. If the machine has no libclang of its own, points bindgen (fmi-sys's build script) at the
#    libclang.so of .venv's libclang wheel, with the C compiler's headers (the wheel has none of
#    clang's: stddef.h, ...): exports LIBCLANG_PATH and BINDGEN_EXTRA_CLANG_ARGS for the cargo
#    commands that follow. A LIBCLANG_PATH already set is left alone; MSQS_LIBCLANG=venv uses
#    .venv's even if the machine has one (.ci/run does, so that CI always proves this path).
venv_dir=.venv
stamp="$venv_dir/.requirements"
requirements=(tests/python/requirements.txt tests/other_masters/requirements.txt
    examples/requirements.txt scripts/requirements-build.txt)
if [ ! -x "$venv_dir/bin/python" ] || ! cat "${requirements[@]}" | cmp -s - "$stamp"; then
    echo "setting up $venv_dir (python3 -m venv; pip install -r ${requirements[*]})" >&2
    python3 -m venv "$venv_dir"
    "$venv_dir/bin/python" -m pip install -q --disable-pip-version-check \
        "${requirements[@]/#/--requirement=}"
    cat "${requirements[@]}" >"$stamp"
fi
PY="$venv_dir/bin/python"

# Whether clang-sys (bindgen's loader) would find a libclang on this machine: the places it
# searches on Linux (llvm-config's prefix, LD_LIBRARY_PATH, LIBRARY_PATH, /usr/local/llvm*/lib*,
# /usr/lib* and /usr/local/lib* two levels down) and its file names (libclang.so,
# libclang-14.so.1, ...; libclang-cpp is another library).
msqs_system_libclang() {
    local dirs=() prefix dir file
    if prefix=$(llvm-config --prefix 2>/dev/null); then
        dirs+=("$prefix/bin" "$prefix/lib" "$prefix/lib64")
    fi
    local IFS=:
    dirs+=(${LD_LIBRARY_PATH:-} ${LIBRARY_PATH:-})
    unset IFS
    dirs+=(/usr/local/llvm*/lib* /usr/local/lib*/*/* /usr/local/lib*/* /usr/local/lib*
        /usr/lib*/*/* /usr/lib*/* /usr/lib*)
    for dir in "${dirs[@]}"; do
        [ -d "$dir" ] || continue
        for file in "$dir"/libclang.so "$dir"/libclang.so.* "$dir"/libclang-*.so "$dir"/libclang-*.so.*; do
            case "$file" in */libclang-cpp*) continue ;; esac
            [ -e "$file" ] && return 0
        done
    done
    return 1
}

if [ -z "${LIBCLANG_PATH:-}" ] && { [ "${MSQS_LIBCLANG:-}" = venv ] || ! msqs_system_libclang; }; then
    if [ "${MSQS_LIBCLANG:-}" = venv ]; then msqs_why="MSQS_LIBCLANG=venv"; else msqs_why="no system libclang"; fi
    LIBCLANG_PATH=$("$PY" -c 'import clang, os; print(os.path.join(os.path.dirname(os.path.abspath(clang.__file__)), "native"))')
    export LIBCLANG_PATH
    msqs_stddef=$("${CC:-cc}" -print-file-name=include/stddef.h)
    if [ -f "$msqs_stddef" ]; then
        BINDGEN_EXTRA_CLANG_ARGS="${BINDGEN_EXTRA_CLANG_ARGS:+$BINDGEN_EXTRA_CLANG_ARGS }-I$(dirname "$msqs_stddef")"
        export BINDGEN_EXTRA_CLANG_ARGS
    else
        echo "scripts/venv.sh: ${CC:-cc} does not know stddef.h: bindgen may not find it" >&2
    fi
    echo "scripts/venv.sh: $msqs_why: bindgen uses .venv's libclang" \
        "(LIBCLANG_PATH=$LIBCLANG_PATH BINDGEN_EXTRA_CLANG_ARGS=${BINDGEN_EXTRA_CLANG_ARGS:-})" >&2
    unset msqs_stddef msqs_why
fi
