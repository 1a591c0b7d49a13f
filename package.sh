#!/usr/bin/env bash
# Builds the FMUs into dist/: release build of each model's cdylib, then its packaging
# binary writes modelDescription.xml and documentation from the Rust declaration and zips
# them with the binary. Deterministic: two runs give the same bytes.
#
#   ./package.sh          everything: FMUs, dist/OspSystemStructure.xml, dist/Crane.ssp (and
#                         dist/CraneHoist.ssp, the hoisting one),
#                         the C header and the C libraries (dist/include, dist/lib), the
#                         FMI cross-check tree (dist/cross-check, when .venv has fmpy)
#   ./package.sh --fmus   only what the main job (run.sh) needs: the FMUs, the runner and the
#                         system structures; needs nothing but the Rust toolchain
#
# Linux binaries (FMUs, dist/lib) are linked against glibc 2.17 with cargo-zigbuild (target
# x86_64-unknown-linux-gnu.2.17) whenever cargo-zigbuild and zig are installed, wherever
# cargo and cargo-zigbuild look for them (scripts/linux-target.sh; scripts/setup.sh installs
# both; CRANE_GLIBC_2_17=1 makes them mandatory, as test.sh does); otherwise they are built
# for the host's glibc. The first line printed says which. Binaries for other platforms go
# into the same FMUs when they exist: CRANE_EXTRA_BINARIES="win64=path/CranePlant.dll
# darwin64=..." (see README).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
# shellcheck source=scripts/versions.sh
source scripts/versions.sh

fmus_only=0
case "${1:-}" in
  --fmus) fmus_only=1 ;;
  "") ;;
  *) echo "usage: ./package.sh [--fmus]" >&2; exit 2 ;;
esac

# shellcheck source=scripts/linux-target.sh
source scripts/linux-target.sh
triple=x86_64-unknown-linux-gnu
if target_line="$(linux_target)"; then
  build=(env "PATH=$PWD/.venv/bin:$PATH" cargo zigbuild --target "$triple.2.17")
  out() { echo "$1/$triple/release"; }
elif [ "${CRANE_GLIBC_2_17:-0}" = 1 ]; then
  echo "package.sh: CRANE_GLIBC_2_17=1 but the binaries would be for $target_line; run scripts/setup.sh" >&2
  exit 1
else
  build=(cargo build)
  out() { echo "$1/release"; }
fi
echo "package.sh: Linux binaries for $target_line"

# The host tools (packaging binaries, the runner) natively; the model libraries for the target.
cargo build --release --locked -p plant -p controller -p runner --features plant/packaging,controller/packaging --bins
"${build[@]}" --release --locked -p plant -p controller --lib
lib_dir="$(out target)"
mkdir -p dist
extra_plant=() extra_controller=()
for b in ${CRANE_EXTRA_BINARIES:-}; do
  case "$b" in
    *CranePlant*) extra_plant+=(--binary "$b") ;;
    *CraneController*) extra_controller+=(--binary "$b") ;;
    *) echo "package.sh: CRANE_EXTRA_BINARIES entry $b names neither CranePlant nor CraneController" >&2; exit 2 ;;
  esac
done
target/release/package-plant --binary "linux64=$lib_dir/libcrane_plant.so" "${extra_plant[@]}" dist/CranePlant.fmu
target/release/package-controller --binary "linux64=$lib_dir/libcrane_controller.so" "${extra_controller[@]}" dist/CraneController.fmu
# FMI 3.0 archives (dist/fmi3/): the same models built with the fmi3* exports, a library of
# its own so that the FMI 2.0 one stays as it is.
"${build[@]}" --release --locked -p plant -p controller --lib --features plant/fmi3,controller/fmi3 --target-dir target/fmi3
fmi3_dir="$(out target/fmi3)"
target/release/package-plant --fmi3 --binary "linux64=$fmi3_dir/libcrane_plant.so" dist/fmi3/CranePlant.fmu
target/release/package-controller --fmi3 --binary "linux64=$fmi3_dir/libcrane_controller.so" dist/fmi3/CraneController.fmu
target/release/cosim --osp dist/OspSystemStructure.xml
target/release/cosim --ssp dist/Crane.ssp
# The hoisting system (the work cycle's parameters; the hoist's torque and rope speed wired).
target/release/cosim --ssp dist/CraneHoist.ssp --scenarios scenarios/hoist hoist-work-cycle
# What the binaries in dist/ were built for (tests/python/test_platforms.py compares).
echo "$target_line" >target/package-linux-target
if [ "$fmus_only" = 1 ]; then
  echo "package.sh: wrote dist/CranePlant.fmu dist/CraneController.fmu dist/fmi3/ dist/OspSystemStructure.xml dist/Crane.ssp dist/CraneHoist.ssp"
  exit 0
fi

# The C header of the controller's native API (for PLC runtimes).
cargo_tool cbindgen cbindgen "$CBINDGEN_VERSION"
cbindgen -q --config controller/cbindgen.toml --crate controller --output dist/include/crane_controller.h
# The native C API as static and shared library (separate build: the FMU binary exports only fmi2*).
"${build[@]}" --release --locked -p controller --features controller/c-api --target-dir target/capi-release --lib
mkdir -p dist/lib
cp "$(out target/capi-release)/libcrane_controller.a" "$(out target/capi-release)/libcrane_controller.so" dist/lib/
# Both models in one static archive (prefixed FMI functions + the native API, one Rust
# runtime) for C programs that link plant and controller together; bundle/ is its own
# workspace so that these features never reach the FMU builds above.
"${build[@]}" --release --locked --manifest-path bundle/Cargo.toml --target-dir target/bundle
cp "$(out target/bundle)/libcrane_bundle.a" dist/lib/
# Every FMU and interface in the FMI cross-check repository's layout, with inputs and
# references computed by the FMUs themselves (fmpy from the venv scripts/setup.sh makes).
cross_check=""
if [[ -x .venv/bin/python ]]; then
  .venv/bin/python scripts/cross_check.py
  cross_check=" dist/cross-check/"
else
  echo "package.sh: dist/cross-check/ not written: it needs fmpy in .venv (scripts/setup.sh makes it)" >&2
fi
echo "package.sh: wrote dist/CranePlant.fmu dist/CraneController.fmu dist/fmi3/ dist/OspSystemStructure.xml dist/Crane.ssp dist/CraneHoist.ssp dist/include/ dist/lib/${cross_check}"
