"""What a newcomer reads: the wiring in the FMUs' documentation and in the README is the
runner's list of connections with matching units; the documentation carries the sketch,
equations and a first experiment; `feedforward` is an Enumeration accessed as FMI 2.0 says
(fmi2SetInteger/fmi2GetInteger); `cosim --help`; CSV headers with the FMUs' units."""
import html
import re
import subprocess
import zipfile

import fmpy
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from lxml import etree

from conftest import ROOT, dist_fmu

COSIM = str(ROOT / "target" / "release" / "cosim")
WIRE = re.compile(r'<tr class="wire"><td><code>(\w+)\.([\w\[\]]+)</code></td><td><code>(\w+)\.([\w\[\]]+)</code></td><td>([^<]*)</td>')


def connections():
    """(from, variable, to, variable) of dist/OspSystemStructure.xml, which the runner
    writes from the list of connections it uses."""
    doc = etree.parse(str(ROOT / "dist" / "OspSystemStructure.xml"))
    out = set()
    for c in doc.iter("{*}VariableConnection"):
        a, b = [(v.get("simulator"), v.get("name")) for v in c.iter("{*}Variable")]
        out.add((*a, *b))
    return out


def units():
    u = {}
    for sim, name in [("plant", "CranePlant"), ("controller", "CraneController")]:
        md = fmpy.read_model_description(dist_fmu(name))
        # A Boolean has no unit: an empty cell.
        u.update({(sim, v.name): v.unit or "" for v in md.modelVariables})
    return u


def documentation(name):
    with zipfile.ZipFile(dist_fmu(name)) as z:
        return z.read("documentation/index.html").decode()


@pytest.mark.parametrize("name", ["CranePlant", "CraneController"])
def test_the_documentation_has_sketch_equations_wiring_and_a_first_experiment(name):
    doc = documentation(name)
    for part in ["<svg", "φ_R", "Equations in brief", "A first experiment", "simulate_fmu(", "Wiring"]:
        assert part in doc, part
    rows = {(a, va, b, vb): unit for a, va, b, vb, unit in WIRE.findall(doc)}
    assert set(rows) == connections(), "the wiring table is the runner's list of connections"
    u = units()
    for (a, va, b, vb), unit in rows.items():
        assert u[(a, va)] == u[(b, vb)] == unit, (a, va, b, vb)


def test_the_readme_wiring_table_is_the_runners():
    readme = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\| `(\w+)\.([\w\[\]]+)` \| `(\w+)\.([\w\[\]]+)` \| ([^|]+) \|", readme, re.M)
    assert {r[:4] for r in rows} == connections()
    u = units()
    for a, va, b, vb, unit in rows:
        assert u[(a, va)] == u[(b, vb)] == unit.strip(), (a, va, b, vb)


def test_the_readme_says_how_to_cite_and_license():
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert "Aschemann, O. Sawodny, E. P. Hofer: *Trajectory control of crane load position and inclination*" in readme
    assert "docs/crane.svg" in readme and (ROOT / "docs" / "crane.svg").exists()
    assert "Apache License" in (ROOT / "LICENSE-APACHE").read_text()
    assert "Permission is hereby granted, free of charge" in (ROOT / "LICENSE-MIT").read_text()


def test_feedforward_is_an_enumeration_set_and_read_as_integer():
    path = dist_fmu("CraneController")
    md = fmpy.read_model_description(path)
    v = {x.name: x for x in md.modelVariables}["feedforward"]
    assert v.type == "Enumeration" and v.declaredType.name == "Feedforward"
    unzip = fmpy.extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="CraneController", instanceName="e")
    fmu.instantiate()
    try:
        for item in v.declaredType.items:
            fmu.setInteger([v.valueReference], [int(item.value)])
        with pytest.raises(FMICallException):
            fmu.setInteger([v.valueReference], [3])
        with pytest.raises(FMICallException):
            fmu.setReal([v.valueReference], [1.0])
    finally:
        fmu.freeInstance()
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="CraneController", instanceName="e")
    fmu.instantiate()
    try:
        fmu.setInteger([v.valueReference], [1])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        assert fmu.getInteger([v.valueReference]) == [1]
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_cosim_help_goes_to_stdout_and_errors_to_stderr():
    r = subprocess.run([COSIM, "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("usage: cosim") and "--master" in r.stdout and r.stderr == ""
    r = subprocess.run([COSIM, "--bogus"], capture_output=True, text=True)
    assert r.returncode == 2 and "unknown option --bogus" in r.stderr and "usage: cosim" in r.stderr and r.stdout == ""


def test_csv_headers_carry_the_fmus_units(tmp_path):
    subprocess.run([COSIM, "fig8", "fig3", "--out", str(tmp_path)], check=True, capture_output=True)
    u = units()
    # Trace columns named after an FMU variable carry its unit; errors that of the variable.
    owner = {"y_L": "plant", "phi_L": "plant", "y_T": "plant", "phi_R": "plant", "b_C": "plant", "tau_MT": "controller",
             "tau_MC": "controller", "F_FT_hat": "controller", "F_FC_hat": "controller", "y_L_ref": "controller", "phi_L_ref": "controller"}
    same_as = {"e_y": ("plant", "y_L"), "e_phi": ("plant", "phi_L")}
    header = (tmp_path / "fig8-mismatch.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t [s]"
    for h in header[1:]:
        name, unit = re.fullmatch(r"(\S+) \[(.+)\]", h).groups()
        assert unit == u[same_as.get(name, (owner.get(name), name))], h
    gains = (tmp_path / "fig3.csv").read_text().splitlines()[0].split(",")
    assert gains[1:3] == ["m_L [kg]", "l_R0 [m]"]
    for h in gains[3:]:
        name, unit = re.fullmatch(r"(\S+) \[(.+)\]", h).groups()
        assert unit == u[("controller", name)], h
    svg = (tmp_path / "fig8-mismatch.svg").read_text()
    assert "+limit 20 N.m" in svg and "-limit 5 N.m" in svg and "observer estimates" in svg
