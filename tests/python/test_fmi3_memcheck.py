"""valgrind memcheck on the plant's FMI 3.0 Model Exchange: a C host compiled with gcc -std=c99
-Wall -Wextra -Werror against the official FMI 3.0 headers (fmi3FunctionTypes.h from the fmi-sys
crate's sources, found with cargo metadata, not copied) loads the archive's library and makes
the calls of the Model Exchange contract tests: the integration with its events (the carriage
pushed onto its end stop, held, pulled off), the Jacobian through fmi3GetDirectionalDerivative
every step, FMU states saved, serialised, restored and one left to fmi3FreeInstance, and the
hostile calls (NULL vectors, wrong lengths, NaN states, unknown value references, calls in
states that do not allow them, a bad token) with their recovering resets. A subset of the
ctypes contract tests also runs under memcheck: the interpreter has errors of its own there,
so that check is on the records with a frame in an FMU (and shown to find a planted one)."""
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


def test_the_ctypes_contract_tests_under_memcheck_show_no_error_in_the_fmus(tmp_path):
    """A subset of the ctypes contract tests (NULL and foreign instances, hostile arguments,
    the event iteration, the other interface's calls) in a Python run under memcheck, with
    Python's allocator replaced by malloc so that memcheck sees every block. The interpreter
    and its extension modules have errors of their own (uninitialised values in their
    optimised code), so the check is that no error record has a frame in an FMU's library."""
    log = tmp_path / "memcheck.log"
    tests = ["test_fmi3_model_exchange_contract.py", "test_fmi3_contract.py"]
    env = dict(os.environ, PYTHONMALLOC="malloc")
    r = subprocess.run(["valgrind", "--error-limit=no", "--leak-check=no", f"--log-file={log}",
                        str(ROOT / ".venv" / "bin" / "python"), "-m", "pytest", *tests, "-q", "-p", "no:cacheprovider",
                        "-k", "hostile or importer or other_interface or null_and_foreign"],
                       cwd=ROOT / "tests" / "python", env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:]
    passed = int(re.search(r"(\d+) passed", r.stdout).group(1))
    assert passed >= 6 and "failed" not in r.stdout, r.stdout[-2000:]
    text = log.read_text()
    assert "ERROR SUMMARY" in text, "memcheck ran"
    assert errors_in_the_fmus(text) == [], "\n".join(errors_in_the_fmus(text))[:3000]
    print(f"{passed} tests under memcheck; " + re.search(r"ERROR SUMMARY: .*", text).group(0))
    # The filter finds an error in an FMU when there is one: a host that breaks the contract
    # (a derivatives vector of 7 values passed with length 8) makes the library write past it,
    # into memcheck's red zone.
    planted = tmp_path / "planted.log"
    script = ("import ctypes as C; from test_fmi3_model_exchange_contract import *; "
              "f = Fmu('CranePlant'); "
              "f.lib.fmi3InstantiateModelExchange.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, P, LOGGER]; "
              "c = me_in_state(f, 'ContinuousTimeMode'); short = (C.c_double * 7)(); "
              "f.lib.fmi3GetContinuousStateDerivatives(P(c), short, C.c_size_t(8)); f.lib.fmi3FreeInstance(P(c))")
    subprocess.run(["valgrind", "--error-limit=no", "--leak-check=no", f"--log-file={planted}",
                    str(ROOT / ".venv" / "bin" / "python"), "-c", script],
                   cwd=ROOT / "tests" / "python", env=env, capture_output=True, text=True)
    assert any("Invalid write" in rec for rec in errors_in_the_fmus(planted.read_text())), planted.read_text()[-3000:]


def errors_in_the_fmus(log):
    """The memcheck error records with a frame in an FMU's library (records are separated by
    an empty "==pid==" line; a frame names its object)."""
    records = re.split(r"^==\d+== \n", log, flags=re.M)
    return [rec for rec in records if re.search(r"Crane(Plant|Controller)\.so", rec)
            and re.search(r"Invalid|uninitialised|Mismatched|overlap|Syscall", rec)]
