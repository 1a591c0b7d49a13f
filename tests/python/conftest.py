import functools
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(pathlib.Path(__file__).parent))


def dist_fmu(name):
    path = ROOT / "dist" / f"{name}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run ./package.sh (the test command does) first")
    return str(path)


@functools.cache
def measurements():
    """The measurements as the FMUs declare them: the plant's outputs that the controller has
    as inputs, in the plant's order (q = [y_T, phi_R, b_C, phi_L], then q')."""
    from fmpy import read_model_description

    plant = read_model_description(dist_fmu("CranePlant"))
    controller = {v.name: v for v in read_model_description(dist_fmu("CraneController")).modelVariables}
    names = [v.name for v in plant.modelVariables
             if v.causality == "output" and v.name in controller and controller[v.name].causality == "input"
             # The rope speed is the hoist's, wired only when hoisting.
             and v.name != "dl_R"]
    assert len(names) == 8, names
    return names


@pytest.fixture(scope="session")
def plant_fmu():
    return dist_fmu("CranePlant")
