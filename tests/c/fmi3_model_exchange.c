/* An FMI 3.0 Model Exchange host for the plant, written against the official fmi3 headers, for
 * valgrind memcheck: it loads the library, integrates with explicit Euler steps and its own
 * event handling (the carriage is pushed onto its end stop and pulled off again), reads the
 * Jacobian through fmi3GetDirectionalDerivative every step, saves, serialises and restores an
 * FMU state, makes the hostile calls of the contract tests (NULL vectors, wrong lengths, NaN
 * states, unknown value references, calls in states that do not allow them, a bad token) and
 * frees everything. Exit code 0 when every status was the expected one.
 *
 * usage: fmi3_model_exchange LIBRARY TOKEN VR_TAU_MT VR_TAU_MC VR_STATE0..VR_STATE7 VR_DER0..VR_DER7
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

#define NX 8
#define NZ 6

static int failures = 0;
static int messages = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    if (status >= fmi3Warning) {
        fprintf(stderr, "[%d] %s: %s\n", (int)status, category, message);
    }
    messages++;
}

static void *lib;

static void *symbol(const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "missing %s\n", name);
        exit(2);
    }
    return f;
}

#define FN(name) static name##TYPE *name
FN(fmi3InstantiateModelExchange);
FN(fmi3FreeInstance);
FN(fmi3EnterInitializationMode);
FN(fmi3ExitInitializationMode);
FN(fmi3UpdateDiscreteStates);
FN(fmi3EnterContinuousTimeMode);
FN(fmi3EnterEventMode);
FN(fmi3SetTime);
FN(fmi3SetContinuousStates);
FN(fmi3GetContinuousStates);
FN(fmi3GetContinuousStateDerivatives);
FN(fmi3GetEventIndicators);
FN(fmi3GetNominalsOfContinuousStates);
FN(fmi3CompletedIntegratorStep);
FN(fmi3GetDirectionalDerivative);
FN(fmi3SetFloat64);
FN(fmi3GetFloat64);
FN(fmi3GetFMUState);
FN(fmi3SetFMUState);
FN(fmi3FreeFMUState);
FN(fmi3SerializedFMUStateSize);
FN(fmi3SerializeFMUState);
FN(fmi3DeserializeFMUState);
FN(fmi3Terminate);
FN(fmi3Reset);
FN(fmi3DoStep);

#define LOAD(name) name = (name##TYPE *)symbol(#name)

static void expect(const char *what, fmi3Status got, fmi3Status want) {
    if (got != want) {
        fprintf(stderr, "%s: status %d, expected %d\n", what, (int)got, (int)want);
        failures++;
    }
}

static fmi3ValueReference tau[2], states[NX], derivatives[NX];

/* Event mode until the iteration settles, then continuous-time mode. */
static void settle(fmi3Instance c) {
    fmi3Boolean need = fmi3True, terminate, nominals, values, defined;
    fmi3Float64 next;
    int passes = 0;
    while (need && passes < 10) {
        expect("fmi3UpdateDiscreteStates", fmi3UpdateDiscreteStates(c, &need, &terminate, &nominals, &values, &defined, &next), fmi3OK);
        passes++;
    }
    if (passes != 1) {
        fprintf(stderr, "the event iteration took %d passes\n", passes);
        failures++;
    }
    expect("fmi3EnterContinuousTimeMode", fmi3EnterContinuousTimeMode(c), fmi3OK);
}

/* Explicit Euler over n steps of h with the carriage torque u_c; returns the events seen. */
static int integrate(fmi3Instance c, double *t, int n, double h, double u_c) {
    double x[NX], dx[NX], z[NZ], z_prev[NZ], jac[NX], seed = 1.0;
    int events = 0;
    expect("fmi3SetFloat64 tau_MC", fmi3SetFloat64(c, &tau[1], 1, &u_c, 1), fmi3OK);
    expect("fmi3GetEventIndicators", fmi3GetEventIndicators(c, z_prev, NZ), fmi3OK);
    for (int k = 0; k < n; k++) {
        expect("fmi3GetContinuousStates", fmi3GetContinuousStates(c, x, NX), fmi3OK);
        expect("fmi3GetContinuousStateDerivatives", fmi3GetContinuousStateDerivatives(c, dx, NX), fmi3OK);
        for (int j = 0; j < NX + 2; j++) {
            fmi3ValueReference known = j < NX ? states[j] : tau[j - NX];
            expect("fmi3GetDirectionalDerivative",
                   fmi3GetDirectionalDerivative(c, derivatives, NX, &known, 1, &seed, 1, jac, NX), fmi3OK);
            for (int i = 0; i < NX; i++) {
                if (!isfinite(jac[i])) {
                    fprintf(stderr, "Jacobian entry (%d, %d) = %g\n", i, j, jac[i]);
                    failures++;
                }
            }
        }
        for (int i = 0; i < NX; i++) {
            x[i] += h * dx[i];
        }
        *t += h;
        expect("fmi3SetTime", fmi3SetTime(c, *t), fmi3OK);
        expect("fmi3SetContinuousStates", fmi3SetContinuousStates(c, x, NX), fmi3OK);
        expect("fmi3GetEventIndicators", fmi3GetEventIndicators(c, z, NZ), fmi3OK);
        int crossed = 0;
        for (int i = 0; i < NZ; i++) {
            crossed |= (z_prev[i] > 0) != (z[i] > 0);
        }
        fmi3Boolean enter = fmi3False, terminate = fmi3False;
        expect("fmi3CompletedIntegratorStep", fmi3CompletedIntegratorStep(c, fmi3True, &enter, &terminate), fmi3OK);
        if (crossed) {
            events++;
            expect("fmi3EnterEventMode", fmi3EnterEventMode(c), fmi3OK);
            settle(c);
        }
        expect("fmi3GetEventIndicators", fmi3GetEventIndicators(c, z_prev, NZ), fmi3OK);
    }
    return events;
}

static void fmu_state_round_trip(fmi3Instance c) {
    fmi3FMUState s = NULL, copy = NULL;
    size_t size = 0;
    expect("fmi3GetFMUState", fmi3GetFMUState(c, &s), fmi3OK);
    expect("fmi3SerializedFMUStateSize", fmi3SerializedFMUStateSize(c, s, &size), fmi3OK);
    fmi3Byte *bytes = malloc(size);
    expect("fmi3SerializeFMUState", fmi3SerializeFMUState(c, s, bytes, size), fmi3OK);
    expect("fmi3DeserializeFMUState", fmi3DeserializeFMUState(c, bytes, size, &copy), fmi3OK);
    /* A truncated serialisation is refused. */
    fmi3FMUState bad = NULL;
    expect("fmi3DeserializeFMUState truncated", fmi3DeserializeFMUState(c, bytes, size / 2, &bad), fmi3Error);
    free(bytes);
    expect("fmi3SetFMUState", fmi3SetFMUState(c, copy), fmi3OK);
    expect("fmi3FreeFMUState", fmi3FreeFMUState(c, &s), fmi3OK);
    /* copy is left to fmi3FreeInstance, which frees the states the host did not. */
}

/* The hostile calls; each puts the instance into its error state, which fmi3Reset leaves. */
static void hostile(fmi3Instance c) {
    double x[NX], dx[NX], z[NZ], out[NX], seed = 1.0, nan_x[NX];
    fmi3ValueReference unknown_vr = 100000, parameter_vr = 23;
    expect("GetContinuousStates(NULL)", fmi3GetContinuousStates(c, NULL, NX), fmi3Error);
    expect("GetContinuousStateDerivatives(NULL)", fmi3GetContinuousStateDerivatives(c, NULL, NX), fmi3Error);
    expect("GetEventIndicators(wrong length)", fmi3GetEventIndicators(c, z, NZ - 1), fmi3Error);
    expect("GetNominals(wrong length)", fmi3GetNominalsOfContinuousStates(c, x, NX + 1), fmi3Error);
    expect("GetContinuousStateDerivatives(wrong length)", fmi3GetContinuousStateDerivatives(c, dx, 3), fmi3Error);
    for (int i = 0; i < NX; i++) {
        nan_x[i] = NAN;
    }
    expect("SetContinuousStates(NaN)", fmi3SetContinuousStates(c, nan_x, NX), fmi3Error);
    expect("GetDirectionalDerivative(NULL unknowns)",
           fmi3GetDirectionalDerivative(c, NULL, NX, &states[0], 1, &seed, 1, out, NX), fmi3Error);
    expect("GetDirectionalDerivative(NULL sensitivity)",
           fmi3GetDirectionalDerivative(c, derivatives, NX, &states[0], 1, &seed, 1, NULL, NX), fmi3Error);
    expect("GetDirectionalDerivative(unknown value reference)",
           fmi3GetDirectionalDerivative(c, &unknown_vr, 1, &states[0], 1, &seed, 1, out, 1), fmi3Error);
    expect("GetDirectionalDerivative(known parameter)",
           fmi3GetDirectionalDerivative(c, derivatives, NX, &parameter_vr, 1, &seed, 1, out, NX), fmi3Error);
    expect("GetDirectionalDerivative(nSeed != nKnowns)",
           fmi3GetDirectionalDerivative(c, derivatives, NX, &states[0], 1, &seed, 2, out, NX), fmi3Error);
    expect("DoStep on Model Exchange", fmi3DoStep(c, 0.0, 1e-3, fmi3False, NULL, NULL, NULL, NULL), fmi3Error);
    expect("ExitInitializationMode in the error state", fmi3ExitInitializationMode(c), fmi3Error);
    expect("fmi3Reset", fmi3Reset(c), fmi3OK);
    /* After the reset: Instantiated, where the integrator's calls are refused. */
    expect("SetTime in Instantiated", fmi3SetTime(c, 0.0), fmi3Error);
    expect("fmi3Reset", fmi3Reset(c), fmi3OK);
}

int main(int argc, char **argv) {
    if (argc != 5 + 2 * NX) {
        fprintf(stderr, "usage: %s LIBRARY TOKEN VR_TAU_MT VR_TAU_MC VR_STATES(8) VR_DERIVATIVES(8)\n", argv[0]);
        return 2;
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    LOAD(fmi3InstantiateModelExchange);
    LOAD(fmi3FreeInstance);
    LOAD(fmi3EnterInitializationMode);
    LOAD(fmi3ExitInitializationMode);
    LOAD(fmi3UpdateDiscreteStates);
    LOAD(fmi3EnterContinuousTimeMode);
    LOAD(fmi3EnterEventMode);
    LOAD(fmi3SetTime);
    LOAD(fmi3SetContinuousStates);
    LOAD(fmi3GetContinuousStates);
    LOAD(fmi3GetContinuousStateDerivatives);
    LOAD(fmi3GetEventIndicators);
    LOAD(fmi3GetNominalsOfContinuousStates);
    LOAD(fmi3CompletedIntegratorStep);
    LOAD(fmi3GetDirectionalDerivative);
    LOAD(fmi3SetFloat64);
    LOAD(fmi3GetFloat64);
    LOAD(fmi3GetFMUState);
    LOAD(fmi3SetFMUState);
    LOAD(fmi3FreeFMUState);
    LOAD(fmi3SerializedFMUStateSize);
    LOAD(fmi3SerializeFMUState);
    LOAD(fmi3DeserializeFMUState);
    LOAD(fmi3Terminate);
    LOAD(fmi3Reset);
    LOAD(fmi3DoStep);
    const char *token = argv[2];
    tau[0] = (fmi3ValueReference)atoi(argv[3]);
    tau[1] = (fmi3ValueReference)atoi(argv[4]);
    for (int i = 0; i < NX; i++) {
        states[i] = (fmi3ValueReference)atoi(argv[5 + i]);
        derivatives[i] = (fmi3ValueReference)atoi(argv[5 + NX + i]);
    }

    /* A wrong token and a NULL name are refused without an instance. */
    if (fmi3InstantiateModelExchange("bad", "{00000000-0000-0000-0000-000000000000}", NULL, fmi3False, fmi3False, NULL, logger) ||
        fmi3InstantiateModelExchange(NULL, token, NULL, fmi3False, fmi3False, NULL, logger)) {
        fprintf(stderr, "a bad instantiation was accepted\n");
        failures++;
    }
    /* An instance freed without ever being initialised. */
    fmi3Instance idle = fmi3InstantiateModelExchange("idle", token, NULL, fmi3False, fmi3True, NULL, logger);
    fmi3FreeInstance(idle);

    fmi3Instance c = fmi3InstantiateModelExchange("me", token, NULL, fmi3False, fmi3True, NULL, logger);
    if (!c) {
        fprintf(stderr, "fmi3InstantiateModelExchange failed\n");
        return 1;
    }
    int events = 0;
    for (int round = 0; round < 2; round++) {
        double t = 0.0;
        expect("fmi3EnterInitializationMode", fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK);
        expect("fmi3ExitInitializationMode", fmi3ExitInitializationMode(c), fmi3OK);
        settle(c);
        /* Pushed onto the upper stop of the carriage, held there, pulled off again. */
        events += integrate(c, &t, 1000, 1e-3, 5.0);
        fmu_state_round_trip(c);
        events += integrate(c, &t, 1000, 1e-3, -5.0);
        if (round == 0) {
            hostile(c);
        }
    }
    expect("fmi3Terminate", fmi3Terminate(c), fmi3OK);
    fmi3FreeInstance(c);
    dlclose(lib);
    if (events < 2) {
        fprintf(stderr, "only %d events: the carriage did not reach and leave its stop\n", events);
        failures++;
    }
    printf("events %d, messages %d, failures %d\n", events, messages, failures);
    return failures == 0 ? 0 : 1;
}
