# Sourced by ./run-tests and ./demo: makes .venv (git-ignored) with the Python requirements of
# tests/python (fmpy, numpy, pytest, matplotlib) and tests/other_masters (libcosimpy, fmutool)
# if it is missing or the requirements changed since it was made; sets PY to its python.
venv_dir=.venv
stamp="$venv_dir/.requirements"
requirements=(tests/python/requirements.txt tests/other_masters/requirements.txt)
if [ ! -x "$venv_dir/bin/python" ] || ! cat "${requirements[@]}" | cmp -s - "$stamp"; then
    echo "setting up $venv_dir (python3 -m venv; pip install -r ${requirements[*]})" >&2
    python3 -m venv "$venv_dir"
    "$venv_dir/bin/python" -m pip install -q --disable-pip-version-check \
        -r tests/python/requirements.txt -r tests/other_masters/requirements.txt
    cat "${requirements[@]}" >"$stamp"
fi
PY="$venv_dir/bin/python"
