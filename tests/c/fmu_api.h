/* The FMI 2.0 functions of one statically named FMU, as pointers typed by the official
 * fmi2FunctionTypes.h. fmu_side.c, compiled once per FMU, fills one table with its prefixed functions
 * (FMI2_FUNCTION_PREFIX), so that two FMUs link into one program. */
#ifndef FMU_API_H
#define FMU_API_H
#include "fmi2FunctionTypes.h"

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization_mode;
    fmi2ExitInitializationModeTYPE *exit_initialization_mode;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
} FmuApi;

extern const FmuApi crane_plant_api;
extern const FmuApi crane_controller_api;
#endif
