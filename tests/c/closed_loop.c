/* The fig8 closed loop (nominal) in C: plant and controller linked into one program
 * through their prefixed FMI functions, stepped like the Rust runner (controller first,
 * 1 ms, target y_L = 2 m at t = 1 s). Prints t and the recorded columns of the runner's
 * CSV every 100 steps, for comparison. */
#include <stdio.h>
#include <stdlib.h>

#include "fmu_api.h"
#include "host.h"
#include "CranePlant.h"
#include "CraneController.h"

int main(void) {
    const fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
    const FmuApi *p = &crane_plant_api, *c = &crane_controller_api;
    const fmi2ValueReference plant_meas[8] = {CRANEPLANT_VR_Y_T, CRANEPLANT_VR_PHI_R, CRANEPLANT_VR_B_C,
                                              CRANEPLANT_VR_PHI_L, CRANEPLANT_VR_V_T, CRANEPLANT_VR_OMEGA_R,
                                              CRANEPLANT_VR_V_C, CRANEPLANT_VR_OMEGA_L};
    const fmi2ValueReference ctrl_meas[8] = {CRANECONTROLLER_VR_Y_T, CRANECONTROLLER_VR_PHI_R, CRANECONTROLLER_VR_B_C,
                                             CRANECONTROLLER_VR_PHI_L, CRANECONTROLLER_VR_V_T, CRANECONTROLLER_VR_OMEGA_R,
                                             CRANECONTROLLER_VR_V_C, CRANECONTROLLER_VR_OMEGA_L};
    const fmi2ValueReference plant_sched[2] = {CRANEPLANT_VR_M_L_MEAS, CRANEPLANT_VR_L_R0_MEAS};
    const fmi2ValueReference ctrl_sched[2] = {CRANECONTROLLER_VR_M_L, CRANECONTROLLER_VR_L_R0};
    const fmi2ValueReference ctrl_out[4] = {CRANECONTROLLER_VR_TAU_MT, CRANECONTROLLER_VR_TAU_MC,
                                            CRANECONTROLLER_VR_Y_L_REF, CRANECONTROLLER_VR_PHI_L_REF};
    const fmi2ValueReference plant_tau[2] = {CRANEPLANT_VR_TAU_MT, CRANEPLANT_VR_TAU_MC};
    const fmi2ValueReference plant_obs[2] = {CRANEPLANT_VR_Y_L, CRANEPLANT_VR_PHI_L_EXACT};
    const fmi2ValueReference target = CRANECONTROLLER_VR_Y_L_TARGET;
    const double h = 1e-3, two = 2.0;
    double meas[8], sched[2], out[4], obs[2];
    int k;
    fmi2Component plant = p->instantiate("plant", fmi2CoSimulation, CRANEPLANT_GUID, NULL, &callbacks, fmi2False, fmi2False);
    fmi2Component ctrl = c->instantiate("controller", fmi2CoSimulation, CRANECONTROLLER_GUID, NULL, &callbacks, fmi2False, fmi2False);
    if (!plant || !ctrl) {
        fprintf(stderr, "instantiation failed\n");
        return 1;
    }
    CHECK(p->setup_experiment(plant, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(p->enter_initialization_mode(plant));
    CHECK(p->exit_initialization_mode(plant));
    CHECK(p->get_real(plant, plant_sched, 2, sched));
    CHECK(p->get_real(plant, plant_meas, 8, meas));
    CHECK(c->set_real(ctrl, ctrl_meas, 8, meas));
    CHECK(c->set_real(ctrl, ctrl_sched, 2, sched));
    CHECK(c->setup_experiment(ctrl, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(c->enter_initialization_mode(ctrl));
    CHECK(c->exit_initialization_mode(ctrl));
    printf("t,y_L,y_L_ref,phi_L,tau_MT,tau_MC\n");
    for (k = 0; k < 16000; k++) {
        const double t = k * h;
        if (k == 1000) CHECK(c->set_real(ctrl, &target, 1, &two));
        CHECK(p->get_real(plant, plant_meas, 8, meas));
        CHECK(c->set_real(ctrl, ctrl_meas, 8, meas));
        CHECK(c->do_step(ctrl, t, h, fmi2True));
        CHECK(c->get_real(ctrl, ctrl_out, 4, out));
        CHECK(p->set_real(plant, plant_tau, 2, out));
        CHECK(p->get_real(plant, plant_obs, 2, obs));
        if (k % 100 == 0) printf("%.9e,%.9e,%.9e,%.9e,%.9e,%.9e\n", t, obs[0], out[2], obs[1], out[0], out[1]);
        CHECK(p->do_step(plant, t, h, fmi2True));
    }
    CHECK(c->terminate(ctrl));
    CHECK(p->terminate(plant));
    c->free_instance(ctrl);
    p->free_instance(plant);
    return 0;
}
