"""A panic inside the model through the FMI 3.0 boundary: the call returns fmi3Fatal, the
message (what, where) reaches the FMI logger and nothing the host's stderr, the instance then
answers only fmi3FreeInstance, and the library goes on serving new instances. The panic comes
from the test-only hook (fmi3SetDebugLogging with the category testPanicInNextStep) of the
models built with the feature fmu/test-hooks into target/hooks3 by test.sh; the packaged
archives refuse that category."""
import ctypes as C

import pytest

from conftest import ROOT
from test_fmi3 import MODELS
from test_fmi3_contract import ERROR, FATAL, OK, Fmu, P
from test_fmi3_model_exchange_contract import LOGGER, me_in_state

HOOKS = ROOT / "target" / "hooks3" / "debug"
LIBRARIES = {"CranePlant": "libcrane_plant.so", "CraneController": "libcrane_controller.so"}
HOOK = (C.c_char_p * 1)(b"testPanicInNextStep")


def hooked(model):
    library = HOOKS / LIBRARIES[model]
    assert library.exists(), f"{library} is missing: test.sh builds it (cargo build --features " \
                             "fmu/test-hooks,plant/fmi3,controller/fmi3 --target-dir target/hooks3)"
    f = Fmu(model, library=library)
    f.lib.fmi3InstantiateModelExchange.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, P, LOGGER]
    f.lib.fmi3SetDebugLogging.argtypes = [P, C.c_bool, C.c_size_t, P]
    return f


def started(f, name):
    c = f.instantiate(name)
    assert c
    assert f.lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
    assert f.lib.fmi3ExitInitializationMode(P(c)) == OK
    return c


def only_free_is_left(f, c):
    assert f.lib.fmi3Reset(P(c)) == FATAL
    assert f.lib.fmi3Terminate(P(c)) == FATAL
    assert f.step(c, 0.0, 1e-3)[0] == FATAL
    f.lib.fmi3FreeInstance(P(c))


@pytest.mark.parametrize("model", MODELS)
def test_a_panic_in_a_step_is_fmi3_fatal_reported_through_the_logger_only(model, capfd):
    f = hooked(model)
    c = started(f, b"panics")
    assert f.lib.fmi3SetDebugLogging(P(c), True, 1, HOOK) == OK
    assert f.step(c, 0.0, 1e-3)[0] == FATAL
    assert f.said(FATAL, "fmi3DoStep", "test hook", "panicked at", ".rs:"), f.messages
    only_free_is_left(f, c)
    # The library is still usable: a new instance steps.
    c = started(f, b"after")
    assert f.step(c, 0.0, 1e-3)[0] == OK
    f.lib.fmi3FreeInstance(P(c))
    err = capfd.readouterr().err
    for word in ["panicked", "test hook", "backtrace"]:
        assert word not in err, f"the host's stderr shows '{word}':\n{err}"
    f.free()


def test_a_panic_in_the_model_exchange_derivatives_is_fmi3_fatal_reported_through_the_logger_only(capfd):
    f = hooked("CranePlant")
    c = me_in_state(f, "ContinuousTimeMode")
    dx = (C.c_double * 8)()
    assert f.lib.fmi3GetContinuousStateDerivatives(P(c), dx, C.c_size_t(8)) == OK
    assert f.lib.fmi3SetDebugLogging(P(c), True, 1, HOOK) == OK
    assert f.lib.fmi3GetContinuousStateDerivatives(P(c), dx, C.c_size_t(8)) == FATAL
    assert f.said(FATAL, "fmi3GetContinuousStateDerivatives", "test hook", "panicked at", ".rs:"), f.messages
    assert f.lib.fmi3GetContinuousStates(P(c), dx, C.c_size_t(8)) == FATAL
    assert f.lib.fmi3EnterEventMode(P(c)) == FATAL
    f.lib.fmi3FreeInstance(P(c))
    c = me_in_state(f, "ContinuousTimeMode")
    assert f.lib.fmi3GetContinuousStateDerivatives(P(c), dx, C.c_size_t(8)) == OK
    f.lib.fmi3FreeInstance(P(c))
    err = capfd.readouterr().err
    assert "panicked" not in err and "test hook" not in err, err
    f.free()


@pytest.mark.parametrize("model", MODELS)
def test_the_packaged_fmi3_archives_have_no_test_hook(model):
    f = Fmu(model)
    f.lib.fmi3SetDebugLogging.argtypes = [P, C.c_bool, C.c_size_t, P]
    c = started(f, b"no-hook")
    assert f.lib.fmi3SetDebugLogging(P(c), True, 1, HOOK) == ERROR, "an unknown category"
    f.lib.fmi3FreeInstance(P(c))
    f.free()
