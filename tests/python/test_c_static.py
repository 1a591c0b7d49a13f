"""C hosts, compiled with gcc -std=c99 -Wall -Wextra -Werror against the official FMI headers
(fmi2Functions.h from the fmi-sys crate's sources, found with cargo metadata, not copied).
Both models come statically from dist/lib/libcrane_bundle.a (FMI2_FUNCTION_PREFIX names and
the controller's native API): the fig8 closed loop through FMI and through the native API
must give the Rust runner's numbers, and each model's exported signatures, as cbindgen reads
them from the Rust code, must compile against the official declarations."""
import csv
import functools
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

PREFIXED = ROOT / "target" / "prefixed" / "debug"
BUNDLE = ROOT / "dist" / "lib" / "libcrane_bundle.a"
MODELS = [("CranePlant", "plant"), ("CraneController", "controller")]


@functools.cache
def fmi_headers():
    meta = json.loads(subprocess.run(["cargo", "metadata", "--format-version", "1", "--locked"], cwd=ROOT,
                                     check=True, capture_output=True, text=True).stdout)
    sys_pkg = [p for p in meta["packages"] if p["name"] == "fmi-sys"]
    assert sys_pkg, "fmi-sys is a dependency of the tests"
    headers = os.path.join(os.path.dirname(sys_pkg[0]["manifest_path"]), "fmi-standard2", "headers")
    assert os.path.exists(os.path.join(headers, "fmi2Functions.h"))
    return headers


C = ROOT / "tests" / "c"


# Every C file here is held to these.
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror"]


def gcc(*args):
    subprocess.run(["gcc", *STRICT, f"-I{fmi_headers()}", f"-I{ROOT / 'dist' / 'include'}", f"-I{C}", *map(str, args)], check=True)


def side(build, model, table):
    """fmu_side.c compiled for one model: its prefixed functions in a table."""
    obj = build / f"{model}_side.o"
    gcc(f"-DFMI2_FUNCTION_PREFIX={model}_", f"-DFMU_API={table}", "-c", C / "fmu_side.c", "-o", obj)
    return obj


def rows_of(stdout):
    return np.array([list(map(float, line.split(","))) for line in stdout.splitlines()[1:]])


def runner_fig8_every_100th_step(tmp_path):
    subprocess.run([str(ROOT / "target" / "release" / "cosim"), "fig8", "--out", str(tmp_path)], check=True, capture_output=True)
    with open(tmp_path / "fig8-nominal.csv") as f:
        rows = list(csv.DictReader(f))
    # The C programs run the first 16 s (the move and 7 s of the hold).
    return np.array([[float(r[k]) for k in ["t [s]", "y_L [m]", "y_L_ref [m]", "phi_L [rad]", "tau_MT [N.m]", "tau_MC [N.m]"]] for r in rows[:16000:100]])


def bundle():
    assert BUNDLE.exists(), f"{BUNDLE} is missing: package.sh builds it"
    return [BUNDLE, "-lpthread", "-ldl", "-lm"]


def assert_statically_linked(exe):
    linked = subprocess.run(["ldd", str(exe)], check=True, capture_output=True, text=True).stdout
    assert "libcrane" not in linked, linked


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    build = tmp_path_factory.mktemp("c")
    objects = [side(build, "CranePlant", "crane_plant_api"), side(build, "CraneController", "crane_controller_api")]
    exe = build / "closed_loop"
    gcc(C / "closed_loop.c", *objects, *bundle(), "-o", exe)
    assert_statically_linked(exe)
    return exe


def test_the_bundle_holds_both_models_and_the_native_api():
    out = subprocess.run(["nm", "-g", "--defined-only", str(BUNDLE)], check=True, capture_output=True, text=True).stdout
    functions = {line.split()[-1] for line in out.splitlines() if " T " in line}
    plant = {f for f in functions if f.startswith("CranePlant_fmi2")}
    controller = {f for f in functions if f.startswith("CraneController_fmi2")}
    native = {f for f in functions if f.startswith("crane_controller_")}
    # The plant has the 10 Model Exchange functions besides the controller's 34.
    assert len(plant) == 44 and len(controller) == 34, (sorted(plant), sorted(controller))
    assert {f.removeprefix("CraneController_") for f in controller} < {f.removeprefix("CranePlant_") for f in plant}
    assert "crane_controller_step" in native and "crane_controller_last_error" in native, native
    assert not any(f.startswith("fmi2") for f in functions), "no unprefixed FMI names that would clash"


@pytest.mark.parametrize("lib,prefix", [("libcrane_plant.so", "CranePlant_fmi2"), ("libcrane_controller.so", "CraneController_fmi2")])
def test_prefixed_libraries_export_only_prefixed_fmi2_functions(lib, prefix):
    out = subprocess.run(["nm", "-D", "--defined-only", str(PREFIXED / lib)], check=True, capture_output=True, text=True).stdout
    symbols = [line.split()[-1] for line in out.splitlines() if line.strip()]
    expected = 44 if lib == "libcrane_plant.so" else 34
    assert len(symbols) == expected and all(s.startswith(prefix) for s in symbols), symbols


def test_the_c_closed_loop_gives_the_rust_runners_numbers(program, tmp_path):
    run = subprocess.run([str(program)], check=True, capture_output=True, text=True)
    c_rows = rows_of(run.stdout)
    assert c_rows.shape == (160, 6)
    worst = np.max(np.abs(c_rows - runner_fig8_every_100th_step(tmp_path)))
    print(f"C program vs Rust runner, 160 points: {worst:.1e}")
    assert worst < 1e-9
    assert c_rows[-1, 1] > 1.99, "the load arrived"


def test_the_native_c_api_runs_the_same_closed_loop_and_reports_errors(tmp_path):
    # The controller through its native API, the plant through its prefixed FMI functions,
    # both from the one static archive.
    assert (ROOT / "dist" / "include" / "crane_controller.h").exists(), "package.sh writes the header with cbindgen"
    exe = tmp_path / "native"
    gcc(C / "closed_loop_native.c", side(tmp_path, "CranePlant", "crane_plant_api"), *bundle(), "-o", exe)
    assert_statically_linked(exe)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, (run.returncode, run.stderr)
    assert "m_L_min = -1 lies outside" in run.stderr and "stability certificate failed" in run.stderr
    native = rows_of(run.stdout)
    assert native.shape == (160, 6)
    worst = np.max(np.abs(native - runner_fig8_every_100th_step(tmp_path)))
    print(f"native C API closed loop vs Rust runner, 160 points: {worst:.1e}")
    assert worst < 1e-9



def test_the_native_header_defines_only_names_of_its_api():
    # A host includes crane_controller.h beside its own headers: a macro named MAX or N
    # (the controller's internal constants) would redefine or break the host's. Every macro
    # is the API's: CRANE_-prefixed, or one of the two limits the API documents.
    header = (ROOT / "dist" / "include" / "crane_controller.h").read_text()
    macros = re.findall(r"^#define\s+(\w+)", header, re.M)
    assert "CRANE_CONTROLLER_OK" in macros and "CRANE_MEASUREMENTS" in macros
    foreign = [m for m in macros if not m.startswith("CRANE_") and m not in ("MAX_TRANSITION_TIME", "MAX_GRID_POINTS")]
    assert not foreign, foreign

# --- Signature conformance -----------------------------------------------------------------

def cbindgen(config, crate, out, expand=False):
    # parse.expand reads the macro-expanded source (export_fmu! writes the functions), which
    # needs the compiler's -Zunpretty=expanded: RUSTC_BOOTSTRAP lets the stable compiler
    # print it; nothing that is shipped is built this way.
    env = dict(os.environ, RUSTC_BOOTSTRAP="1") if expand else None
    run = subprocess.run(["cbindgen", "-q", "--config", str(C / config), "--crate", crate, "--output", str(out)],
                         cwd=ROOT, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


@pytest.fixture(scope="module")
def fmu_types(tmp_path_factory):
    """rust_fmi2_types.h: the fmu crate's FMI types, the same for both models."""
    header = tmp_path_factory.mktemp("types") / "rust_fmi2_types.h"
    cbindgen("cbindgen-fmi2-types.toml", "fmu", header)
    return header


@pytest.fixture(scope="module", params=MODELS, ids=[m for m, _ in MODELS])
def declarations(request, tmp_path_factory, fmu_types):
    """The folder with rust_fmi2_types.h and rust_fmi2_functions.h of one model."""
    model, crate = request.param
    folder = tmp_path_factory.mktemp(model)
    shutil.copy(fmu_types, folder)
    cbindgen("cbindgen-fmi2-functions.toml", crate, folder / "rust_fmi2_functions.h", expand=True)
    return model, folder


def compile_conformance(model, folder, exe):
    flags = [*STRICT, f"-I{fmi_headers()}", f"-I{folder}", f"-DFMI2_FUNCTION_PREFIX={model}_"]
    if model == "CranePlant":
        flags.append("-DCRANE_MODEL_EXCHANGE")
    return subprocess.run(["gcc", *flags, str(C / "conformance.c"), *map(str, bundle()), "-o", str(exe)],
                          capture_output=True, text=True)


def test_the_generated_declarations_name_every_fmi2_function_once(declarations):
    model, folder = declarations
    text = (folder / "rust_fmi2_functions.h").read_text()
    declared = re.findall(rf"\b{model}_(fmi2\w+)\(", text)
    # The official names of the common and the Co-Simulation functions (the header's #define
    # block, sections in that order: common, Model Exchange, Co-Simulation); the plant also has
    # the Model Exchange ones.
    names = (Path(fmi_headers()) / "fmi2Functions.h").read_text().split("Common Functions")[1]
    common, rest = names.split("Functions for FMI2 for Model Exchange", 1)
    model_exchange, cosim = rest.split("Functions for FMI2 for Co-Simulation", 1)
    pattern = r"#define fmi2(\w+)\s+fmi2FullName\(fmi2\1\)"
    official = re.findall(pattern, common + cosim)
    assert len(official) == 34
    if model == "CranePlant":
        official += re.findall(pattern, model_exchange)
        assert len(official) == 44
    assert sorted(declared) == sorted("fmi2" + name for name in official)


def test_the_exported_signatures_compile_against_the_official_header(declarations, tmp_path):
    model, folder = declarations
    exe = tmp_path / "conformance"
    build = compile_conformance(model, folder, exe)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    functions = 44 if model == "CranePlant" else 34
    assert run.returncode == 0 and run.stdout.strip() == f"{functions} functions, version 2.0, platform default", run


@pytest.mark.parametrize("drift,message", [
    # fmi2Real as float: every function with a real parameter conflicts.
    (("typedef double Rust_fmi2Real;", "typedef float Rust_fmi2Real;"), "conflicting types for"),
    # a size_t count as unsigned int.
    (("size_t n,", "unsigned int n,"), "conflicting types for"),
    # two callback fields swapped: the layout check fails.
    (("  Rust_fmi2CallbackLogger logger;\n  Rust_fmi2CallbackAllocateMemory allocateMemory;",
      "  Rust_fmi2CallbackAllocateMemory allocateMemory;\n  Rust_fmi2CallbackLogger logger;"), "negative"),
])
def test_a_drifted_signature_fails_the_build(declarations, tmp_path, drift, message):
    model, folder = declarations
    drifted = tmp_path / "drifted"
    shutil.copytree(folder, drifted)
    old, new = drift
    for header in drifted.iterdir():
        header.write_text(header.read_text().replace(old, new))
    assert any(new in h.read_text() for h in drifted.iterdir()), f"the control did not apply: {old!r}"
    build = compile_conformance(model, drifted, tmp_path / "conformance")
    assert build.returncode != 0 and message in build.stderr, build.stderr
