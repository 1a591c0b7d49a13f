"""The FMI 3.0 Model Exchange contract of the plant, from the standard's state machine
(section 3.2) through the C functions (ctypes): every function in every Model Exchange state
gives the status the table asks for; NULL vectors and out-arguments, wrong lengths and
non-finite values are refused without a crash; an instance of one interface refuses the
other's functions and FMU states; a full event iteration and integrator step run as an
importer would call them."""
import ctypes as C
import math

import pytest

from test_fmi3_contract import ERROR, LOGGER, OK, Fmu, P, calls, state_round_trip

NX, NZ = 8, 6
STATE_NAMES = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"]
ME_STATES = ["Instantiated", "InitializationMode", "EventMode", "ContinuousTimeMode", "Terminated", "Error"]


@pytest.fixture
def plant():
    f = Fmu("CranePlant")
    f.lib.fmi3InstantiateModelExchange.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, P, LOGGER]
    f.lib.fmi3SetTime.argtypes = [P, C.c_double]
    yield f
    f.free()


def instantiate_me(fmu, name=b"me"):
    return fmu.lib.fmi3InstantiateModelExchange(name, fmu.md.instantiationToken.encode(), None, False, True, None,
                                                fmu.logger)


def me_in_state(fmu, state):
    c = instantiate_me(fmu)
    assert c
    lib = fmu.lib
    if state != "Instantiated" and state != "Error":
        assert lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
    if state in ("EventMode", "ContinuousTimeMode", "Terminated"):
        assert lib.fmi3ExitInitializationMode(P(c)) == OK
    if state == "ContinuousTimeMode":
        assert lib.fmi3EnterContinuousTimeMode(P(c)) == OK
    if state == "Terminated":
        assert lib.fmi3Terminate(P(c)) == OK
    if state == "Error":
        assert lib.fmi3ExitInitializationMode(P(c)) == ERROR  # not allowed in Instantiated
    return c


def me_calls(fmu):
    """The common calls of the Co-Simulation matrix and every Model Exchange function, with
    vectors of the model's lengths."""
    lib = fmu.lib
    cs = calls(fmu)
    x, dx, z, nominal = (C.c_double * NX)(), (C.c_double * NX)(), (C.c_double * NZ)(), (C.c_double * NX)()
    flags = [C.c_bool() for _ in range(6)]
    nxt, size = C.c_double(), C.c_size_t()
    derivatives = (C.c_uint32 * NX)(*[fmu.vr(f"der(state.{n})") for n in STATE_NAMES])
    tau, seed, sensitivity = (C.c_uint32 * 1)(fmu.vr("tau_MT")), (C.c_double * 1)(1.0), (C.c_double * NX)()
    # States inside the travel: what the instance holds after initialisation.
    states = (C.c_double * NX)(*[0.0] * NX)
    ours = {
        "SetContinuousStates": lambda c: lib.fmi3SetContinuousStates(P(c), states, C.c_size_t(NX)),
        "GetContinuousStateDerivatives": lambda c: lib.fmi3GetContinuousStateDerivatives(P(c), dx, C.c_size_t(NX)),
        "GetEventIndicators": lambda c: lib.fmi3GetEventIndicators(P(c), z, C.c_size_t(NZ)),
        "GetContinuousStates": lambda c: lib.fmi3GetContinuousStates(P(c), x, C.c_size_t(NX)),
        "GetNominalsOfContinuousStates": lambda c: lib.fmi3GetNominalsOfContinuousStates(P(c), nominal,
                                                                                        C.c_size_t(NX)),
        "GetNumberOfContinuousStates": lambda c: lib.fmi3GetNumberOfContinuousStates(P(c), C.byref(size)),
        "GetNumberOfEventIndicators": lambda c: lib.fmi3GetNumberOfEventIndicators(P(c), C.byref(size)),
        "UpdateDiscreteStates": lambda c: lib.fmi3UpdateDiscreteStates(P(c), *[C.byref(f) for f in flags[:5]],
                                                                       C.byref(nxt)),
        "CompletedIntegratorStep": lambda c: lib.fmi3CompletedIntegratorStep(P(c), False, C.byref(flags[0]),
                                                                             C.byref(flags[1])),
        "SetTime": lambda c: lib.fmi3SetTime(P(c), 0.0),
        # Every state derivative by the trolley torque.
        "GetDirectionalDerivative": lambda c: lib.fmi3GetDirectionalDerivative(
            P(c), derivatives, C.c_size_t(NX), tau, C.c_size_t(1), seed, C.c_size_t(1), sensitivity, C.c_size_t(NX)),
    }
    cs.update(ours)
    return cs


GETTERS = {"GetFloat64", "GetInt32", "GetInt64", "GetBoolean", "GetFloat32"}
# The integer variables called are fixed parameters: settable until initialisation ends.
FIXED = {"SetInt32", "SetInt64"}
VECTORS = {"GetContinuousStateDerivatives", "GetEventIndicators", "GetContinuousStates",
           "GetNominalsOfContinuousStates", "GetDirectionalDerivative"}
COUNTS = {"GetNumberOfContinuousStates", "GetNumberOfEventIndicators"}
ALWAYS = {"SetDebugLogging", "Reset", "GetFMUState", "SerializedFMUStateSize"} | COUNTS
# The tau inputs are continuous-time, settable between events too; SetString stands for the discrete types.
ME_ALLOWED = {
    "Instantiated": ALWAYS | FIXED | {"EnterInitializationMode", "SetFloat64", "SetString"},
    "InitializationMode": ALWAYS | FIXED | GETTERS | VECTORS | {"ExitInitializationMode", "SetFloat64", "SetString"},
    "EventMode": ALWAYS | GETTERS | VECTORS | {"Terminate", "SetFloat64", "SetString", "UpdateDiscreteStates",
                                               "EnterContinuousTimeMode", "SetTime"},
    "ContinuousTimeMode": ALWAYS | GETTERS | VECTORS | {"Terminate", "SetFloat64", "EnterEventMode",
                                                        "CompletedIntegratorStep", "SetTime", "SetContinuousStates"},
    "Terminated": ALWAYS | GETTERS | VECTORS,
    "Error": ALWAYS | GETTERS | VECTORS,
}


@pytest.mark.parametrize("state", ME_STATES)
def test_every_function_in_every_model_exchange_state_gives_the_status_of_the_state_machine(plant, state):
    wrong = []
    for name, call in me_calls(plant).items():
        c = me_in_state(plant, state)
        plant.messages.clear()
        status = call(c)
        expected = OK if name in ME_ALLOWED[state] else ERROR
        if status != expected:
            wrong.append((name, status, expected, plant.messages[-1:]))
        elif status == ERROR:
            assert plant.said(ERROR, "fmi3" + name), (name, state, plant.messages)
        plant.lib.fmi3FreeInstance(c)
    assert wrong == [], wrong


def test_null_vectors_wrong_lengths_and_hostile_values_are_refused_without_a_crash(plant):
    lib = plant.lib
    v = (C.c_double * NX)()
    b = C.c_bool()
    nan_states = (C.c_double * NX)(*[math.nan] * NX)
    cases = {
        "SetContinuousStates NULL": lambda c: lib.fmi3SetContinuousStates(P(c), None, C.c_size_t(NX)),
        "SetContinuousStates n": lambda c: lib.fmi3SetContinuousStates(P(c), v, C.c_size_t(NX - 1)),
        "SetContinuousStates NaN": lambda c: lib.fmi3SetContinuousStates(P(c), nan_states, C.c_size_t(NX)),
        "derivatives NULL": lambda c: lib.fmi3GetContinuousStateDerivatives(P(c), None, C.c_size_t(NX)),
        "derivatives n": lambda c: lib.fmi3GetContinuousStateDerivatives(P(c), v, C.c_size_t(NX + 1)),
        "indicators NULL": lambda c: lib.fmi3GetEventIndicators(P(c), None, C.c_size_t(NZ)),
        "indicators n": lambda c: lib.fmi3GetEventIndicators(P(c), v, C.c_size_t(NZ - 1)),
        "states NULL": lambda c: lib.fmi3GetContinuousStates(P(c), None, C.c_size_t(NX)),
        "nominals NULL": lambda c: lib.fmi3GetNominalsOfContinuousStates(P(c), None, C.c_size_t(NX)),
        "number of states NULL": lambda c: lib.fmi3GetNumberOfContinuousStates(P(c), None),
        "number of indicators NULL": lambda c: lib.fmi3GetNumberOfEventIndicators(P(c), None),
        "SetTime NaN": lambda c: lib.fmi3SetTime(P(c), math.nan),
        "SetTime inf": lambda c: lib.fmi3SetTime(P(c), math.inf),
        "CompletedIntegratorStep NULL": lambda c: lib.fmi3CompletedIntegratorStep(P(c), False, None, C.byref(b)),
        "UpdateDiscreteStates NULL": lambda c: lib.fmi3EnterEventMode(P(c)) or lib.fmi3UpdateDiscreteStates(
            P(c), None, None, None, None, None, None),
        "DoStep": lambda c: plant.step(c, 0.0, 1e-3)[0],
        "ActivateModelPartition": lambda c: lib.fmi3ActivateModelPartition(P(c), C.c_uint32(0), C.c_double(0.0)),
    }
    for what, call in cases.items():
        c = me_in_state(plant, "ContinuousTimeMode")
        plant.messages.clear()
        assert call(c) == ERROR, what
        assert any(s == ERROR for s, _, _ in plant.messages), what
        assert lib.fmi3Reset(P(c)) == OK and lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
        lib.fmi3FreeInstance(c)
    c = me_in_state(plant, "EventMode")
    plant.messages.clear()
    assert plant.step(c, 0.0, 1e-3)[0] == ERROR and plant.said(ERROR, "fmi3DoStep", "Model Exchange")
    lib.fmi3FreeInstance(c)


def test_the_other_interface_refuses_the_functions_and_fmu_states_of_model_exchange(plant):
    lib = plant.lib
    cs, me = plant.instantiate(b"cs"), me_in_state(plant, "EventMode")
    assert lib.fmi3EnterInitializationMode(cs, False, 0.0, 0.0, False, 0.0) == OK
    assert lib.fmi3ExitInitializationMode(P(cs)) == OK
    plant.messages.clear()
    assert lib.fmi3EnterContinuousTimeMode(P(cs)) == ERROR
    assert plant.said(ERROR, "fmi3EnterContinuousTimeMode", "Co-Simulation")
    # An FMU state of the Model Exchange instance cannot become the Co-Simulation one's.
    assert lib.fmi3Reset(P(cs)) == OK
    assert lib.fmi3EnterInitializationMode(cs, False, 0.0, 0.0, False, 0.0) == OK
    assert lib.fmi3ExitInitializationMode(P(cs)) == OK
    state = P()
    assert lib.fmi3GetFMUState(P(me), C.byref(state)) == OK
    assert state_round_trip(lib, me) == OK
    plant.messages.clear()
    assert lib.fmi3SetFMUState(P(cs), state) == ERROR and plant.said(ERROR, "Model Exchange")
    assert lib.fmi3FreeFMUState(P(me), C.byref(state)) == OK
    for c in (cs, me):
        lib.fmi3FreeInstance(c)


def test_an_importer_runs_the_event_iteration_and_integrator_steps(plant):
    """Initialisation, the event iteration (it settles at once), Continuous-Time Mode with an
    explicit Euler step of 1 ms, an event at the same time, back to Continuous-Time Mode."""
    lib = plant.lib
    c = me_in_state(plant, "InitializationMode")
    tau = (C.c_uint32 * 1)(plant.vr("tau_MT"))
    assert lib.fmi3SetFloat64(P(c), tau, C.c_size_t(1), (C.c_double * 1)(5.0), C.c_size_t(1)) == OK
    assert lib.fmi3ExitInitializationMode(P(c)) == OK
    size = C.c_size_t()
    assert lib.fmi3GetNumberOfContinuousStates(P(c), C.byref(size)) == OK and size.value == NX
    assert lib.fmi3GetNumberOfEventIndicators(P(c), C.byref(size)) == OK and size.value == NZ
    flags, nxt = [C.c_bool(True) for _ in range(5)], C.c_double(math.nan)
    assert lib.fmi3UpdateDiscreteStates(P(c), *[C.byref(f) for f in flags], C.byref(nxt)) == OK
    assert [f.value for f in flags][:1] == [False] and not flags[1].value and not flags[4].value
    assert lib.fmi3EnterContinuousTimeMode(P(c)) == OK
    x, dx, z = (C.c_double * NX)(), (C.c_double * NX)(), (C.c_double * NZ)()
    assert lib.fmi3GetContinuousStates(P(c), x, C.c_size_t(NX)) == OK
    assert lib.fmi3GetContinuousStateDerivatives(P(c), dx, C.c_size_t(NX)) == OK
    assert any(d != 0.0 for d in dx), "the torque accelerates the trolley"
    h = 1e-3
    stepped = (C.c_double * NX)(*[x[i] + h * dx[i] for i in range(NX)])
    assert lib.fmi3SetTime(P(c), h) == OK
    assert lib.fmi3SetContinuousStates(P(c), stepped, C.c_size_t(NX)) == OK
    back = (C.c_double * NX)()
    assert lib.fmi3GetContinuousStates(P(c), back, C.c_size_t(NX)) == OK and list(back) == list(stepped)
    assert lib.fmi3GetEventIndicators(P(c), z, C.c_size_t(NZ)) == OK and all(math.isfinite(v) for v in z)
    event, terminate = C.c_bool(True), C.c_bool(True)
    assert lib.fmi3CompletedIntegratorStep(P(c), True, C.byref(event), C.byref(terminate)) == OK
    assert not event.value and not terminate.value
    assert lib.fmi3EnterEventMode(P(c)) == OK
    assert lib.fmi3UpdateDiscreteStates(P(c), *[C.byref(f) for f in flags], C.byref(nxt)) == OK
    assert not flags[0].value and not flags[3].value, "nothing to update away from the stops"
    assert lib.fmi3EnterContinuousTimeMode(P(c)) == OK and lib.fmi3Terminate(P(c)) == OK
    lib.fmi3FreeInstance(c)
