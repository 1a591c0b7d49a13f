#!/usr/bin/env bash
# Runs every test: installs what they need (scripts/setup.sh), packages the FMUs, then the
# Rust tests (unit, FMI layer, FMU integration through the fmi crate) and the Python tests
# (fmpy, schema, independent reference integration).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

scripts/setup.sh
./package.sh
# The same models with the test-only panic hook, for the conformance tests (never packaged).
cargo build --locked -p plant -p controller --features fmu/test-hooks --target-dir target/hooks
# The same models with prefixed FMI names (FMI2_FUNCTION_PREFIX) as shared libraries: the C
# tests check that they export only the prefixed names.
cargo build --locked -p plant -p controller --features plant/fmi-prefix,controller/fmi-prefix --target-dir target/prefixed
cargo test --workspace --locked
.venv/bin/python -m pytest tests/python -q
