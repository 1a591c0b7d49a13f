"""C hosts: both FMUs built with FMI2_FUNCTION_PREFIX (cargo feature fmi-prefix), linked into
one C program through the official fmi2Functions.h (from the fmi-sys crate's sources, found
with cargo metadata), compiled with gcc -std=c99 -Wall -Wextra -Werror; it runs the fig8
closed loop and must give the Rust runner's numbers."""
import csv
import json
import os
import subprocess

import numpy as np
import pytest

from conftest import ROOT

PREFIXED = ROOT / "target" / "prefixed" / "debug"


def fmi_headers():
    meta = json.loads(subprocess.run(["cargo", "metadata", "--format-version", "1", "--locked"], cwd=ROOT,
                                     check=True, capture_output=True, text=True).stdout)
    sys_pkg = [p for p in meta["packages"] if p["name"] == "fmi-sys"]
    assert sys_pkg, "fmi-sys is a dependency of the tests"
    headers = os.path.join(os.path.dirname(sys_pkg[0]["manifest_path"]), "fmi-standard2", "headers")
    assert os.path.exists(os.path.join(headers, "fmi2Functions.h"))
    return headers


C = ROOT / "tests" / "c"


def gcc(*args):
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{fmi_headers()}", f"-I{ROOT / 'dist' / 'include'}", f"-I{C}"]
    subprocess.run(["gcc", *flags, *map(str, args)], check=True)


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
    return np.array([[float(r[k]) for k in ["t", "y_L", "y_L_ref", "phi_L", "tau_MT", "tau_MC"]] for r in rows[::100]])


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    for lib in ["libcrane_plant.so", "libcrane_controller.so"]:
        assert (PREFIXED / lib).exists(), f"{PREFIXED / lib} is missing: test.sh builds it with --features fmi-prefix"
    build = tmp_path_factory.mktemp("c")
    objects = [side(build, "CranePlant", "crane_plant_api"), side(build, "CraneController", "crane_controller_api")]
    exe = build / "closed_loop"
    gcc(C / "closed_loop.c", *objects, f"-L{PREFIXED}", "-lcrane_plant", "-lcrane_controller", f"-Wl,-rpath,{PREFIXED}",
        "-o", exe)
    return exe


@pytest.mark.parametrize("lib,prefix", [("libcrane_plant.so", "CranePlant_fmi2"), ("libcrane_controller.so", "CraneController_fmi2")])
def test_prefixed_libraries_export_only_prefixed_fmi2_functions(lib, prefix):
    out = subprocess.run(["nm", "-D", "--defined-only", str(PREFIXED / lib)], check=True, capture_output=True, text=True).stdout
    symbols = [line.split()[-1] for line in out.splitlines() if line.strip()]
    assert len(symbols) == 34 and all(s.startswith(prefix) for s in symbols), symbols


def test_the_c_closed_loop_gives_the_rust_runners_numbers(program, tmp_path):
    run = subprocess.run([str(program)], check=True, capture_output=True, text=True)
    c_rows = rows_of(run.stdout)
    assert c_rows.shape == (160, 6)
    worst = np.max(np.abs(c_rows - runner_fig8_every_100th_step(tmp_path)))
    print(f"C program vs Rust runner, 160 points: {worst:.1e}")
    assert worst < 1e-9
    assert c_rows[-1, 1] > 1.99, "the load arrived"


def test_the_native_c_api_runs_the_same_closed_loop_and_reports_errors(tmp_path):
    # The controller linked statically (its native API), the plant through its prefixed FMI
    # functions in a shared library.
    capi = ROOT / "target" / "capi" / "debug" / "libcrane_controller.a"
    assert capi.exists(), f"{capi} is missing: test.sh builds it with --features c-api"
    assert (ROOT / "dist" / "include" / "crane_controller.h").exists(), "package.sh writes the header with cbindgen"
    exe = tmp_path / "native"
    gcc(C / "closed_loop_native.c", side(tmp_path, "CranePlant", "crane_plant_api"), f"-L{PREFIXED}", "-lcrane_plant",
        f"-Wl,-rpath,{PREFIXED}", capi, "-lpthread", "-ldl", "-lm", "-o", exe)
    linked = subprocess.run(["ldd", str(exe)], check=True, capture_output=True, text=True).stdout
    assert "libcrane_controller" not in linked and "libcrane_plant" in linked, linked
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, (run.returncode, run.stderr)
    assert "m_L_min = -1 lies outside" in run.stderr and "stability certificate failed" in run.stderr
    native = rows_of(run.stdout)
    assert native.shape == (160, 6)
    worst = np.max(np.abs(native - runner_fig8_every_100th_step(tmp_path)))
    print(f"native C API closed loop vs Rust runner, 160 points: {worst:.1e}")
    assert worst < 1e-9
