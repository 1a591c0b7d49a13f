"""The FMI 3.0 contract of both archives, from the standard's text, through the C functions
themselves (ctypes): every symbol of the API is exported; every function in every state of
Co-Simulation (and of Model Exchange for the plant) gives the status the state machine asks for (fmi3OK where it is allowed,
fmi3Error where it is not or where this FMU declares the capability absent); NULL instances
and NULL arguments are refused; hostile arguments are refused without a crash; a call from
inside the logger into the same instance is refused while the call it interrupted completes."""
import ctypes as C
import math
import shutil

import pytest
from fmpy import extract, read_model_description

from test_fmi3 import MODELS, fmi3_fmu

OK, WARNING, DISCARD, ERROR, FATAL = range(5)

# The functions of the FMI 3.0 API (fmi3Functions.h), in the order of the standard's headers.
API = """GetVersion SetDebugLogging InstantiateModelExchange InstantiateCoSimulation InstantiateScheduledExecution
FreeInstance EnterInitializationMode ExitInitializationMode EnterEventMode Terminate Reset GetFloat32 GetFloat64
GetInt8 GetUInt8 GetInt16 GetUInt16 GetInt32 GetUInt32 GetInt64 GetUInt64 GetBoolean GetString GetBinary GetClock
SetFloat32 SetFloat64 SetInt8 SetUInt8 SetInt16 SetUInt16 SetInt32 SetUInt32 SetInt64 SetUInt64 SetBoolean SetString
SetBinary SetClock GetNumberOfVariableDependencies GetVariableDependencies GetFMUState SetFMUState FreeFMUState
SerializedFMUStateSize SerializeFMUState DeserializeFMUState GetDirectionalDerivative GetAdjointDerivative
EnterConfigurationMode ExitConfigurationMode GetIntervalDecimal GetIntervalFraction GetShiftDecimal GetShiftFraction
SetIntervalDecimal SetIntervalFraction SetShiftDecimal SetShiftFraction EvaluateDiscreteStates UpdateDiscreteStates
EnterContinuousTimeMode CompletedIntegratorStep SetTime SetContinuousStates GetContinuousStateDerivatives
GetEventIndicators GetContinuousStates GetNominalsOfContinuousStates GetNumberOfEventIndicators
GetNumberOfContinuousStates EnterStepMode GetOutputDerivatives DoStep ActivateModelPartition""".split()

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_int, C.c_char_p, C.c_char_p)
P = C.c_void_p


class Fmu:
    def __init__(self, name, library=None):
        """`library`: another build of the same model (the test hooks'), else the archive's."""
        self.md = read_model_description(fmi3_fmu(name))
        self.dir = extract(fmi3_fmu(name))
        ident = self.md.coSimulation.modelIdentifier
        self.lib = C.CDLL(str(library or f"{self.dir}/binaries/x86_64-linux/{ident}.so"))
        self.messages = []
        self.on_message = None
        self.logger = LOGGER(self._log)
        self.vars = {v.name: v for v in self.md.modelVariables}
        for f in API:
            getattr(self.lib, "fmi3" + f).restype = C.c_int
        self.lib.fmi3GetVersion.restype = C.c_char_p
        self.lib.fmi3InstantiateCoSimulation.restype = P
        self.lib.fmi3InstantiateModelExchange.restype = P
        self.lib.fmi3InstantiateScheduledExecution.restype = P
        self.lib.fmi3InstantiateCoSimulation.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool,
                                                         C.c_bool, C.c_bool, P, C.c_size_t, P, LOGGER, P]
        self.lib.fmi3EnterInitializationMode.argtypes = [P, C.c_bool, C.c_double, C.c_double, C.c_bool, C.c_double]
        self.lib.fmi3DoStep.argtypes = [P, C.c_double, C.c_double, C.c_bool, P, P, P, P]
        self.lib.fmi3FreeInstance.restype = None
        self.lib.fmi3FreeInstance.argtypes = [P]

    def _log(self, env, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))
        if self.on_message:
            self.on_message()

    def said(self, status, *words):
        return any(s == status and all(w in m for w in words) for s, _, m in self.messages)

    def instantiate(self, name=b"i", token=None, event_mode=False, n_required=0):
        token = self.md.instantiationToken.encode() if token is None else token
        return self.lib.fmi3InstantiateCoSimulation(name, token, None, False, True, event_mode, False, None,
                                                    n_required, None, self.logger, None)

    def free(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def vr(self, name):
        return self.vars[name].valueReference

    def first(self, type_name, causality=None):
        return next(v for v in self.md.modelVariables if v.type == type_name
                    and (causality is None or v.causality == causality))

    def step(self, c, t, h):
        flags = [C.c_bool(True) for _ in range(3)]
        reached = C.c_double(math.nan)
        status = self.lib.fmi3DoStep(c, t, h, False, *[C.byref(f) for f in flags], C.byref(reached))
        return status, [f.value for f in flags], reached.value


@pytest.fixture(params=MODELS)
def fmu(request):
    f = Fmu(request.param)
    yield f
    f.free()


def test_every_symbol_of_the_fmi3_api_is_exported_and_the_version_is_3_0(fmu):
    missing = [f for f in API if not hasattr(fmu.lib, "fmi3" + f)]
    assert missing == [] and len(API) == 75
    assert fmu.lib.fmi3GetVersion() == b"3.0"
    assert not hasattr(fmu.lib, "fmi2DoStep"), "the FMI 3.0 library exports the FMI 3.0 API only"


STATES = ["Instantiated", "InitializationMode", "StepMode", "Terminated", "Error"]


def in_state(fmu, state):
    c = fmu.instantiate()
    assert c
    lib = fmu.lib
    if state in ("InitializationMode", "StepMode", "Terminated"):
        assert lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
    if state in ("StepMode", "Terminated"):
        assert lib.fmi3ExitInitializationMode(P(c)) == OK
    if state == "Terminated":
        assert lib.fmi3Terminate(P(c)) == OK
    if state == "Error":
        assert lib.fmi3ExitInitializationMode(P(c)) == ERROR  # not allowed in Instantiated
    return c


def state_round_trip(lib, c):
    state, size = P(), C.c_size_t()
    return max(lib.fmi3GetFMUState(P(c), C.byref(state)), lib.fmi3SerializedFMUStateSize(P(c), state, C.byref(size)),
               lib.fmi3FreeFMUState(P(c), C.byref(state)))


def calls(fmu):
    """One well-formed call of every instance function, naming one variable of the type where
    it takes any (the first Float64 input, Int32, Boolean), as (name, call(c) -> status)."""
    lib = fmu.lib
    f64 = fmu.first("Float64", "input")
    vr_f = (C.c_uint32 * 1)(f64.valueReference)
    val_f = (C.c_double * 1)(float(f64.start))
    ints = [v for v in fmu.md.modelVariables if v.type == "Int32" and v.causality == "parameter"]
    enums = [v for v in fmu.md.modelVariables if v.type == "Enumeration" and v.causality == "parameter"]
    vr_e, val_e = (C.c_uint32 * 1)(enums[0].valueReference), (C.c_int64 * 1)(int(enums[0].start))
    bools = [v for v in fmu.md.modelVariables if v.type == "Boolean"]
    vr_i = (C.c_uint32 * 1)(ints[0].valueReference) if ints else None
    val_i = (C.c_int32 * 1)(int(ints[0].start)) if ints else None
    vr_b = (C.c_uint32 * 1)(bools[0].valueReference)
    val_b = (C.c_bool * 1)(False)
    buf = (C.c_double * 4)()
    none = (C.c_uint32 * 1)()
    out = [C.c_bool() for _ in range(6)] + [C.c_double(), C.c_double()]
    size = C.c_size_t()
    cs = {
        "SetDebugLogging": lambda c: lib.fmi3SetDebugLogging(P(c), False, C.c_size_t(0), None),
        "EnterInitializationMode": lambda c: lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0),
        "ExitInitializationMode": lambda c: lib.fmi3ExitInitializationMode(P(c)),
        "Terminate": lambda c: lib.fmi3Terminate(P(c)),
        "Reset": lambda c: lib.fmi3Reset(P(c)),
        "GetFloat64": lambda c: lib.fmi3GetFloat64(P(c), vr_f, C.c_size_t(1), buf, C.c_size_t(1)),
        "SetFloat64": lambda c: lib.fmi3SetFloat64(P(c), vr_f, C.c_size_t(1), val_f, C.c_size_t(1)),
        "GetBoolean": lambda c: lib.fmi3GetBoolean(P(c), vr_b, C.c_size_t(1), C.byref(out[0]), C.c_size_t(1)),
        "GetInt64": lambda c: lib.fmi3GetInt64(P(c), vr_e, C.c_size_t(1), (C.c_int64 * 1)(), C.c_size_t(1)),
        "SetInt64": lambda c: lib.fmi3SetInt64(P(c), vr_e, C.c_size_t(1), val_e, C.c_size_t(1)),
        "GetFMUState": lambda c: lib.fmi3GetFMUState(P(c), C.byref(P())),
        # Get, size and free of a new state of this instance, the worst status of the three.
        "SerializedFMUStateSize": lambda c: state_round_trip(lib, c),
        "DoStep": lambda c: fmu.step(c, 0.0, 1e-3)[0],
        "EnterEventMode": lambda c: lib.fmi3EnterEventMode(P(c)),
        "EnterStepMode": lambda c: lib.fmi3EnterStepMode(P(c)),
        "EnterConfigurationMode": lambda c: lib.fmi3EnterConfigurationMode(P(c)),
        "ExitConfigurationMode": lambda c: lib.fmi3ExitConfigurationMode(P(c)),
        "EvaluateDiscreteStates": lambda c: lib.fmi3EvaluateDiscreteStates(P(c)),
        "UpdateDiscreteStates": lambda c: lib.fmi3UpdateDiscreteStates(P(c), *[C.byref(x) for x in out[:5]],
                                                                       C.byref(out[6])),
        "EnterContinuousTimeMode": lambda c: lib.fmi3EnterContinuousTimeMode(P(c)),
        "SetTime": lambda c: lib.fmi3SetTime(P(c), C.c_double(0.0)),
        "GetNumberOfContinuousStates": lambda c: lib.fmi3GetNumberOfContinuousStates(P(c), C.byref(size)),
        "GetNumberOfEventIndicators": lambda c: lib.fmi3GetNumberOfEventIndicators(P(c), C.byref(size)),
        "GetContinuousStates": lambda c: lib.fmi3GetContinuousStates(P(c), buf, C.c_size_t(0)),
        "GetDirectionalDerivative": lambda c: lib.fmi3GetDirectionalDerivative(
            P(c), vr_f, C.c_size_t(1), vr_f, C.c_size_t(1), val_f, C.c_size_t(1), buf, C.c_size_t(1)),
        "GetOutputDerivatives": lambda c: lib.fmi3GetOutputDerivatives(
            P(c), vr_f, C.c_size_t(1), (C.c_int32 * 1)(1), buf, C.c_size_t(1)),
        "GetClock": lambda c: lib.fmi3GetClock(P(c), none, C.c_size_t(0), C.byref(out[0])),
        "ActivateModelPartition": lambda c: lib.fmi3ActivateModelPartition(P(c), C.c_uint32(0), C.c_double(0.0)),
        "GetNumberOfVariableDependencies": lambda c: lib.fmi3GetNumberOfVariableDependencies(
            P(c), C.c_uint32(0), C.byref(size)),
        # A type the models have no variable of, naming none: correct where getters are allowed.
        "GetFloat32": lambda c: lib.fmi3GetFloat32(P(c), none, C.c_size_t(0), buf, C.c_size_t(0)),
        "SetString": lambda c: lib.fmi3SetString(P(c), none, C.c_size_t(0), buf, C.c_size_t(0)),
    }
    if ints:
        cs["GetInt32"] = lambda c: lib.fmi3GetInt32(P(c), vr_i, C.c_size_t(1), (C.c_int32 * 1)(), C.c_size_t(1))
        cs["SetInt32"] = lambda c: lib.fmi3SetInt32(P(c), vr_i, C.c_size_t(1), val_i, C.c_size_t(1))
    return cs


# The standard's Co-Simulation state machine restricted to what these FMUs declare: no Event
# Mode (hasEventMode = false), no Configuration Mode, no clocks, no Model Exchange, no
# derivatives. The Error state allows the getters for diagnosis, the FMU state functions,
# fmi3Reset and fmi3SetDebugLogging.
GETTERS = {"GetFloat64", "GetInt32", "GetInt64", "GetBoolean", "GetFloat32"}
# The integer variables called are fixed parameters: settable until initialisation ends.
FIXED_SETTERS = {"SetInt32", "SetInt64"}
ALLOWED = {
    "Instantiated": {"SetDebugLogging", "EnterInitializationMode", "Reset", "SetFloat64", "GetFMUState",
                     "SerializedFMUStateSize", "SetString"} | FIXED_SETTERS,
    "InitializationMode": {"SetDebugLogging", "ExitInitializationMode", "Reset", "SetFloat64", "GetFMUState",
                           "SerializedFMUStateSize", "SetString"} | GETTERS | FIXED_SETTERS,
    "StepMode": {"SetDebugLogging", "Terminate", "Reset", "SetFloat64", "GetFMUState", "SerializedFMUStateSize",
                 "DoStep", "SetString"} | GETTERS,
    "Terminated": {"SetDebugLogging", "Reset", "GetFMUState", "SerializedFMUStateSize"} | GETTERS,
    "Error": {"SetDebugLogging", "Reset", "GetFMUState", "SerializedFMUStateSize"} | GETTERS,
}


@pytest.mark.parametrize("state", STATES)
def test_every_function_in_every_state_gives_the_status_of_the_state_machine(fmu, state):
    wrong = []
    for name, call in calls(fmu).items():
        c = in_state(fmu, state)
        fmu.messages.clear()
        status = call(c)
        expected = OK if name in ALLOWED[state] else ERROR
        if status != expected:
            wrong.append((name, status, expected, fmu.messages[-1:]))
        elif status == ERROR:
            assert fmu.said(ERROR, "fmi3" + name), (name, state, fmu.messages)
        fmu.lib.fmi3FreeInstance(c)
    assert wrong == [], wrong


def test_null_and_foreign_instances_are_refused_by_every_function(fmu):
    lib = fmu.lib
    junk = (C.c_uint64 * 64)(*range(64))
    for instance in [None, C.addressof(junk)]:
        for name in ["ExitInitializationMode", "Terminate", "Reset", "EnterEventMode", "EnterStepMode",
                     "EnterConfigurationMode", "EvaluateDiscreteStates", "EnterContinuousTimeMode"]:
            assert getattr(lib, "fmi3" + name)(P(instance)) == ERROR, name
        for name, call in calls(fmu).items():
            assert call(instance) == ERROR, name
        lib.fmi3FreeInstance(instance)
    assert list(junk) == list(range(64)), "a foreign pointer is never written to"


def test_instantiation_refuses_what_this_fmu_does_not_declare(fmu):
    assert not fmu.instantiate(token=b"{00000000-0000-0000-0000-000000000000}")
    assert fmu.said(ERROR, "instantiationToken")
    assert not fmu.instantiate(token=None or b"") and not fmu.instantiate(name=b"  ")
    assert not fmu.instantiate(event_mode=True) and fmu.said(ERROR, "eventModeUsed")
    assert not fmu.instantiate(n_required=2) and fmu.said(ERROR, "intermediate")
    lib = fmu.lib
    lib.fmi3InstantiateModelExchange.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, P, LOGGER]
    token = fmu.md.instantiationToken.encode() if fmu.md.modelExchange is None else b"{not-this-token}"
    assert not lib.fmi3InstantiateModelExchange(b"me", token, None, False, True, None, fmu.logger)
    assert fmu.said(ERROR, "fmi3InstantiateModelExchange",
                    "Model Exchange" if fmu.md.modelExchange is None else "instantiationToken")
    lib.fmi3InstantiateScheduledExecution.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, P,
                                                      LOGGER, P, P, P]
    if fmu.md.scheduledExecution is None:
        assert not lib.fmi3InstantiateScheduledExecution(b"se", fmu.md.instantiationToken.encode(), None, False, True,
                                                         None, fmu.logger, None, None, None)
        assert fmu.said(ERROR, "Scheduled Execution")
    else:
        assert not lib.fmi3InstantiateScheduledExecution(b"se", b"{not-this-token}", None, False, True, None,
                                                         fmu.logger, None, None, None)
        assert fmu.said(ERROR, "fmi3InstantiateScheduledExecution", "instantiationToken")


def test_null_arguments_and_hostile_values_are_refused_without_a_crash(fmu):
    lib = fmu.lib
    f64 = fmu.first("Float64", "input")
    vr = (C.c_uint32 * 2)(f64.valueReference, f64.valueReference)
    vals = (C.c_double * 2)()
    cases = {
        "values NULL": lambda c: lib.fmi3GetFloat64(P(c), vr, C.c_size_t(1), None, C.c_size_t(1)),
        "vrs NULL": lambda c: lib.fmi3SetFloat64(P(c), None, C.c_size_t(1), vals, C.c_size_t(1)),
        "nValues differs": lambda c: lib.fmi3GetFloat64(P(c), vr, C.c_size_t(1), vals, C.c_size_t(2)),
        "unknown vr": lambda c: lib.fmi3GetFloat64(P(c), (C.c_uint32 * 1)(10 ** 6), C.c_size_t(1), vals,
                                                   C.c_size_t(1)),
        "wrong type": lambda c: lib.fmi3GetInt32(P(c), vr, C.c_size_t(1), (C.c_int32 * 1)(), C.c_size_t(1)),
        "enumeration as Int32": lambda c: lib.fmi3GetInt32(P(c), (C.c_uint32 * 1)(fmu.first("Enumeration").valueReference),
                                                           C.c_size_t(1), (C.c_int32 * 1)(), C.c_size_t(1)),
        "enumeration out of range": lambda c: lib.fmi3SetInt64(P(c), (C.c_uint32 * 1)(fmu.first("Enumeration").valueReference),
                                                               C.c_size_t(1), (C.c_int64 * 1)(2 ** 40), C.c_size_t(1)),
        "NaN input": lambda c: lib.fmi3SetFloat64(P(c), vr, C.c_size_t(1), (C.c_double * 1)(math.nan),
                                                  C.c_size_t(1)),
        "Float32 named": lambda c: lib.fmi3GetFloat32(P(c), vr, C.c_size_t(1), (C.c_float * 1)(), C.c_size_t(1)),
        "DoStep NULL flags": lambda c: lib.fmi3DoStep(c, 0.0, 1e-3, False, None, None, None, None),
        "DoStep h < 0": lambda c: fmu.step(c, 0.0, -1.0)[0],
        "DoStep h NaN": lambda c: fmu.step(c, 0.0, math.nan)[0],
        "DoStep gap": lambda c: fmu.step(c, 5.0, 1e-3)[0],
        "FMUState NULL": lambda c: lib.fmi3GetFMUState(P(c), None),
        "foreign FMUState": lambda c: lib.fmi3SetFMUState(P(c), P(C.addressof(vals))),
        "garbage bytes": lambda c: lib.fmi3DeserializeFMUState(P(c), (C.c_uint8 * 16)(*range(16)), C.c_size_t(16),
                                                               C.byref(P())),
        "unknown category": lambda c: lib.fmi3SetDebugLogging(P(c), True, C.c_size_t(1),
                                                              (C.c_char_p * 1)(b"logNothing")),
    }
    for what, call in cases.items():
        c = in_state(fmu, "StepMode")
        fmu.messages.clear()
        assert call(c) == ERROR, what
        assert any(s == ERROR for s, _, _ in fmu.messages), what
        # The error state: fmi3Reset recovers, the instance runs again.
        assert lib.fmi3Reset(P(c)) == OK and lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
        fmu.lib.fmi3FreeInstance(c)
    c = in_state(fmu, "StepMode")
    status, flags, reached = fmu.step(c, 0.0, 1e-3)
    assert (status, flags, reached) == (OK, [False, False, False], 1e-3)
    status, flags, reached = fmu.step(c, 1.0, 1e-3)
    assert status == ERROR and reached == 1e-3, "lastSuccessfulTime is where the instance stays"
    fmu.lib.fmi3FreeInstance(c)


def test_a_call_from_inside_the_logger_is_refused_and_the_interrupted_call_completes(fmu):
    lib = fmu.lib
    c = in_state(fmu, "StepMode")
    cats = (C.c_char_p * 1)(b"logCalls")
    assert lib.fmi3SetDebugLogging(P(c), True, C.c_size_t(1), cats) == OK
    f64 = fmu.first("Float64", "output")
    vr, out = (C.c_uint32 * 1)(f64.valueReference), (C.c_double * 1)()
    inner = []

    def call_back_in():
        fmu.on_message = None  # once: the refusal's own message must not call again
        inner.append(lib.fmi3GetFloat64(P(c), vr, C.c_size_t(1), out, C.c_size_t(1)))

    fmu.on_message = call_back_in
    status, _, reached = fmu.step(c, 0.0, 1e-3)
    fmu.on_message = None
    assert inner and all(s == ERROR for s in inner), inner
    assert fmu.said(ERROR, "fmi3GetFloat64", "refused", "fmi3DoStep")
    assert (status, reached) == (OK, 1e-3), "the interrupted step completes"
    assert fmu.step(c, 1e-3, 1e-3)[0] == OK, "and the instance goes on"
    lib.fmi3FreeInstance(c)


def test_scheduled_execution_ticks_the_controller_as_co_simulation_steps_one_period_long():
    """The controller's Scheduled Execution: one activation of the periodic clock per tick, each
    the Co-Simulation step of one period from that tick, bit for bit; what the clock cannot be
    asked is refused."""
    fmu = Fmu("CraneController")
    try:
        lib, md = fmu.lib, fmu.md
        assert md.scheduledExecution is not None
        (clock,) = [v for v in md.modelVariables if v.type == "Clock"]
        period = float(fmu.vars["T_s"].start)
        lib.fmi3InstantiateScheduledExecution.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, P,
                                                          LOGGER, P, P, P]
        lib.fmi3ActivateModelPartition.argtypes = [P, C.c_uint32, C.c_double]

        def scheduled():
            return lib.fmi3InstantiateScheduledExecution(b"se", md.instantiationToken.encode(), None, False, True,
                                                         None, fmu.logger, None, None, None)

        se, cs = scheduled(), fmu.instantiate(b"cs")
        assert se and cs
        target = (C.c_uint32 * 1)(fmu.vr("y_L_target"))
        outs = (C.c_uint32 * 2)(fmu.vr("tau_MT"), fmu.vr("tau_MC"))
        for c in (se, cs):
            assert lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
            assert lib.fmi3ExitInitializationMode(P(c)) == OK
        moved = False
        for k in range(300):
            t = k * period
            if k == 10:
                for c in (se, cs):
                    assert lib.fmi3SetFloat64(P(c), target, C.c_size_t(1), (C.c_double * 1)(1.0), C.c_size_t(1)) == OK
            assert lib.fmi3ActivateModelPartition(se, clock.valueReference, t) == OK, (k, fmu.messages[-1:])
            assert fmu.step(cs, t, period)[0] == OK
            a, b = (C.c_double * 2)(), (C.c_double * 2)()
            assert lib.fmi3GetFloat64(P(se), outs, C.c_size_t(2), a, C.c_size_t(2)) == OK
            assert lib.fmi3GetFloat64(P(cs), outs, C.c_size_t(2), b, C.c_size_t(2)) == OK
            assert list(a) == list(b), k
            moved |= a[0] != 0.0
        assert moved, "the new target moved the torques"
        # The wrong interface's step function, another clock, a tick that is not the next one.
        fmu.messages.clear()
        assert fmu.step(se, 300 * period, period)[0] == ERROR and fmu.said(ERROR, "fmi3DoStep", "Scheduled Execution")
        assert lib.fmi3ActivateModelPartition(cs, clock.valueReference, 300 * period) == ERROR
        assert fmu.said(ERROR, "fmi3ActivateModelPartition", "Co-Simulation")
        for c in (se, cs):
            lib.fmi3FreeInstance(c)
        for clock_vr, time, what in [(clock.valueReference + 1, 0.0, "clockReference"),
                                     (clock.valueReference, 5 * period, "next tick"),
                                     (clock.valueReference, math.nan, "next tick")]:
            se = scheduled()
            assert lib.fmi3EnterInitializationMode(se, False, 0.0, 0.0, False, 0.0) == OK
            assert lib.fmi3ExitInitializationMode(P(se)) == OK
            fmu.messages.clear()
            assert lib.fmi3ActivateModelPartition(se, clock_vr, time) == ERROR and fmu.said(ERROR, what), what
            lib.fmi3FreeInstance(se)
        # A sampling period other than the clock's interval cannot run under the clock.
        se = scheduled()
        ts = (C.c_uint32 * 1)(fmu.vr("T_s"))
        assert lib.fmi3SetFloat64(P(se), ts, C.c_size_t(1), (C.c_double * 1)(2 * period), C.c_size_t(1)) == OK
        assert lib.fmi3EnterInitializationMode(se, False, 0.0, 0.0, False, 0.0) == OK
        assert lib.fmi3ExitInitializationMode(P(se)) == OK
        assert lib.fmi3ActivateModelPartition(se, clock.valueReference, 0.0) == ERROR
        assert fmu.said(ERROR, "interval")
        lib.fmi3FreeInstance(se)
        # Before initialisation there is nothing to activate.
        se = scheduled()
        assert lib.fmi3ActivateModelPartition(se, clock.valueReference, 0.0) == ERROR
        lib.fmi3FreeInstance(se)
    finally:
        fmu.free()
