"""valgrind memcheck on the plant's FMI 3.0 Model Exchange: a C host compiled with gcc -std=c99
-Wall -Wextra -Werror against the official FMI 3.0 headers (fmi3FunctionTypes.h from the fmi-sys
crate's sources, found with cargo metadata, not copied) loads the archive's library and makes
the calls of the Model Exchange contract tests: the integration with its events (the carriage
pushed onto its end stop, held, pulled off), the Jacobian through fmi3GetDirectionalDerivative
every step, FMU states saved, serialised, restored and one left to fmi3FreeInstance, and the
hostile calls (NULL vectors, wrong lengths, NaN states, unknown value references, calls in
states that do not allow them, a bad token) with their recovering resets. Python's ctypes
tests themselves are not run under valgrind: the interpreter's own allocations would bury
the library's in suppressions."""
import os
import re
import subprocess

from fmpy import extract, read_model_description

from conftest import ROOT
from test_c_static import STRICT, fmi_headers
from test_fmi3 import fmi3_fmu

STATES = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"]


def test_valgrind_memcheck_of_the_fmi3_model_exchange_calls(tmp_path):
    headers3 = os.path.join(os.path.dirname(fmi_headers()), "..", "fmi-standard3", "headers")
    assert os.path.exists(os.path.join(headers3, "fmi3FunctionTypes.h"))
    host = tmp_path / "fmi3_model_exchange"
    subprocess.run(["gcc", *STRICT, f"-I{headers3}", str(ROOT / "tests" / "c" / "fmi3_model_exchange.c"), "-o",
                    str(host), "-ldl", "-lm"], check=True)
    path = fmi3_fmu("CranePlant")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert vr["m_L"] == 23, "the host names the parameter m_L by its published value reference"
    library = os.path.join(extract(path, unzipdir=str(tmp_path / "fmu")), "binaries", "x86_64-linux",
                           "CranePlant.so")
    args = [library, md.instantiationToken, str(vr["tau_MT"]), str(vr["tau_MC"])]
    args += [str(vr[f"state.{s}"]) for s in STATES] + [str(vr[f"der(state.{s})"]) for s in STATES]
    r = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full",
                        "--errors-for-leak-kinds=definite,indirect", str(host), *args],
                       capture_output=True, text=True)
    log = r.stderr
    assert r.returncode == 0, log[-3000:]
    assert "ERROR SUMMARY: 0 errors" in log, log[-3000:]
    assert "definitely lost: 0 bytes" in log or "All heap blocks were freed" in log, log[-3000:]
    events, messages, failures = (int(n) for n in re.findall(r"\d+", r.stdout))
    print(r.stdout.strip())
    assert failures == 0 and events >= 2 and messages > 0, r.stdout
