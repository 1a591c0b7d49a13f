#!/usr/bin/env python3
"""Runs dist/Crane.ssp with fmpy's SSP support (fmpy.ssp): the archive's FMUs, connections
and parameter sets, in a fixed-step Jacobi loop like the runner's `--master jacobi`.

    python examples/fmpy_ssp.py [--stop-time 10] [--mismatch]
    python examples/fmpy_ssp.py --hoist [--stop-time 12] [--mismatch]

`--hoist` runs dist/CraneHoist.ssp, the hoisting system (the work cycle's parameters, the
hoist's torque and rope speed wired): its first move, lifting from 6 m to 3 m of rope while
the load travels 5 m from t = 1 s.

fmpy's own `fmpy.ssp.simulation.simulate_ssp` cannot run this system as it stands (fmpy
0.3.32): it feeds 0.0 to every input at the first step, before any output is read, and the
controller refuses the measured rope length l_R0 = 0 (declared range 0.1 to 100 m); it also
applies no parameter set unless one is passed with component-prefixed names. The loop
below uses fmpy's own pieces for everything else and differs in two places: each
component gets the parameter set its SSD binds, and the connections start from the outputs
after initialisation.
"""
import argparse
import pathlib

import fmpy
from fmpy.ssp import simulation as ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, get_connections, read_ssd, read_ssv

ROOT = pathlib.Path(__file__).resolve().parents[1]


def simulate(path, stop_time, step_size=1e-3, targets=((1.0, 2.0),), bindings=None, unzipdir=None, inputs=(),
             record=("y_L", "phi_L_exact")):
    """{time: (y_L, phi_L_exact)} of the plant after each step (its outputs `record`).
    `targets`: (t, y_L_target) set on the controller at t (the fig8 scenario's move by
    default); `inputs`: more (t, component, name, value) set at t (a rope target
    `l_R_target` on the controller, a load mass `m_L` on the plant); `bindings`: a
    parameter set of the archive per component name, instead of the SSD's (for the
    Mismatch.ssd variant: {"plant": "resources/CranePlant-mismatch.ssv"})."""
    path = str(path)
    system = read_ssd(path).system
    ssp.add_path(system)
    components = {c.name: c for c in find_components(system)}
    connections = get_connections(system)
    unzipdir = fmpy.extract(path, unzipdir=unzipdir)
    for c in components.values():
        values = c.parameterBindings[0].parameterValues[0]
        if bindings and c.name in bindings:
            values = read_ssv(path, resource=bindings[c.name])
        # fmpy sets a parameter set's values with names prefixed by the component.
        prefixed = ParameterSet(name=values.name)
        for p in values.parameters:
            q = Parameter(name=f"{c.name}.{p.name}")
            q.type, q.value = p.type, p.value
            prefixed.parameters.append(q)
        ssp.instantiate_fmu(c, unzipdir, 0.0, None, prefixed)
    for c in components.values():
        for k in c.connectors:
            if k.kind == "output":
                k.value = ssp.get_value(c, k.name)
    for start, end in connections:
        end.value = start.value
    plant, controller = components["plant"], components["controller"]
    samples = {}
    for k in range(round(stop_time / step_size)):
        t = k * step_size
        for when, target in targets:
            if abs(t - when) < 0.5 * step_size:
                ssp.set_value(controller, "y_L_target", target)
        for when, component, name, value in inputs:
            if abs(t - when) < 0.5 * step_size:
                ssp.set_value(components[component], name, value)
        for c in components.values():
            ssp.do_step(c, t, step_size)
        for start, end in connections:
            end.value = start.value
        samples[round((k + 1) * step_size, 9)] = tuple(ssp.get_value(plant, name) for name in record)
    for c in components.values():
        c.fmu.terminate()
        c.fmu.freeInstance()
    return samples


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=10.0)
    parser.add_argument("--mismatch", action="store_true", help="the plant of Mismatch.ssd")
    parser.add_argument("--hoist", action="store_true", help="dist/CraneHoist.ssp: lift 6 -> 3 m while travelling 5 m")
    args = parser.parse_args()
    bindings = {"plant": "resources/CranePlant-mismatch.ssv"} if args.mismatch else None
    if args.hoist:
        samples = simulate(ROOT / "dist" / "CraneHoist.ssp", args.stop_time, targets=[(1.0, 5.0)], bindings=bindings,
                           inputs=[(1.0, "controller", "l_R_target", 3.0)], record=("y_L", "phi_L_exact", "l_R"))
        t, (y, phi, l) = max(samples.items())
        print(f"t = {t:g} s: y_L = {y:.6f} m, phi_L = {phi:.3e} rad, l_R = {l:.6f} m")
        return
    samples = simulate(ROOT / "dist" / "Crane.ssp", args.stop_time, bindings=bindings)
    t, (y, phi) = max(samples.items())
    print(f"t = {t:g} s: y_L = {y:.6f} m, phi_L = {phi:.3e} rad")


if __name__ == "__main__":
    main()
