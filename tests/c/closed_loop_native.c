/* The fig8 closed loop (nominal) with the controller through its native C API and the
 * plant through its prefixed FMI functions, stepped like the Rust runner (controller
 * first, 1 ms, target y_L = 2 m at t = 1 s). Prints every 100th step like closed_loop.c,
 * then checks the API's error codes. */
#include <math.h>
#include <stdio.h>

#include "fmu_api.h"
#include "host.h"
#include "CranePlant.h"
#include "crane_controller.h"

int main(void) {
    const fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
    const FmuApi *p = &crane_plant_api;
    const fmi2ValueReference plant_meas[10] = {CRANEPLANT_VR_Y_T, CRANEPLANT_VR_PHI_R, CRANEPLANT_VR_B_C,
                                               CRANEPLANT_VR_PHI_L, CRANEPLANT_VR_V_T, CRANEPLANT_VR_OMEGA_R,
                                               CRANEPLANT_VR_V_C, CRANEPLANT_VR_OMEGA_L, CRANEPLANT_VR_M_L_MEAS,
                                               CRANEPLANT_VR_L_R0_MEAS};
    const fmi2ValueReference plant_tau[2] = {CRANEPLANT_VR_TAU_MT, CRANEPLANT_VR_TAU_MC};
    const fmi2ValueReference plant_obs[2] = {CRANEPLANT_VR_Y_L, CRANEPLANT_VR_PHI_L_EXACT};
    const double h = 1e-3;
    double m[10], obs[2], tau[2];
    CraneControllerConfig config;
    CraneControllerHandle *ctrl = NULL;
    CraneControllerMeasurements in;
    CraneControllerOutputs out;
    int k, i;
    fmi2Component plant = p->instantiate("plant", fmi2CoSimulation, CRANEPLANT_GUID, NULL, &callbacks, fmi2False, fmi2False);
    if (!plant) return 1;
    CHECK(p->setup_experiment(plant, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(p->enter_initialization_mode(plant));
    CHECK(p->exit_initialization_mode(plant));

    CHECK_OK(crane_controller_config_default(&config));
    CHECK_OK(crane_controller_create(&config, &ctrl));
    printf("t,y_L,y_L_ref,phi_L,tau_MT,tau_MC\n");
    for (k = 0; k < 16000; k++) {
        const double t = k * h;
        if (k == 1000) CHECK_OK(crane_controller_set_targets(ctrl, 2.0, 0.0));
        CHECK(p->get_real(plant, plant_meas, 10, m));
        /* The plant's measurements in the header's CRANE_MEASUREMENTS order, then m_L, l_R0. */
        i = 0;
#define FROM_PLANT(name, unit, description, min, max) in.name = m[i++];
        CRANE_MEASUREMENTS(FROM_PLANT)
#undef FROM_PLANT
        in.m_L = m[i++];
        in.l_R0 = m[i];
        CHECK_OK(crane_controller_step(ctrl, &in, &out));
        tau[0] = out.tau_MT;
        tau[1] = out.tau_MC;
        CHECK(p->set_real(plant, plant_tau, 2, tau));
        CHECK(p->get_real(plant, plant_obs, 2, obs));
        if (k % 100 == 0) printf("%.9e,%.9e,%.9e,%.9e,%.9e,%.9e\n", t, obs[0], out.y_L_ref, obs[1], out.tau_MT, out.tau_MC);
        CHECK(p->do_step(plant, t, h, fmi2True));
    }

    /* Error codes, not crashes. */
    in.phi_L = NAN;
    if (crane_controller_step(ctrl, &in, &out) != CRANE_CONTROLLER_BAD_INPUT) return 2;
    if (crane_controller_step(NULL, &in, &out) != CRANE_CONTROLLER_NULL_ARGUMENT) return 3;
    if (crane_controller_step(ctrl, NULL, &out) != CRANE_CONTROLLER_NULL_ARGUMENT) return 4;
    crane_controller_destroy(ctrl);
    ctrl = NULL;
    config.m_L_min = -1.0;
    if (crane_controller_create(&config, &ctrl) != CRANE_CONTROLLER_BAD_CONFIGURATION || ctrl != NULL) return 5;
    fprintf(stderr, "refused as expected: %s\n", crane_controller_last_error(NULL));
    crane_controller_config_default(&config);
    /* The paper's per-axis design, whose b-axis weights these are (the default is the
     * coupled design). */
    config.design = 0;
    config.bryson_phi_L = 0.5 * 3.141592653589793 / 180.0;
    config.bryson_omega_L = 0.05;
    if (crane_controller_create(&config, &ctrl) != CRANE_CONTROLLER_BAD_CONFIGURATION) return 6;
    fprintf(stderr, "refused as expected: %s\n", crane_controller_last_error(NULL));
    crane_controller_destroy(NULL);
    p->free_instance(plant);
    return 0;
}
