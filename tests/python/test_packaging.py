"""The .fmu archives as files: contents, schema validity, exported symbols, reproducibility."""
import hashlib
import os
import pathlib
import subprocess
import tempfile
import zipfile

import fmpy
import pytest
from lxml import etree

from conftest import ROOT, dist_fmu

MODELS = {"CranePlant": ("package-plant", "libcrane_plant.so"),
          "CraneController": ("package-controller", "libcrane_controller.so")}
XSD = pathlib.Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"


@pytest.fixture(scope="module")
def schema():
    return etree.XMLSchema(file=str(XSD))


@pytest.mark.parametrize("model", MODELS)
def test_archive_holds_description_binary_and_documentation(model):
    with zipfile.ZipFile(dist_fmu(model)) as z:
        names = sorted(z.namelist())
        assert names == sorted(["modelDescription.xml", f"binaries/linux64/{model}.so", "documentation/index.html"])
        for info in z.infolist():
            assert info.date_time == (1980, 1, 1, 0, 0, 0), "fixed timestamps make the archive reproducible"
        html = z.read("documentation/index.html").decode()
        md = fmpy.read_model_description(dist_fmu(model))
        for v in md.modelVariables:
            assert f"<code>{v.name}</code>" in html, v.name
        assert md.guid in html


@pytest.mark.parametrize("model", MODELS)
def test_model_description_is_valid_against_the_official_schema(model, schema):
    with zipfile.ZipFile(dist_fmu(model)) as z:
        xml = z.read("modelDescription.xml")
    doc = etree.fromstring(xml)
    assert schema.validate(doc), schema.error_log
    # The check can fail: the same document with an invalid causality is refused.
    broken = etree.fromstring(xml)
    broken.find("ModelVariables/ScalarVariable").set("causality", "sideways")
    assert not schema.validate(broken)


@pytest.mark.parametrize("model", MODELS)
def test_the_binary_exports_only_the_fmi2_functions(model):
    with zipfile.ZipFile(dist_fmu(model)) as z, tempfile.TemporaryDirectory() as tmp:
        so = z.extract(f"binaries/linux64/{model}.so", tmp)
        out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True, text=True).stdout
    symbols = sorted(line.split()[-1] for line in out.splitlines() if line.strip())
    # 34 of Co-Simulation and the common ones; the plant's Model Exchange adds 10.
    assert len(symbols) == (44 if model == "CranePlant" else 34), symbols
    assert all(s.startswith("fmi2") for s in symbols), [s for s in symbols if not s.startswith("fmi2")]
    for required in ["fmi2Instantiate", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStringStatus", "fmi2DeSerializeFMUstate"]:
        assert required in symbols
    model_exchange = {"fmi2SetTime", "fmi2GetDerivatives", "fmi2NewDiscreteStates", "fmi2CompletedIntegratorStep"}
    assert model_exchange <= set(symbols) if model == "CranePlant" else not model_exchange & set(symbols)


@pytest.mark.parametrize("model", MODELS)
def test_packaging_twice_gives_the_same_bytes(model):
    packager, library = MODELS[model]
    with zipfile.ZipFile(dist_fmu(model)) as z:
        packed = z.read(f"binaries/linux64/{model}.so")
    # The library package.sh packed: the glibc 2.17 build (cargo-zigbuild) or the native one.
    builds = [ROOT / "target" / "x86_64-unknown-linux-gnu" / "release" / library, ROOT / "target" / "release" / library]
    built = next((b for b in builds if b.exists() and b.read_bytes() == packed), None)
    assert built is not None, "the packed binary is one of the builds"
    with tempfile.TemporaryDirectory() as tmp:
        again = os.path.join(tmp, f"{model}.fmu")
        subprocess.run([str(ROOT / "target" / "release" / packager), str(built), again], check=True)
        digest = lambda p: hashlib.sha256(pathlib.Path(p).read_bytes()).hexdigest()
        assert digest(again) == digest(dist_fmu(model))
