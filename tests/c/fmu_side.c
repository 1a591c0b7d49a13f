/* One FMU's functions under their FMI2_FUNCTION_PREFIX names, declared by the official
 * fmi2Functions.h, gathered in a table. Compiled once per FMU with
 * -DFMI2_FUNCTION_PREFIX=<ModelIdentifier>_ -DFMU_API=<table name>. */
#include "fmi2Functions.h"
#include "fmu_api.h"

const FmuApi FMU_API = {
    fmi2Instantiate,
    fmi2FreeInstance,
    fmi2SetupExperiment,
    fmi2EnterInitializationMode,
    fmi2ExitInitializationMode,
    fmi2Terminate,
    fmi2GetReal,
    fmi2SetReal,
    fmi2DoStep,
};
