/* Signature conformance of one model's exported FMI functions with the official headers.
 *
 * Compiled once per model with -DFMI2_FUNCTION_PREFIX=<ModelIdentifier>_ and an include path
 * holding two headers that cbindgen generates from the Rust code (see test_c_static.py):
 *   rust_fmi2_types.h      the fmu crate's FMI types, prefixed Rust_
 *   rust_fmi2_functions.h  the functions export_fmu! writes for this model, in those types
 * The official fmi2Functions.h declares the same functions first; a parameter or return
 * type that differs in the Rust code then makes the second declaration conflict, and gcc
 * stops. Linked against the static bundle, so every function also has to exist. */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "rust_fmi2_functions.h"

/* C99 has no static_assert: an array of negative size does not compile. */
#define SAME(name, condition) typedef char name[(condition) ? 1 : -1]

/* fmi2CallbackFunctions is passed by pointer, so its layout has to match field by field. */
SAME(callbacks_size, sizeof(Rust_fmi2CallbackFunctions) == sizeof(fmi2CallbackFunctions));
SAME(logger_at, offsetof(Rust_fmi2CallbackFunctions, logger) == offsetof(fmi2CallbackFunctions, logger));
SAME(allocate_at, offsetof(Rust_fmi2CallbackFunctions, allocateMemory) == offsetof(fmi2CallbackFunctions, allocateMemory));
SAME(free_at, offsetof(Rust_fmi2CallbackFunctions, freeMemory) == offsetof(fmi2CallbackFunctions, freeMemory));
SAME(step_finished_at, offsetof(Rust_fmi2CallbackFunctions, stepFinished) == offsetof(fmi2CallbackFunctions, stepFinished));
SAME(environment_at,
     offsetof(Rust_fmi2CallbackFunctions, componentEnvironment) == offsetof(fmi2CallbackFunctions, componentEnvironment));

/* fmi2EventInfo is passed by pointer to fmi2NewDiscreteStates: the same layout too. */
SAME(event_info_size, sizeof(Rust_fmi2EventInfo) == sizeof(fmi2EventInfo));
SAME(needed_at, offsetof(Rust_fmi2EventInfo, newDiscreteStatesNeeded) == offsetof(fmi2EventInfo, newDiscreteStatesNeeded));
SAME(terminate_at, offsetof(Rust_fmi2EventInfo, terminateSimulation) == offsetof(fmi2EventInfo, terminateSimulation));
SAME(nominals_at,
     offsetof(Rust_fmi2EventInfo, nominalsOfContinuousStatesChanged) == offsetof(fmi2EventInfo, nominalsOfContinuousStatesChanged));
SAME(values_at,
     offsetof(Rust_fmi2EventInfo, valuesOfContinuousStatesChanged) == offsetof(fmi2EventInfo, valuesOfContinuousStatesChanged));
SAME(time_defined_at, offsetof(Rust_fmi2EventInfo, nextEventTimeDefined) == offsetof(fmi2EventInfo, nextEventTimeDefined));
SAME(time_at, offsetof(Rust_fmi2EventInfo, nextEventTime) == offsetof(fmi2EventInfo, nextEventTime));

/* The field types: assigning a pointer of another function type fails under -Werror. */
static void callback_fields_have_the_official_types(fmi2CallbackFunctions *official, const Rust_fmi2CallbackFunctions *ours) {
    official->logger = ours->logger;
    official->allocateMemory = ours->allocateMemory;
    official->freeMemory = ours->freeMemory;
    official->stepFinished = ours->stepFinished;
    official->componentEnvironment = ours->componentEnvironment;
}

/* Every function, converted from its official declaration (the linker needs each one). */
typedef void (*AnyFunction)(void);
static const AnyFunction exported[] = {
    (AnyFunction)fmi2GetTypesPlatform, (AnyFunction)fmi2GetVersion, (AnyFunction)fmi2SetDebugLogging,
    (AnyFunction)fmi2Instantiate, (AnyFunction)fmi2FreeInstance, (AnyFunction)fmi2SetupExperiment,
    (AnyFunction)fmi2EnterInitializationMode, (AnyFunction)fmi2ExitInitializationMode, (AnyFunction)fmi2Terminate,
    (AnyFunction)fmi2Reset, (AnyFunction)fmi2GetReal, (AnyFunction)fmi2GetInteger, (AnyFunction)fmi2GetBoolean,
    (AnyFunction)fmi2GetString, (AnyFunction)fmi2SetReal, (AnyFunction)fmi2SetInteger, (AnyFunction)fmi2SetBoolean,
    (AnyFunction)fmi2SetString, (AnyFunction)fmi2GetFMUstate, (AnyFunction)fmi2SetFMUstate, (AnyFunction)fmi2FreeFMUstate,
    (AnyFunction)fmi2SerializedFMUstateSize, (AnyFunction)fmi2SerializeFMUstate, (AnyFunction)fmi2DeSerializeFMUstate,
    (AnyFunction)fmi2GetDirectionalDerivative, (AnyFunction)fmi2SetRealInputDerivatives,
    (AnyFunction)fmi2GetRealOutputDerivatives, (AnyFunction)fmi2DoStep, (AnyFunction)fmi2CancelStep, (AnyFunction)fmi2GetStatus,
    (AnyFunction)fmi2GetRealStatus, (AnyFunction)fmi2GetIntegerStatus, (AnyFunction)fmi2GetBooleanStatus,
    (AnyFunction)fmi2GetStringStatus,
#ifdef CRANE_MODEL_EXCHANGE
    (AnyFunction)fmi2EnterEventMode, (AnyFunction)fmi2NewDiscreteStates, (AnyFunction)fmi2EnterContinuousTimeMode,
    (AnyFunction)fmi2CompletedIntegratorStep, (AnyFunction)fmi2SetTime, (AnyFunction)fmi2SetContinuousStates,
    (AnyFunction)fmi2GetDerivatives, (AnyFunction)fmi2GetEventIndicators, (AnyFunction)fmi2GetContinuousStates,
    (AnyFunction)fmi2GetNominalsOfContinuousStates,
#endif
};

/* The Co-Simulation and common functions; a model with Model Exchange has ten more. */
#ifdef CRANE_MODEL_EXCHANGE
#define EXPECTED_FUNCTIONS 44
#else
#define EXPECTED_FUNCTIONS 34
#endif

int main(void) {
    fmi2CallbackFunctions official;
    const Rust_fmi2CallbackFunctions ours = {0};
    callback_fields_have_the_official_types(&official, &ours);
    size_t present = 0;
    for (size_t i = 0; i < sizeof exported / sizeof exported[0]; i++) present += exported[i] != NULL;
    /* Called through the official declarations: the values the standard fixes. */
    printf("%zu functions, version %s, platform %s\n", present, fmi2GetVersion(), fmi2GetTypesPlatform());
    return present == EXPECTED_FUNCTIONS && strcmp(fmi2GetVersion(), fmi2Version) == 0 &&
                   strcmp(fmi2GetTypesPlatform(), fmi2TypesPlatform) == 0
               ? 0
               : 1;
}
