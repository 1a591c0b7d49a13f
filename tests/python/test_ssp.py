"""dist/Crane.ssp, the coupled system as SSP 1.0: valid against the SSP 1.0 schemas (the
normative XSDs fmpy ships), wired as the runner couples the FMUs, parameterised with the
runner's values, and run by two third-party tools (fmpy's SSP support, libcosim), each
agreeing with the runner's Jacobi master.

Tolerance 1e-8 (m, rad): all three masters call the same FMU binaries with the same inputs
in the same Jacobi order. What remains is (a) the runner's CSV, which carries 10
significant digits (up to 1e-9 m at y_L = 2 m), and (b) how each master forms the
communication point (k*h in double, libcosim from integer nanoseconds), a last-bit
difference which the encoder quantisation of the mismatch variant can turn into one count
at one step (measured: about 2e-9 rad). Both are rounding level, four orders of magnitude
below the encoder resolution (1e-4 m, 1.7e-4 rad) and far below the paper's 0.01 m."""
import csv
import pathlib
import subprocess
import sys
import tomllib
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.ssp import simulation as ssp_sim
from lxml import etree

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples"))
import fmpy_ssp  # noqa: E402

SSP = ROOT / "dist" / "Crane.ssp"
# The SSP 1.0 schemas as fmpy ships them.
SCHEMA = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
TOL = 1e-8
H = 1e-3
T_END = 16.0
T_TARGET = 1.0


def ssp_path():
    if not SSP.exists():
        raise FileNotFoundError(f"{SSP} is missing: run ./package.sh (the test command does) first")
    return str(SSP)


def archive():
    return zipfile.ZipFile(ssp_path())


def schema(name):
    return etree.XMLSchema(file=str(SCHEMA / name))


def runner_jacobi(tmp_path):
    """The runner's fig8 with the Jacobi master: {variant: rows keyed by rounded t}."""
    out = tmp_path / "runner"
    subprocess.run([str(ROOT / "target" / "release" / "cosim"), "fig8", "--master", "jacobi", "--out", str(out)],
                   check=True, capture_output=True)
    result = {}
    for variant in ["nominal", "mismatch"]:
        with open(out / f"fig8-{variant}.csv") as f:
            result[variant] = {round(float(r["t [s]"]), 6): (float(r["y_L [m]"]), float(r["phi_L [rad]"])) for r in csv.DictReader(f)}
    return result


def compare(samples, reference):
    """Largest differences in y_L and phi_L over the common time points."""
    worst_y = worst_phi = 0.0
    compared = 0
    for t, (y, phi) in samples.items():
        if t in reference:
            worst_y = max(worst_y, abs(y - reference[t][0]))
            worst_phi = max(worst_phi, abs(phi - reference[t][1]))
            compared += 1
    return compared, worst_y, worst_phi


def test_every_file_is_valid_against_the_ssp_1_0_schemas():
    ssd_schema, ssv_schema = schema("SystemStructureDescription.xsd"), schema("SystemStructureParameterValues.xsd")
    with archive() as z:
        names = z.namelist()
        assert {"SystemStructure.ssd", "Mismatch.ssd", "resources/CranePlant.fmu", "resources/CraneController.fmu"} <= set(names)
        ssds = [n for n in names if n.endswith(".ssd")]
        ssvs = [n for n in names if n.endswith(".ssv")]
        assert len(ssds) == 2 and len(ssvs) == 3
        for n in ssds:
            doc = etree.fromstring(z.read(n))
            assert ssd_schema.validate(doc), (n, ssd_schema.error_log)
        for n in ssvs:
            doc = etree.fromstring(z.read(n))
            assert ssv_schema.validate(doc), (n, ssv_schema.error_log)
        # The check can fail: a connector of an unknown kind, a parameter without a value.
        broken = etree.fromstring(z.read("SystemStructure.ssd"))
        broken.find(".//ssd:Connector", NS).set("kind", "sideways")
        assert not ssd_schema.validate(broken)
        broken = etree.fromstring(z.read(ssvs[0]))
        del broken.find(".//ssv:Real", NS).attrib["value"]
        assert not ssv_schema.validate(broken)


def test_the_connections_are_the_runners_and_wire_every_input():
    with archive() as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    ssp_connections = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                       for c in ssd.findall(".//ssd:Connection", NS)}
    # The runner's libcosim configuration comes from the same list.
    osp = etree.parse(str(ROOT / "dist" / "OspSystemStructure.xml")).getroot()
    ons = {"o": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
    osp_connections = set()
    for c in osp.findall(".//o:VariableConnection", ons):
        a, b = c.findall("o:Variable", ons)
        osp_connections.add((a.get("simulator"), a.get("name"), b.get("simulator"), b.get("name")))
    assert ssp_connections == osp_connections and len(ssp_connections) == 14
    md = {name: fmpy.read_model_description(str(ROOT / "dist" / f"{fmu}.fmu"))
          for name, fmu in [("plant", "CranePlant"), ("controller", "CraneController")]}
    causality = {name: {v.name: v.causality for v in d.modelVariables} for name, d in md.items()}
    for a, va, b, vb in ssp_connections:
        assert causality[a][va] == "output" and causality[b][vb] == "input", (a, va, b, vb)
    connected = {(b, vb) for _, _, b, vb in ssp_connections}
    for name, variables in causality.items():
        for var, c in variables.items():
            # The targets and the fault reset are the operator's inputs and a push on the load
            # the world's: not coupled; the hoist's torque and rope speed are coupled only when
            # hoisting (the SSP's fig8 keeps the rope fixed).
            operator = ("y_L_target", "phi_L_target", "l_R_target", "fault_reset")
            if c == "input" and var not in operator + ("tau_MH", "dl_R", "F_load"):
                assert (name, var) in connected, f"{name}.{var} is not connected"


def parameters(z, name):
    doc = etree.fromstring(z.read(name))
    out = {}
    for p in doc.findall(".//ssv:Parameter", NS):
        (value,) = list(p)
        kind = etree.QName(value).localname
        out[p.get("name")] = float(value.get("value")) if kind == "Real" else int(value.get("value"))
    return out


def test_the_parameter_sets_are_fig8_and_its_mismatch_variant():
    scenario = tomllib.loads((ROOT / "scenarios" / "fig8.toml").read_text())
    variant = tomllib.loads((ROOT / "scenarios" / "variants" / "mismatch.toml").read_text())
    starts = {v.name: float(v.start) for v in fmpy.read_model_description(str(ROOT / "dist" / "CranePlant.fmu")).modelVariables
              if v.type == "Real" and v.start is not None}
    with archive() as z:
        nominal = parameters(z, "resources/CranePlant-nominal.ssv")
        mismatch = parameters(z, "resources/CranePlant-mismatch.ssv")
        controller = parameters(z, "resources/CraneController-nominal.ssv")
        mismatch_ssd = etree.fromstring(z.read("Mismatch.ssd"))
    assert nominal == {k: float(v) for k, v in scenario["plant"].items()}
    assert controller == scenario["controller"]
    expected = dict(nominal)
    for name, factor in variant["factors"].items():
        expected[name] = nominal.get(name, starts[name]) * factor
    expected.update(variant["set"])
    assert mismatch == expected
    sources = {c.get("name"): c.find(".//ssd:ParameterBinding", NS).get("source") for c in mismatch_ssd.findall(".//ssd:Component", NS)}
    assert sources == {"plant": "resources/CranePlant-mismatch.ssv", "controller": "resources/CraneController-nominal.ssv"}


def test_fmpy_simulate_ssp_as_is_starts_every_input_at_zero_and_the_controller_refuses_l_R0_0(capfd):
    """fmpy 0.3.32's simulate_ssp sets every connector to 0.0 and feeds it to the inputs
    before the first step, without reading the outputs after initialisation; the controller
    takes the measured load mass 0 (a dead load cell: a load-mass fault) but rejects the
    measured rope length 0 (declared range 0.1..100 m); nothing in an SSP 1.0 archive
    changes that (fmpy reads no start value of a connector). examples/fmpy_ssp.py is the
    loop that runs it."""
    with pytest.raises(Exception, match="fmi2SetReal"):
        ssp_sim.simulate_ssp(ssp_path(), stop_time=0.01, step_size=H)
    out, err = capfd.readouterr()
    assert "l_R0 = 0 refused" in out + err


def fmpy_run(tmp_path, variant, stop_time=T_END):
    """The SSP through examples/fmpy_ssp.py: fmpy's SSP reader, FMU import and component
    step, in a Jacobi loop that initialises the connections from the outputs after
    initialisation; the variant is Mismatch.ssd's binding."""
    bindings = {"plant": "resources/CranePlant-mismatch.ssv"} if variant == "mismatch" else None
    return fmpy_ssp.simulate(ssp_path(), stop_time, H, targets=[(T_TARGET, 2.0)], bindings=bindings,
                             unzipdir=str(tmp_path / f"ssp-{variant}"))


def test_the_example_runs_the_ssp_and_the_load_reaches_its_target(tmp_path):
    """What the README shows: ten seconds of the archive's nominal system, the 2 m move
    starting at 1 s. At 10 s the load is where the runner's Jacobi master has it (the
    tolerance above), and there it has arrived: within 1 mm of the target (measured with the
    runner: 2.0000004 m; a tenth of the paper's steady error of 0.01 m)."""
    t_check = 10.0
    samples = fmpy_run(tmp_path, "nominal", stop_time=t_check)
    y, phi = samples[t_check]
    y_runner, phi_runner = runner_jacobi(tmp_path)["nominal"][t_check]
    print(f"t = {t_check} s: y_L = {y:.9f} m (runner {y_runner:.9f} m), phi_L = {phi:.2e} rad")
    assert abs(y - y_runner) < TOL and abs(phi - phi_runner) < TOL
    assert abs(y_runner - 2.0) < 1e-3
    assert samples[T_TARGET][0] < 1e-3, "the load waits for the target at 1 s"


@pytest.mark.parametrize("variant", ["nominal", "mismatch"])
def test_fmpy_runs_the_ssp_and_agrees_with_the_runners_jacobi_master(tmp_path, variant):
    samples = fmpy_run(tmp_path, variant)
    compared, worst_y, worst_phi = compare(samples, runner_jacobi(tmp_path)[variant])
    print(f"fmpy SSP vs Rust runner (Jacobi), fig8 {variant}, {compared} time points: {worst_y:.2e} m, {worst_phi:.2e} rad")
    assert compared >= 15999
    assert max(v[0] for v in samples.values()) > 1.99, "the load moved"
    assert worst_y < TOL and worst_phi < TOL


@pytest.mark.parametrize("variant", ["nominal", "mismatch"])
def test_libcosim_runs_the_ssp_and_agrees_with_the_runners_jacobi_master(tmp_path, variant):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ns = 1_000_000_000
    if variant == "nominal":
        path = ssp_path()  # libcosim unpacks the archive and reads SystemStructure.ssd
    else:
        # The variant: libcosim takes a .ssd file beside its resources.
        with archive() as z:
            z.extractall(tmp_path / "ssp")
        path = str(tmp_path / "ssp" / "Mismatch.ssd")
    ex = CosimExecution.from_ssp_file(path)
    assert ex.num_slaves() == 2
    plant = ex.slave_index_from_instance_name("plant")
    ctrl = ex.slave_index_from_instance_name("controller")
    names = lambda i: {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference for v in ex.slave_variables(i)}
    pv, cv = names(plant), names(ctrl)
    observer = CosimObserver.create_time_series(buffer_size=20000)
    ex.add_observer(observer)
    for name in ["y_L", "phi_L_exact"]:
        observer.start_time_series(plant, pv[name], CosimVariableType.REAL)
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator)
    assert ex.simulate_until(int(T_TARGET * ns))
    manipulator.slave_real_values(ctrl, [cv["y_L_target"]], [2.0])
    assert ex.simulate_until(int(T_END * ns))
    series = {}
    for name in ["y_L", "phi_L_exact"]:
        times, _, values = observer.time_series_real_samples(plant, pv[name], from_step=0, sample_count=17000)
        series[name] = dict(zip(np.round(np.array(times) / ns, 6), values))
    samples = {t: (series["y_L"][t], series["phi_L_exact"][t]) for t in series["y_L"]}
    compared, worst_y, worst_phi = compare(samples, runner_jacobi(tmp_path)[variant])
    print(f"libcosim SSP vs Rust runner (Jacobi), fig8 {variant}, {compared} time points: {worst_y:.2e} m, {worst_phi:.2e} rad")
    assert compared > 15000
    assert max(v[0] for v in samples.values()) > 1.99, "the load moved"
    assert worst_y < TOL and worst_phi < TOL


# The hoisting system: dist/CraneHoist.ssp, the work cycle's parameters.
SSP_HOIST = ROOT / "dist" / "CraneHoist.ssp"
HOIST_LINKS = {("plant", "dl_R", "controller", "dl_R"), ("controller", "tau_MH", "plant", "tau_MH")}


def connections_of(path):
    with zipfile.ZipFile(path) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    return {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
            for c in ssd.findall(".//ssd:Connection", NS)}


def values_of(z, name):
    """{name: value} of a parameter set, booleans as bool."""
    out = {}
    for p in etree.fromstring(z.read(name)).findall(".//ssv:Parameter", NS):
        (value,) = list(p)
        kind, text = etree.QName(value).localname, value.get("value")
        out[p.get("name")] = text == "true" if kind == "Boolean" else float(text) if kind == "Real" else int(text)
    return out


def test_the_hoisting_ssp_wires_the_hoist_and_carries_the_work_cycles_parameters():
    if not SSP_HOIST.exists():
        raise FileNotFoundError(f"{SSP_HOIST} is missing: run ./package.sh (the test command does) first")
    hoisting, fixed = connections_of(SSP_HOIST), connections_of(ssp_path())
    # The fixed-rope system's connections and the hoist's torque and rope speed: 16.
    assert hoisting == fixed | HOIST_LINKS and not HOIST_LINKS & fixed and len(hoisting) == 16
    ssd_schema, ssv_schema = schema("SystemStructureDescription.xsd"), schema("SystemStructureParameterValues.xsd")
    scenario = tomllib.loads((ROOT / "scenarios" / "hoist" / "hoist-work-cycle.toml").read_text())
    with zipfile.ZipFile(SSP_HOIST) as z:
        for n in z.namelist():
            if n.endswith(".ssd"):
                assert ssd_schema.validate(etree.fromstring(z.read(n))), (n, ssd_schema.error_log)
            if n.endswith(".ssv"):
                assert ssv_schema.validate(etree.fromstring(z.read(n))), (n, ssv_schema.error_log)
        plant = values_of(z, "resources/CranePlant-nominal.ssv")
        controller = values_of(z, "resources/CraneController-nominal.ssv")
    assert plant == {k: float(v) if not isinstance(v, bool) else v for k, v in scenario["plant"].items()}
    # The controller starts at the plant's rope and load (the runner sets them before its
    # initialisation; an SSP master couples only after it).
    assert controller == dict(scenario["controller"], l_R0=plant["l_R0"], m_L=plant["m_L"]) and controller["hoist"] is True


def test_fmpy_runs_the_hoisting_ssp_as_the_runners_jacobi_master_does(tmp_path):
    """The work cycle's first move through dist/CraneHoist.ssp in fmpy (examples/fmpy_ssp.py):
    lifting 6 -> 3 m while the load travels 5 m, both from 1 s. Over its first 12 s the load
    and the rope are where the runner's Jacobi master has them, within the tolerance above;
    the rope has left 6 m (the hoist drives it: without the tau_MH connection the load would
    drop to the lower end stop)."""
    stop = 12.0
    samples = fmpy_ssp.simulate(str(SSP_HOIST), stop, H, targets=[(1.0, 5.0)], unzipdir=str(tmp_path / "ssp-hoist"),
                                inputs=[(1.0, "controller", "l_R_target", 3.0)], record=("y_L", "phi_L_exact", "l_R"))
    out = tmp_path / "runner-hoist"
    subprocess.run([str(ROOT / "target" / "release" / "cosim"), "--scenarios", str(ROOT / "scenarios" / "hoist"),
                    "hoist-work-cycle", "--master", "jacobi", "--out", str(out)], check=True, capture_output=True)
    with open(out / "hoist-work-cycle-nominal.csv") as f:
        reference = {round(float(r["t [s]"]), 6): (float(r["y_L [m]"]), float(r["phi_L [rad]"]), float(r["l_R [m]"]))
                     for r in csv.DictReader(f) if float(r["t [s]"]) <= stop + 1e-9}
    worst = [0.0, 0.0, 0.0]
    compared = 0
    for t, values in samples.items():
        if t in reference:
            worst = [max(w, abs(a - b)) for w, a, b in zip(worst, values, reference[t])]
            compared += 1
    print(f"fmpy hoisting SSP vs Rust runner (Jacobi), {compared} time points: y_L {worst[0]:.2e} m, "
          f"phi_L {worst[1]:.2e} rad, l_R {worst[2]:.2e} m")
    assert compared >= 11999
    assert max(worst) < TOL, worst
    assert samples[stop][2] < 3.5 and samples[1.0][2] > 5.999, "the rope is lifted, not before the target"
    assert samples[stop][0] > 4.5, "the load travels while lifting"
