/* The CraneController functions under their FMI2_FUNCTION_PREFIX names, declared by the official
 * fmi2Functions.h. */
#define FMI2_FUNCTION_PREFIX CraneController_
#include "fmi2Functions.h"
#include "fmu_api.h"

const FmuApi crane_controller_api = {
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
