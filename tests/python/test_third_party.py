"""Third-party checks of both FMUs: fmu-manipulation-toolbox's conformity check, a libcosim
load-and-run of each FMU alone, and valgrind memcheck of a closed-loop run through the
FMUs' C ABI."""
import re
import shutil
import subprocess

import pytest
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimSlave import CosimLocalSlave

from conftest import ROOT, dist_fmu

log_output_level(CosimLogLevel.WARNING)
MODELS = ["CranePlant", "CraneController"]


@pytest.mark.parametrize("model", MODELS)
def test_fmutool_check_finds_nothing(model):
    r = subprocess.run([str(ROOT / ".venv" / "bin" / "fmutool"), "-input", dist_fmu(model), "-check"],
                       capture_output=True, text=True)
    text = r.stdout + r.stderr
    assert r.returncode == 0, text
    assert "seems to be compliant with FMI-2.0" in text, text
    assert "No semantic error" in text, text
    assert "ERROR" not in text, text


@pytest.mark.parametrize("model", MODELS)
def test_libcosim_loads_and_runs_each_fmu(model):
    ex = CosimExecution.from_step_size(step_size=1_000_000)  # 1 ms in nanoseconds
    index = ex.add_local_slave(CosimLocalSlave(fmu_path=dist_fmu(model), instance_name=model.lower()))
    assert index >= 0
    assert ex.simulate_until(2_000_000_000)
    assert ex.status().current_time == 2_000_000_000


@pytest.mark.parametrize("fmi", ["2", "3", "3se"])
def test_valgrind_memcheck_of_a_closed_loop_run(tmp_path, fmi):
    """The runner's closed loop under memcheck through each boundary: FMI 2.0, the FMI 3.0
    Co-Simulation pair, and the controller as FMI 3.0 Scheduled Execution."""
    scen = tmp_path / "scen"
    (scen / "variants").mkdir(parents=True)
    shutil.copy(ROOT / "scenarios" / "variants" / "mismatch.toml", scen / "variants")
    text = (ROOT / "scenarios" / "fig8.toml").read_text()
    text = re.sub(r"^duration = .*$", 'duration = 1.5\nvariants = ["mismatch"]', text, count=1, flags=re.M).replace("t = 1.0", "t = 0.2")
    assert "duration = 1.5" in text
    (scen / "short.toml").write_text(text)
    r = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
                        str(ROOT / "target" / "release" / "cosim"), "short", "--fmi", fmi, "--scenarios", str(scen), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True)
    log = r.stderr
    assert r.returncode == 0, log[-3000:]
    assert "ERROR SUMMARY: 0 errors" in log, log[-3000:]
    assert "definitely lost: 0 bytes" in log or "All heap blocks were freed" in log, log[-3000:]
    assert "fig8 mismatch" in r.stdout, "the closed loop ran"
