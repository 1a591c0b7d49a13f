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


@pytest.fixture(scope="session")
def plant_fmu():
    return dist_fmu("CranePlant")
