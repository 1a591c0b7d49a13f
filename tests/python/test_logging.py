"""Logging as FMI 2.0 defines it, seen through fmpy with a logger that records every message:
fmi2Instantiate's loggingOn = true enables debug logging (the warnings, errors and the
model's own categories, not the per-call trace logCalls); fmi2SetDebugLogging(true,
categories) enables exactly the named categories, (true, none) all of them, (false, none)
none; an unknown category is refused with fmi2Error and a message naming the known ones.

The warning used: a tilt target of 25 degrees (phi_L_target = 0.436 rad) is beyond what the
drives can hold at the nominal 930 kg, so the controller clamps the reference and says so in
logStatusWarning; its value (inside the declared range of +-0.5 rad) is accepted."""
import ctypes
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free, printLogMessage)
from fmpy.logging import addLoggerProxy
from lxml import etree

from conftest import dist_fmu

TILT = 0.436  # rad, 25 degrees
H = 1e-3
WARNING, ERROR = 1, 3
# fmpy's native proxy (the one that formats the variadic message) calls one Python logger
# for the whole process, the last one registered: every callback registered stays alive
# here, and fmpy's printer is registered again when the module is done.
_REGISTERED = []


def register(callbacks):
    addLoggerProxy(ctypes.byref(callbacks))
    _REGISTERED.append(callbacks)


@pytest.fixture(scope="module", autouse=True)
def fmpys_printer_afterwards():
    yield
    printer = fmi2CallbackFunctions()
    printer.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    printer.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    printer.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    register(printer)


class Recorder:
    """fmi2CallbackFunctions whose logger records (status, category, message); fmpy's
    native proxy formats the variadic message, as for its default logger."""

    def __init__(self):
        self.messages = []

        def log(_env, _instance, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._log = fmi2CallbackLoggerTYPE(log)  # kept alive as long as the callbacks
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._log
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        register(self.callbacks)

    def of(self, category):
        return [m for m in self.messages if m[1] == category]

    def tilt_warnings(self):
        return [m for m in self.of("logStatusWarning") if m[0] == WARNING and "phi_L_target" in m[2]]


@pytest.fixture(scope="module")
def controller():
    path = dist_fmu("CraneController")
    return path, read_model_description(path), extract(path)


def instance(controller, name, logging_on, recorder):
    path, md, unzipdir = controller
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)
    fmu.instantiate(callbacks=recorder.callbacks, loggingOn=logging_on)
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def tilt_run(fmu, vr, steps=20):
    """The 25 degree target from the start, then a few steps."""
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr["phi_L_target"]], [TILT])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(steps):
        fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    fmu.terminate()
    fmu.freeInstance()


def test_the_model_description_says_what_logging_on_enables(controller):
    # fmpy reads the categories' names; their descriptions come from the XML itself.
    with zipfile.ZipFile(controller[0]) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    categories = {c.get("name"): c.get("description") for c in doc.findall("LogCategories/Category")}
    assert {"logStatusWarning", "logStatusError", "logStatusFatal", "logCalls", "logDesign"} <= set(categories)
    for name, description in categories.items():
        on = "off" if name == "logCalls" else "on"
        assert f"({on} with loggingOn = true" in description, (name, description)


def test_logging_on_shows_the_warning_and_not_every_call(controller):
    r = Recorder()
    fmu, vr = instance(controller, "on", True, r)
    tilt_run(fmu, vr)
    assert len(r.tilt_warnings()) == 1, r.messages
    assert "the reference goes to" in r.tilt_warnings()[0][2]
    assert r.of("logCalls") == [], r.messages[:5]
    # The design's own category is on too.
    assert r.of("logDesign"), r.messages


def test_logging_off_shows_nothing_but_errors(controller):
    r = Recorder()
    fmu, vr = instance(controller, "off", False, r)
    tilt_run(fmu, vr)
    assert r.messages == []


@pytest.mark.parametrize("logging_on", [False, True])
def test_named_categories_log_only_those(controller, logging_on):
    """Naming categories enables exactly those, whatever loggingOn was: after loggingOn =
    true the design's messages stop and the trace stays off."""
    r = Recorder()
    fmu, vr = instance(controller, f"warnings-{logging_on}", logging_on, r)
    fmu.setDebugLogging(True, ["logStatusWarning"])
    tilt_run(fmu, vr)
    assert len(r.tilt_warnings()) == 1, r.messages
    assert {m[1] for m in r.messages} == {"logStatusWarning"}, r.messages


def test_all_categories_include_the_trace_and_none_switch_everything_off(controller):
    r = Recorder()
    fmu, vr = instance(controller, "all", False, r)
    fmu.setDebugLogging(True, [])
    fmu.setupExperiment(startTime=0.0)
    assert any("fmi2SetupExperiment" in m[2] for m in r.of("logCalls")), r.messages
    fmu.setDebugLogging(False, [])
    before = len(r.messages)
    fmu.setReal([vr["phi_L_target"]], [TILT])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    assert r.messages[before:] == []
    # Errors still reach the logger.
    with pytest.raises(FMICallException):
        fmu.setReal([vr["m_L"]], [-1.0])
    assert any(m[0] == ERROR and "m_L = -1 refused" in m[2] for m in r.messages[before:]), r.messages[before:]
    fmu.freeInstance()


def test_an_unknown_category_is_refused_with_the_known_ones_and_changes_nothing(controller):
    r = Recorder()
    fmu, vr = instance(controller, "unknown", False, r)
    fmu.setDebugLogging(True, ["logStatusWarning"])
    with pytest.raises(FMICallException, match="fmi2SetDebugLogging"):
        fmu.setDebugLogging(True, ["logCalls", "logWarnings"])
    (status, category, message), = r.messages
    assert (status, category) == (ERROR, "logStatusError")
    assert "unknown log category 'logWarnings'" in message
    for known in ["logStatusWarning", "logStatusError", "logStatusFatal", "logCalls", "logDesign"]:
        assert known in message, message
    # fmi2Error puts the instance in the error state (FMI 2.0); fmi2Reset brings it back
    # with the categories it had.
    fmu.reset()
    tilt_run(fmu, vr)
    assert len(r.tilt_warnings()) == 1 and r.of("logCalls") == [], r.messages
