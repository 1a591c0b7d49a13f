"""Directional derivatives of the plant's Model Exchange (FMI 2.0 and 3.0), through fmpy's
getDirectionalDerivative: the Jacobian of the state derivatives by the states and the torques
against sympy's Jacobian of the independent derivation (crane_reference.py) without friction,
against central differences of the FMU's own derivatives with friction, the declared
dependencies against the Jacobian's pattern, and the argument checks of the standard's text
(NULL vectors, unknowns that are no state derivative, knowns that are no state or input, a
state that does not allow the call, a Co-Simulation instance, FMI 3.0's vector lengths)."""
import ctypes as C
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

import crane_reference as ref
from conftest import dist_fmu
from test_fmi3 import fmi3_fmu

STATES = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"]
# Inside the travel, off rest: every term of M, h and the friction matters.
POINTS = [
    ([0.5, 0.1, -0.05, 0.2, 0.3, -0.02, 0.004, 0.1], (800.0 / 150.0, -40.0 / 628.0)),
    ([-3.0, -0.4, 0.29, -0.5, -1.0, 0.3, -0.2, 0.7], (12.0, 3.0)),
    ([1.0, 0.6, 0.1, -0.9, 0.002, -0.8, 0.0005, -1.1], (-5.0, 1.0)),
]


class Plant:
    """The plant's Model Exchange instance in continuous-time mode, FMI 2.0 or 3.0."""

    def __init__(self, version, friction=True, interface="ME"):
        path = dist_fmu("CranePlant") if version == 2 else fmi3_fmu("CranePlant")
        self.md = read_model_description(path)
        self.version = version
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = extract(path)
        if version == 2:
            from fmpy.fmi2 import FMU2Model, FMU2Slave
            cls = FMU2Model if interface == "ME" else FMU2Slave
            self.fmu = cls(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier="CranePlant", instanceName="p")
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.setBoolean([self.vr["friction_enabled"]], [friction])
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            if interface == "ME":
                self.fmu.newDiscreteStates()
                self.fmu.enterContinuousTimeMode()
        else:
            from fmpy.fmi3 import FMU3Model, FMU3Slave
            cls = FMU3Model if interface == "ME" else FMU3Slave
            self.fmu = cls(guid=self.md.instantiationToken, unzipDirectory=self.dir, modelIdentifier="CranePlant",
                           instanceName="p")
            self.fmu.instantiate()
            self.fmu.setBoolean([self.vr["friction_enabled"]], [friction])
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
            if interface == "ME":
                self.fmu.updateDiscreteStates()
                self.fmu.enterContinuousTimeMode()
        self.states = [self.vr[f"state.{s}"] for s in STATES]
        self.derivatives = [self.vr[f"der(state.{s})"] for s in STATES]
        self.inputs = [self.vr["tau_MT"], self.vr["tau_MC"]]

    def at(self, x, tau):
        x = (C.c_double * 8)(*x)
        if self.version == 2:
            self.fmu.setContinuousStates(x, 8)
            self.fmu.setReal(self.inputs, list(tau))
        else:
            self.fmu.setFloat64(self.inputs, list(tau))
            self.fmu.setContinuousStates(x, 8)

    def dx(self):
        out = (C.c_double * 8)()
        if self.version == 2:
            self.fmu.getDerivatives(out, 8)
        else:
            self.fmu.getContinuousStateDerivatives(out, 8)
        return np.array(out[:])

    def directional(self, unknowns, knowns, seed):
        return np.array(self.fmu.getDirectionalDerivative(unknowns, knowns, seed))

    def jacobian(self):
        """d(dx/dt)/d[x, tau] column by column, one seed per call."""
        return np.column_stack([self.directional(self.derivatives, [k], [1.0]) for k in self.states + self.inputs])

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def gear(par):
    return np.diag([par.get("k_GT", 150.0), par.get("k_GC", 628.0)])


@pytest.mark.parametrize("version", [2, 3])
def test_the_jacobian_is_sympys_jacobian_of_the_independent_derivation(version):
    plant = Plant(version, friction=False)
    par = ref.params()
    worst = 0.0
    for x, tau in POINTS:
        plant.at(x, tau)
        jac = plant.jacobian()
        forces = gear(par) @ np.array(tau)
        A, B = ref.rhs_jacobian(np.array(x), par, *forces)
        B = B @ gear(par)
        err_a = np.max(np.abs(jac[:, :8] - A)) / np.max(np.abs(A))
        err_b = np.max(np.abs(jac[:, 8:] - B)) / np.max(np.abs(B))
        worst = max(worst, err_a, err_b)
        # The seeds combine linearly: one call with every seed is the sum of the columns.
        seed = np.linspace(-1.0, 1.0, 10)
        combined = plant.directional(plant.derivatives, plant.states + plant.inputs, list(seed))
        assert np.max(np.abs(combined - jac @ seed)) <= 1e-12 * np.max(np.abs(jac)) * 10
        # A subset of unknowns, in any order, with a repeated known whose seeds add up.
        some = plant.directional(plant.derivatives[:3:-1], [plant.states[2], plant.states[2]], [0.25, 0.75])
        assert np.max(np.abs(some - jac[:3:-1, 2])) <= 1e-12 * np.max(np.abs(jac))
    print(f"FMI {version}.0 directional derivatives vs sympy: worst relative difference {worst:.1e}")
    assert worst < 1e-10
    plant.free()


@pytest.mark.parametrize("version", [2, 3])
def test_with_friction_the_jacobian_is_the_limit_of_central_differences_of_the_fmus_derivatives(version):
    plant = Plant(version, friction=True)
    for x, tau in POINTS:
        plant.at(x, tau)
        jac = plant.jacobian()
        for col, scale in enumerate([1.0] * 8 + [10.0, 10.0]):
            errors = []
            for h in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7]:
                d = h * scale
                shifted = []
                for sign in (1.0, -1.0):
                    y, t = list(x), list(tau)
                    if col < 8:
                        y[col] += sign * d
                    else:
                        t[col - 8] += sign * d
                    plant.at(y, t)
                    shifted.append(plant.dx())
                block = jac[:, :8] if col < 8 else jac[:, 8:]
                errors.append(np.max(np.abs((shifted[0] - shifted[1]) / (2 * d) - jac[:, col])) / np.max(np.abs(block)))
            assert min(errors) < 1e-6, f"column {col} at {x}: {errors}"
        plant.at(x, tau)
    plant.free()


def test_the_declared_dependencies_are_the_jacobians_pattern_and_the_capability_is_model_exchange_only():
    md = read_model_description(dist_fmu("CranePlant"))
    assert md.modelExchange.providesDirectionalDerivative and not md.coSimulation.providesDirectionalDerivative
    md3 = read_model_description(fmi3_fmu("CranePlant"))
    # fmpy 0.3.32 does not read FMI 3.0's providesDirectionalDerivatives: the text.
    with zipfile.ZipFile(fmi3_fmu("CranePlant")) as z:
        text = z.read("modelDescription.xml").decode()
    for element, value in [("<ModelExchange", "true"), ("<CoSimulation", "false")]:
        attributes = text[text.index(element):]
        assert f'providesDirectionalDerivatives="{value}"' in attributes[:attributes.index(">")], element
    plant = Plant(2)
    pattern = np.zeros((8, 10), dtype=bool)
    for x, tau in POINTS:
        plant.at(x, tau)
        pattern |= plant.jacobian() != 0.0
    plant.free()
    names = STATES + ["tau_MT", "tau_MC"]
    for i, d in enumerate(md.derivatives):
        declared = {v.name.removeprefix("state.") for v in d.dependencies}
        nonzero = {names[j] for j in range(10) if pattern[i, j]}
        assert declared == nonzero, f"{d.variable.name}: declared {sorted(declared)}, nonzero {sorted(nonzero)}"
    # FMI 3.0 declares the same, by value reference.
    for d2, d3 in zip(md.derivatives, md3.derivatives):
        assert sorted(v.name for v in d2.dependencies) == sorted(v.name for v in d3.dependencies)


def status_of(call):
    try:
        call()
        return 0
    except FMICallException as e:
        return e.status


def model_in_instantiated(version):
    path = dist_fmu("CranePlant") if version == 2 else fmi3_fmu("CranePlant")
    md = read_model_description(path)
    if version == 2:
        from fmpy.fmi2 import FMU2Model
        fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="CranePlant", instanceName="i")
    else:
        from fmpy.fmi3 import FMU3Model
        fmu = FMU3Model(guid=md.instantiationToken, unzipDirectory=extract(path), modelIdentifier="CranePlant",
                        instanceName="i")
    fmu.instantiate()
    return fmu


@pytest.mark.parametrize("version", [2, 3])
def test_the_arguments_are_checked_as_the_standard_says(version):
    name = f"fmi{version}GetDirectionalDerivative"
    ok, error = 0, 3
    ref_t = C.c_uint32 * 1
    out = (C.c_double * 1)()

    def caller(fmu):
        raw = getattr(fmu.dll, name)
        raw.restype = C.c_int
        c = C.c_void_p(fmu.component)

        def call(unknown, known, seed=(C.c_double * 1)(1.0), sensitivity=out, n_unknown=1, n_known=1, n_seed=1,
                 n_sens=1):
            if version == 2:
                return raw(c, unknown, C.c_size_t(n_unknown), known, C.c_size_t(n_known), seed, sensitivity)
            return raw(c, unknown, C.c_size_t(n_unknown), known, C.c_size_t(n_known), seed, C.c_size_t(n_seed),
                       sensitivity, C.c_size_t(n_sens))
        return call

    plant = Plant(version)
    call = caller(plant.fmu)
    der, state, tau = plant.derivatives[4], plant.states[1], plant.inputs[0]
    assert call(ref_t(der), ref_t(state)) == ok and out[0] != 0.0
    assert call(ref_t(der), ref_t(tau)) == ok and out[0] > 0.0, "a trolley torque accelerates the trolley"
    # NULL vectors with a length > 0.
    assert call(None, ref_t(state)) == error
    assert call(ref_t(der), None) == error
    assert call(ref_t(der), ref_t(state), seed=None) == error
    assert call(ref_t(der), ref_t(state), sensitivity=None) == error
    # Nothing asked: nothing to check.
    assert call(None, None, None, None, 0, 0, 0, 0) == ok
    # Unknowns must be state derivatives, knowns states or inputs; value references must exist.
    for unknown, known in [(plant.vr["y_L"], state), (state, state), (10_000, state), (der, plant.vr["m_L"]),
                           (der, der), (der, 10_000)]:
        assert call(ref_t(unknown), ref_t(known)) == error, (unknown, known)
    assert call(ref_t(der), ref_t(state), seed=(C.c_double * 1)(float("nan"))) == error
    if version == 3:
        # Scalar variables: a seed per known, a sensitivity per unknown.
        assert call(ref_t(der), ref_t(state), n_seed=2) == error
        assert call(ref_t(der), ref_t(state), n_sens=0) == error
    # Each fmiError put the instance into its error state, where the derivatives stay readable.
    assert call(ref_t(der), ref_t(state)) == ok
    plant.fmu.freeInstance()
    # A state that does not allow it: Instantiated (FMI 2.0 and 3.0 tables).
    fmu = model_in_instantiated(version)
    assert caller(fmu)(ref_t(der), ref_t(state)) == error
    fmu.freeInstance()
    # A Co-Simulation instance of the same archive declares none.
    cs = Plant(version, interface="CS")
    assert caller(cs.fmu)(ref_t(der), ref_t(state)) == error
    cs.fmu.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_an_fmu_state_taken_right_after_the_integrator_set_the_states_serialises_and_restores(version):
    """Model Exchange writes its outputs at the next Get after fmiSetContinuousStates; an FMU
    state taken before any Get must still carry the outputs of its model state (their
    deserialisation checks them bit for bit: it refused such a state before)."""
    plant = Plant(version)
    x, tau = POINTS[0]
    plant.at(x, tau)
    fmu = plant.fmu
    get, set_, free = ((fmu.getFMUstate, fmu.setFMUstate, fmu.freeFMUstate) if version == 2
                       else (fmu.getFMUState, fmu.setFMUState, fmu.freeFMUState))
    state = get()
    restored = fmu.deSerializeFMUstate(fmu.serializeFMUstate(state)) if version == 2 \
        else fmu.deserializeFMUState(fmu.serializeFMUState(state))
    y_t = fmu.getFloat64 if version == 3 else fmu.getReal
    plant.at(POINTS[1][0], POINTS[1][1])
    set_(restored)
    assert np.array_equal(plant.dx(), np.concatenate([x[4:], plant.dx()[4:]]))
    assert y_t([plant.vr["y_L"]])[0] == pytest.approx(x[0] + 4.85 * np.sin(x[1]) + x[2] * np.cos(x[3])
                                                      + 0.6 * np.sin(x[3]), abs=1e-12)
    free(state)
    free(restored)
    plant.free()
