#!/usr/bin/env bash
# Runs every test: installs what they need (scripts/setup.sh), packages the FMUs, then the
# Rust tests (unit, FMI layer, FMU integration through the fmi crate) and the Python tests
# (fmpy, schema, independent reference integration).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

scripts/setup.sh
# The tree stays formatted (rustfmt.toml) and lint-free, here and in bundle/ (its own workspace).
cargo fmt --all --check
(cd bundle && cargo fmt --all --check)
cargo clippy --workspace --all-targets --locked -- -D warnings
(cd bundle && cargo clippy --all-targets --locked -- -D warnings)
# The main job needs the Rust toolchain alone: nothing that runs bindgen (libclang) or
# compiles C in the tree of what run.sh builds. The same check finds bindgen in the tests'
# tree (the fmi crate), so it can fail.
main_job_tree() { cargo tree --locked -e normal,build --prefix none "$@" | sed 's/ .*//' | sort -u; }
if main_job_tree -p plant -p controller -p runner --features plant/packaging,controller/packaging | grep -xE 'bindgen|clang-sys|cc'; then
  echo "test.sh: the main job's dependency tree needs bindgen/libclang or a C compiler (above)" >&2
  exit 1
fi
main_job_tree -p fmu-tests | grep -x bindgen >/dev/null || { echo "test.sh: the dependency-tree check does not see bindgen" >&2; exit 1; }
# Every shipped Linux binary for glibc 2.17 (tests/python/test_platforms.py checks them).
CRANE_GLIBC_2_17=1 ./package.sh
# The same models with the test-only panic hook, for the conformance tests (never packaged).
cargo build --locked -p plant -p controller --features fmu/test-hooks --target-dir target/hooks
# The same for FMI 3.0 (tests/python/test_fmi3_panic.py).
cargo build --locked -p plant -p controller --features fmu/test-hooks,plant/fmi3,controller/fmi3 --target-dir target/hooks3
# The same models with prefixed FMI names (FMI2_FUNCTION_PREFIX) as shared libraries: the C
# tests check that they export only the prefixed names.
cargo build --locked -p plant -p controller --features plant/fmi-prefix,controller/fmi-prefix --target-dir target/prefixed
cargo test --workspace --locked
.venv/bin/python -m pytest tests/python -q
