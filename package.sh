#!/usr/bin/env bash
# Builds the FMUs into dist/: release build of each model's cdylib, then its packaging
# binary writes modelDescription.xml and documentation from the Rust declaration and zips
# them with the binary. Deterministic: two runs give the same bytes.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

cargo build --release --locked -p plant -p controller -p runner --features plant/packaging,controller/packaging
mkdir -p dist
target/release/package-plant target/release/libcrane_plant.so dist/CranePlant.fmu
target/release/package-controller target/release/libcrane_controller.so dist/CraneController.fmu
target/release/cosim --osp dist/OspSystemStructure.xml
# The C header of the controller's native API (for PLC runtimes).
command -v cbindgen >/dev/null 2>&1 || cargo install cbindgen --locked --version 0.29.4
cbindgen -q --config controller/cbindgen.toml --crate controller --output dist/include/crane_controller.h
# The native C API as static and shared library (separate build: the FMU binary exports only fmi2*).
cargo build --release --locked -p controller --features controller/c-api --target-dir target/capi-release
mkdir -p dist/lib
cp target/capi-release/release/libcrane_controller.a target/capi-release/release/libcrane_controller.so dist/lib/
# Both models in one static archive (prefixed FMI functions + the native API, one Rust
# runtime) for C programs that link plant and controller together; bundle/ is its own
# workspace so that these features never reach the FMU builds above.
cargo build --release --locked --manifest-path bundle/Cargo.toml --target-dir target/bundle
cp target/bundle/release/libcrane_bundle.a dist/lib/
echo "package.sh: wrote dist/CranePlant.fmu dist/CraneController.fmu dist/OspSystemStructure.xml dist/include/ dist/lib/"
