# The one place that pins the versions of the tools the scripts install with cargo
# (sourced by scripts/setup.sh and package.sh). Python packages: scripts/requirements.txt.
# shellcheck shell=bash
# cbindgen writes the C header of the controller's native API (package.sh, tests/python).
CBINDGEN_VERSION=0.29.4
# cargo-zigbuild links the shipped Linux binaries against glibc 2.17 (zig: ziglang in
# requirements.txt).
CARGO_ZIGBUILD_VERSION=0.24.1

# Installs a cargo tool at its pinned version unless that version is on PATH already.
# usage: cargo_tool BINARY CRATE VERSION
cargo_tool() {
  local bin=$1 crate=$2 version=$3
  if ! "$bin" --version 2>/dev/null | grep -qxF "$bin $version"; then
    echo "installing $crate $version with cargo" >&2
    cargo install "$crate" --locked --version "$version" >/dev/null
  fi
}
