#!/usr/bin/env python3
"""A Monte Carlo robustness study with fmpy as the master: the same study as
`cosim montecarlo` (the scenario's [montecarlo] table, the same draws for the same seed and
run index, the same metrics), on processes.

    python examples/fmpy_montecarlo.py [SCENARIO] [--runs N] [--seed S] [--processes P] [--out DIR]

Each worker process extracts the two FMUs once and keeps their libraries loaded (fmpy
unloads a library when its last instance is freed); every run has its own instances.
Writes montecarlo-SCENARIO-fmpy.json (percentiles and the worst run of each metric) and
prints the table and the time per run.
"""
import argparse
import ctypes
import json
import math
import multiprocessing
import os
import pathlib
import sys
import tempfile
import time

from fmpy import extract, read_model_description

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fmpy_cosim  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
MASK = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15
TORQUE_DELAY = "torque_delay_steps"
# The runner's metrics (runner/src/montecarlo_report.rs METRICS), in its order.
METRICS = ["y_L_max_error", "y_L_steady_error", "phi_L_max_error_deg", "phi_L_steady_error_deg",
           "residual_sway_deg", "y_L_settling", "phi_L_settling", "tau_MT_peak", "tau_MC_peak"]


def mix(z):
    """splitmix64's output function, as the runner's."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def rotl(x, k):
    return ((x << k) | (x >> (64 - k))) & MASK


class Rng:
    """xoshiro256** seeded through splitmix64 from (seed, run index): the runner's stream."""

    def __init__(self, seed, index):
        x = (((mix(seed ^ GAMMA) + index * GAMMA) & MASK) ^ index)
        x = mix(x)
        self.s = []
        for _ in range(4):
            x = (x + GAMMA) & MASK
            self.s.append(mix(x))

    def next_u64(self):
        s = self.s
        out = (rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return out

    def unit(self):
        return (self.next_u64() >> 11) * 2.0 ** -53

    def below(self, n):
        threshold = ((1 << 64) - n) % n
        while True:
            m = self.next_u64() * n
            if (m & MASK) >= threshold:
                return m >> 64

    def standard_normal(self):
        u1 = 1.0 - self.unit()
        u2 = self.unit()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def draw(sample, rng):
    lo, hi = float(sample.get("min", 0.0)), float(sample.get("max", 0.0))
    dist = sample["dist"]
    if dist == "uniform":
        return lo + (hi - lo) * rng.unit()
    if dist == "integer":
        return lo + float(rng.below(int(hi - lo) + 1))
    if dist == "choice":
        values = sample["values"]
        return float(values[rng.below(len(values))])
    mean, sd = float(sample["mean"]), float(sample["sd"])
    for _ in range(64):
        x = mean + sd * rng.standard_normal()
        if lo <= x <= hi:
            return x
    return min(max(mean + sd * rng.standard_normal(), lo), hi)


def run_params(scenario, base, seed, index):
    """Run `index`'s draws and the plant values they set, as the runner's Study::params."""
    rng = Rng(seed, index)
    draws, plant, delay = [], {}, None
    for sample in scenario["montecarlo"].get("sample", []):
        x = draw(sample, rng)
        draws.append(["+".join(sample["names"]), x])
        for name in sample["names"]:
            if name == TORQUE_DELAY:
                delay = int(max(x, 0.0))
            else:
                plant[name] = base[name] * x if sample.get("scale", "value") == "factor" else x
    return {"index": index, "draws": draws, "plant": plant, "torque_delay_steps": delay}


def nominal_base(scenario, plant_md):
    """The nominal plant's values the factors scale: the scenario's, else the FMU's start."""
    start = {v.name: v.start for v in plant_md.modelVariables}
    values = {}
    for sample in scenario["montecarlo"].get("sample", []):
        for name in sample["names"]:
            if name != TORQUE_DELAY:
                v = scenario.get("plant", {}).get(name, start.get(name))
                values[name] = None if v is None else float(v)
    return values


_WORKER = {}


def _init(dist, scenario):
    """Per process: the FMUs extracted once, their libraries held loaded."""
    unpacked, libs = {}, []
    for key, name in [("plant", "CranePlant"), ("controller", "CraneController")]:
        path = str(pathlib.Path(dist) / f"{name}.fmu")
        md = read_model_description(path)
        folder = extract(path, unzipdir=tempfile.mkdtemp(prefix=f"fmpy-mc-{name}-"))
        so = pathlib.Path(folder) / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
        if so.exists():
            libs.append(ctypes.CDLL(str(so)))
        unpacked[key] = (folder, md)
    _WORKER.update(unpacked=unpacked, libs=libs, dist=pathlib.Path(dist), scenario=scenario)


def _run(params):
    s = _WORKER["scenario"]
    case = {"name": f"run-{params['index']}", "plant": params["plant"]}
    if params["torque_delay_steps"] is not None:
        case["torque_delay_steps"] = params["torque_delay_steps"]
    try:
        trace = fmpy_cosim.run_trace(s, case, "nominal", _WORKER["dist"], None, unpacked=_WORKER["unpacked"])
        return params, fmpy_cosim.metrics(trace.rows, s["step"]), None
    except Exception as e:  # an FMU refused or failed a call: the run is reported, the study goes on
        return params, None, str(e)


def percentile(sorted_values, p):
    """Nearest rank, as the runner's."""
    if not sorted_values:
        return None
    rank = math.ceil(p / 100.0 * len(sorted_values))
    return sorted_values[min(max(rank, 1), len(sorted_values)) - 1]


def summarise(scenario, seed, results):
    out = []
    for name in METRICS:
        vals = [(m[name], p) for p, m, _ in results if m is not None and m.get(name) is not None]
        xs = sorted(v for v, _ in vals)
        worst = None
        for v, p in vals:  # the first run of the largest value
            if worst is None or v > worst[0]:
                worst = (v, p)
        out.append(dict(metric=name, count=len(xs), mean=sum(xs) / len(xs) if xs else None,
                        p50=percentile(xs, 50), p90=percentile(xs, 90), p99=percentile(xs, 99),
                        max=xs[-1] if xs else None,
                        worst=None if worst is None else dict(
                            value=worst[0], params=worst[1],
                            rerun=f"cosim montecarlo {scenario['name']} --seed {seed} --run {worst[1]['index']}")))
    failed = [dict(index=p["index"], error=e) for p, _, e in results if e is not None]
    return dict(scenario=scenario["name"], seed=seed, runs=len(results), distributions=out, failed=failed)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", nargs="?", default="fig8")
    ap.add_argument("--runs", type=int)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default="out-fmpy")
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    ap.add_argument("--scenario-dir", default=str(ROOT / "scenarios"))
    args = ap.parse_args(argv)
    dist, sdir, out = pathlib.Path(args.dist), pathlib.Path(args.scenario_dir), pathlib.Path(args.out)
    s = fmpy_cosim.load_scenario(args.scenario, sdir)
    if "montecarlo" not in s:
        raise SystemExit(f"{args.scenario} has no [montecarlo] table")
    runs = args.runs if args.runs is not None else s["montecarlo"].get("runs", 1000)
    base = nominal_base(s, read_model_description(str(dist / "CranePlant.fmu")))
    params = [run_params(s, base, args.seed, k) for k in range(runs)]
    start = time.perf_counter()
    processes = max(1, min(args.processes, runs))
    with multiprocessing.get_context("spawn").Pool(processes, _init, (str(dist), s)) as pool:
        results = []
        for r in pool.imap(_run, params):
            results.append(r)
            if sys.stderr.isatty():
                print(f"\rfmpy montecarlo: {len(results)}/{runs} runs", end="", file=sys.stderr)
    elapsed = time.perf_counter() - start
    if sys.stderr.isatty():
        print(file=sys.stderr)
    summary = summarise(s, args.seed, results)
    summary["seconds"] = elapsed
    summary["processes"] = processes
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"montecarlo-{s['name']}-fmpy.json"
    path.write_text(json.dumps(summary, indent=2))
    fmt = lambda x: "-" if x is None else f"{x:.4e}"
    print(f"{'metric':<26} {'runs':>6} {'p50':>11} {'p90':>11} {'p99':>11} {'max':>11}  worst run")
    for d in summary["distributions"]:
        worst = "-" if d["worst"] is None else f"{d['worst']['params']['index']} ({d['worst']['rerun']})"
        print(f"{d['metric']:<26} {d['count']:>6} {fmt(d['p50']):>11} {fmt(d['p90']):>11} {fmt(d['p99']):>11} "
              f"{fmt(d['max']):>11}  {worst}")
    for f in summary["failed"][:10]:
        print(f"  run {f['index']} stopped: {f['error']}")
    print(f"fmpy montecarlo: {runs} runs in {elapsed:.1f} s on {processes} processes "
          f"({1e3 * elapsed * processes / runs:.0f} ms per run and process); wrote {path}", file=sys.stderr)
    return summary


if __name__ == "__main__":
    main()
