#!/usr/bin/env bash
# Which glibc package.sh links the Linux binaries against, and why: glibc 2.17 when
# cargo-zigbuild and a zig it can use are installed, otherwise this host's glibc.
# Sourced by package.sh (function linux_target); run alone, it prints its one line, e.g.
#   glibc 2.17 (cargo-zigbuild, zig 0.13.0 from python3 -m ziglang)
#   glibc 2.36, this host's (cargo-zigbuild not found: scripts/setup.sh installs it)
# The first two words are what package.sh targets; tests/python/test_platforms.py reads them.
#
# It looks where the tools look: cargo finds cargo-zigbuild on PATH and in $CARGO_HOME/bin;
# cargo-zigbuild finds zig as `python3 -m ziglang` (the venv's first: package.sh puts
# .venv/bin on PATH), then as `zig`, or where CARGO_ZIGBUILD_PYTHON_PATH and
# CARGO_ZIGBUILD_ZIG_PATH point.

# zig as cargo-zigbuild will find it, with PATH as package.sh sets it for the build.
zig_found() {
  local py="${CARGO_ZIGBUILD_PYTHON_PATH:-python3}" zig="${CARGO_ZIGBUILD_ZIG_PATH:-zig}" v
  if v="$("$py" -m ziglang version 2>/dev/null)" && [ -n "$v" ]; then
    echo "zig $v from $py -m ziglang"
  elif v="$("$zig" version 2>/dev/null)" && [ -n "$v" ]; then
    echo "zig $v from $(command -v "$zig")"
  else
    return 1
  fi
}

host_glibc() {
  local v
  v="$(getconf GNU_LIBC_VERSION 2>/dev/null)" && [ "${v%% *}" = glibc ] && { echo "${v#glibc }"; return; }
  echo "unknown"
}

# One line: "glibc VERSION ..." (see above). Exit status 0 for 2.17, 1 for the host's.
linux_target() {
  local root zig
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  if [ "$(uname -s)-$(uname -m)" != "Linux-x86_64" ]; then
    echo "glibc none, not a Linux x86_64 host ($(uname -s) $(uname -m)): native binaries"
    return 1
  fi
  if ! cargo --list 2>/dev/null | grep -qE '^[[:space:]]+zigbuild([[:space:]]|$)'; then
    echo "glibc $(host_glibc), this host's (cargo-zigbuild not found: scripts/setup.sh installs it)"
    return 1
  fi
  if ! zig="$(PATH="$root/.venv/bin:$PATH" zig_found)"; then
    echo "glibc $(host_glibc), this host's (cargo-zigbuild found, zig not: pip install ziglang, e.g. into .venv)"
    return 1
  fi
  echo "glibc 2.17 (cargo-zigbuild, $zig)"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  linux_target || true
fi
