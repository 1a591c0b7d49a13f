#!/usr/bin/env bash
# Installs what the tests and the shipping build need on a fresh machine of this project's
# kind (the main job, ./run.sh, needs only the Rust toolchain): libclang (bindgen inside the
# `fmi` crate, the tests' second importer), valgrind, cbindgen, cargo-zigbuild (with zig from
# the venv: Linux binaries for glibc 2.17), and a Python venv with the FMI tools (fmpy,
# libcosimpy, fmu-manipulation-toolbox), ziglang and numpy/scipy/sympy/matplotlib.
# Idempotent: a second run only checks.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=versions.sh
source "$root/scripts/versions.sh"

need_apt=()
# bindgen needs libclang.so; Debian ships it in libclang-dev (or a versioned libclang1-NN).
if ! compgen -G "/usr/lib/llvm-*/lib/libclang.so*" >/dev/null && ! compgen -G "/usr/lib/*/libclang-[0-9]*.so*" >/dev/null; then
  need_apt+=(libclang-dev)
fi
# valgrind for the memcheck test; nm (binutils) for the exported-symbol test.
command -v valgrind >/dev/null 2>&1 || need_apt+=(valgrind)
command -v nm >/dev/null 2>&1 || need_apt+=(binutils)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]} with apt-get" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

# rustfmt and clippy: test.sh checks the format and the lints first.
for component in rustfmt clippy; do
  if ! cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1; then
    echo "setup: adding the Rust component $component" >&2
    rustup component add "$component"
  fi
done

# cbindgen writes the C header of the controller's native API (package.sh).
cargo_tool cbindgen cbindgen "$CBINDGEN_VERSION"

# cargo-zigbuild links the shipped Linux binaries against glibc 2.17 (package.sh); zig
# itself comes from the venv (ziglang in requirements.txt).
cargo_tool cargo-zigbuild cargo-zigbuild "$CARGO_ZIGBUILD_VERSION"

venv="$root/.venv"
stamp="$venv/.requirements-installed"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if [ ! -f "$stamp" ] || ! cmp -s "$root/scripts/requirements.txt" "$stamp"; then
  "$venv/bin/python" -m pip install -q --upgrade pip
  "$venv/bin/python" -m pip install -q -r "$root/scripts/requirements.txt"
  cp "$root/scripts/requirements.txt" "$stamp"
fi
