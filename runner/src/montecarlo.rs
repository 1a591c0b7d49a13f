//! Monte Carlo robustness studies: the scenario's closed loop over many plants drawn from
//! the distributions of its `[montecarlo]` table, on every core, metrics only.
//!
//! A run's parameters depend on the study's seed and the run's index alone (its own random
//! stream), so that a study gives the same results on any number of threads, and any run
//! reruns alone with its CSV and plot ([`single_run_scenario`]).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::cosim::{self, Fmus, Master, Trace};
use crate::error::{Error, Result};
use crate::metrics::{self, Metrics};
use crate::scenario::{Case, Scenario, Value, Variant};

/// The scenario-level name a sample may draw besides the plant's parameters.
pub const TORQUE_DELAY: &str = "torque_delay_steps";

/// The `[montecarlo]` table of a scenario.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// Runs of a study that `--runs` does not size.
    #[serde(default = "default_runs")]
    pub runs: usize,
    /// What is drawn per run, in this order (each from the run's own stream).
    #[serde(default)]
    pub sample: Vec<Sample>,
}

fn default_runs() -> usize {
    1000
}

/// How a drawn number acts on its variables.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// The variable is set to the number.
    #[default]
    Value,
    /// The variable's value in the scenario (else the FMU's start value) is multiplied by it.
    Factor,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Dist {
    /// Uniform on [min, max].
    Uniform,
    /// Normal(mean, sd), truncated to [min, max] (redrawn outside).
    Normal,
    /// A whole number, uniform on min..=max.
    Integer,
    /// One of `values`, each as likely.
    Choice,
}

/// One draw per run, applied to every variable of `names` (a drive's friction levels moved
/// together, say).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    /// Plant parameters, or `torque_delay_steps` (the scenario's torque delay, an integer).
    pub names: Vec<String>,
    #[serde(default)]
    pub scale: Scale,
    pub dist: Dist,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    #[serde(default)]
    pub values: Vec<f64>,
}

impl Sample {
    /// The sample's label in reports: its names joined.
    pub fn label(&self) -> String {
        self.names.join("+")
    }

    fn check(&self) -> std::result::Result<(), String> {
        let what = self.label();
        if self.names.is_empty() {
            return Err("a sample names no variable".into());
        }
        let bounds = match (self.min, self.max) {
            (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo <= hi => Some((lo, hi)),
            (None, None) => None,
            _ => return Err(format!("{what}: min and max must be finite with min <= max")),
        };
        let moments = self.mean.is_some() || self.sd.is_some();
        match self.dist {
            Dist::Uniform | Dist::Integer if bounds.is_none() || moments || !self.values.is_empty() => {
                Err(format!("{what}: {:?} takes min and max only", self.dist))
            }
            Dist::Integer if bounds.is_some_and(|(lo, hi)| lo.fract() != 0.0 || hi.fract() != 0.0) => {
                Err(format!("{what}: integer bounds must be whole numbers"))
            }
            Dist::Normal if bounds.is_none() || !self.values.is_empty() => {
                Err(format!("{what}: normal takes mean, sd, min and max"))
            }
            Dist::Normal
                if !self.sd.is_some_and(|sd| sd > 0.0 && sd.is_finite())
                    || !self.mean.is_some_and(|m| bounds.is_some_and(|(lo, hi)| lo <= m && m <= hi)) =>
            {
                Err(format!("{what}: normal needs sd > 0 and min <= mean <= max"))
            }
            Dist::Choice if self.values.is_empty() || bounds.is_some() || moments => {
                Err(format!("{what}: choice takes values only"))
            }
            Dist::Choice if self.values.iter().any(|v| !v.is_finite()) => {
                Err(format!("{what}: choice values must be finite"))
            }
            _ if self.names.iter().any(|n| n == TORQUE_DELAY)
                && (self.names.len() > 1
                    || self.scale != Scale::Value
                    || !matches!(self.dist, Dist::Integer | Dist::Choice)) =>
            {
                Err(format!("{what}: {TORQUE_DELAY} is drawn alone, as a value, by integer or choice"))
            }
            _ => Ok(()),
        }
    }

    /// One draw from `rng`.
    fn draw(&self, rng: &mut Rng) -> f64 {
        let (lo, hi) = (self.min.unwrap_or(0.0), self.max.unwrap_or(0.0));
        match self.dist {
            Dist::Uniform => lo + (hi - lo) * rng.unit(),
            Dist::Integer => {
                let n = (hi - lo) as u64 + 1;
                lo + rng.below(n) as f64
            }
            Dist::Choice => self.values[rng.below(self.values.len() as u64) as usize],
            Dist::Normal => {
                let (mean, sd) = (self.mean.unwrap_or(0.0), self.sd.unwrap_or(1.0));
                // Rejection keeps the truncated normal's shape; a bound many sd from the mean
                // would take long, so after 64 tries the draw is clamped (never seen at ±3 sd).
                for _ in 0..64 {
                    let x = mean + sd * rng.standard_normal();
                    if (lo..=hi).contains(&x) {
                        return x;
                    }
                }
                (mean + sd * rng.standard_normal()).clamp(lo, hi)
            }
        }
    }
}

/// The study's generator: xoshiro256** seeded through splitmix64, both small enough to be
/// ours (and fixed: a crate's update cannot change a study's draws).
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

/// splitmix64's output function: a bijective mix of a 64-bit word.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

impl Rng {
    /// The stream of run `index` of the study with `seed`: the pair mixed twice, so that
    /// neighbouring seeds and indices start far apart.
    pub fn for_run(seed: u64, index: u64) -> Rng {
        let mut x = mix(mix(seed ^ GAMMA).wrapping_add(index.wrapping_mul(GAMMA)) ^ index);
        let s = std::array::from_fn(|_| {
            x = x.wrapping_add(GAMMA);
            mix(x)
        });
        Rng { s }
    }

    pub fn next_u64(&mut self) -> u64 {
        let out = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        out
    }

    /// Uniform on [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on 0..n (n ≥ 1), without the modulo's bias (Lemire's multiply and reject).
    pub fn below(&mut self, n: u64) -> u64 {
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// Standard normal by Box–Muller (one of the pair: a run's draws stay one per sample).
    pub fn standard_normal(&mut self) -> f64 {
        let u1 = 1.0 - self.unit(); // (0, 1]: the logarithm stays finite
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// What run `index` of a study draws: each sample's number and what it sets.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunParams {
    pub index: usize,
    /// Each sample's draw, by label, in the table's order.
    pub draws: Vec<(String, f64)>,
    /// The plant values the draws set (factors already applied).
    pub plant: BTreeMap<String, f64>,
    pub torque_delay_steps: Option<usize>,
}

/// A study: the scenario's nominal plant with the draws on top.
pub struct Study<'a> {
    pub fmus: &'a Fmus,
    pub scenario: &'a Scenario,
    pub spec: &'a MonteCarlo,
    pub seed: u64,
    /// The nominal plant's values (scenario, else the FMU's start), for the factors.
    base: BTreeMap<String, f64>,
}

impl<'a> Study<'a> {
    /// Checks the scenario's `[montecarlo]` table against the plant FMU.
    pub fn new(fmus: &'a Fmus, scenario: &'a Scenario, seed: u64) -> Result<Study<'a>> {
        let name = &scenario.name;
        let spec =
            scenario.montecarlo.as_ref().ok_or_else(|| Error::scenario(format!("{name} has no [montecarlo] table")))?;
        if !scenario.cases.is_empty() {
            return Err(Error::scenario(format!("{name}: a Monte Carlo study runs a scenario without cases")));
        }
        if scenario.kind != crate::scenario::Kind::Trajectory {
            return Err(Error::scenario(format!("{name}: a Monte Carlo study runs a trajectory scenario")));
        }
        let nominal = cosim::plant_values(fmus, scenario, &BTreeMap::new(), Variant::Nominal, None);
        let md = &fmus.plant.description;
        let mut base = BTreeMap::new();
        let mut seen = Vec::new();
        for sample in &spec.sample {
            sample.check().map_err(|e| Error::scenario(format!("{name} [montecarlo]: {e}")))?;
            for n in &sample.names {
                if seen.contains(n) {
                    return Err(Error::scenario(format!("{name} [montecarlo]: {n} is drawn twice")));
                }
                seen.push(n.clone());
                if n == TORQUE_DELAY {
                    continue;
                }
                let start = md.variable(n).and_then(|v| v.start);
                let value = match nominal.get(n) {
                    Some(Value::Real(x)) => Some(*x),
                    Some(Value::Int(i)) => Some(*i as f64),
                    Some(Value::Bool(_)) => None,
                    None => start,
                };
                match (md.variable(n), value) {
                    (None, _) => {
                        return Err(Error::scenario(format!("{name} [montecarlo]: the plant has no variable {n}")))
                    }
                    (Some(_), Some(v)) => {
                        base.insert(n.clone(), v);
                    }
                    (Some(_), None) if sample.scale == Scale::Factor => {
                        return Err(Error::scenario(format!("{name} [montecarlo]: {n} has no value to scale")))
                    }
                    (Some(_), None) => {}
                }
            }
        }
        Ok(Study { fmus, scenario, spec, seed, base })
    }

    /// Run `index`'s parameters: from (seed, index) alone.
    pub fn params(&self, index: usize) -> RunParams {
        let mut rng = Rng::for_run(self.seed, index as u64);
        let mut p = RunParams { index, draws: Vec::new(), plant: BTreeMap::new(), torque_delay_steps: None };
        for sample in &self.spec.sample {
            let x = sample.draw(&mut rng);
            p.draws.push((sample.label(), x));
            for n in &sample.names {
                if n == TORQUE_DELAY {
                    p.torque_delay_steps = Some(x.max(0.0) as usize);
                } else {
                    let v = match sample.scale {
                        Scale::Value => x,
                        Scale::Factor => self.base[n] * x,
                    };
                    p.plant.insert(n.clone(), v);
                }
            }
        }
        p
    }

    /// The command line that reruns run `index` alone, with its CSV and plot.
    pub fn rerun_command(&self, index: usize) -> String {
        format!("cosim montecarlo {} --seed {} --run {index}", self.scenario.name, self.seed)
    }

    /// One run, metrics only; `trace` is the worker's buffer, reused.
    pub fn run_one(&self, params: &RunParams, trace: &mut Trace) -> Result<Metrics> {
        let s = single_run_scenario(self.scenario, params);
        cosim::run_into(self.fmus, &s, Some(&s.cases[0]), Variant::Nominal, None, Master::GaussSeidel, trace)?;
        Ok(metrics::compute(trace, s.step))
    }

    /// Runs `runs` runs on `threads` threads (each run's instances its own; the FMUs'
    /// libraries shared); `progress` gets (done, total) after each run. Results by index.
    pub fn run(&self, runs: usize, threads: usize, progress: &(dyn Fn(usize, usize) + Sync)) -> Vec<RunResult> {
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let results: Mutex<Vec<Option<RunResult>>> = Mutex::new(vec![None; runs]);
        std::thread::scope(|scope| {
            for _ in 0..threads.clamp(1, runs.max(1)) {
                scope.spawn(|| {
                    let mut trace = Trace::default();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= runs {
                            break;
                        }
                        let params = self.params(i);
                        let outcome = self.run_one(&params, &mut trace).map_err(|e| e.to_string());
                        results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(RunResult { params, outcome });
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1, runs);
                    }
                });
            }
        });
        results.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().flatten().collect()
    }
}

/// The scenario of one run: nominal variant, one case with the run's draws, so that the
/// study's run and its rerun with files go through the same code.
pub fn single_run_scenario(s: &Scenario, params: &RunParams) -> Scenario {
    let case = Case {
        name: format!("run-{}", params.index),
        plant: params.plant.iter().map(|(k, &v)| (k.clone(), Value::Real(v))).collect(),
        controller: BTreeMap::new(),
        torque_delay_steps: params.torque_delay_steps,
    };
    Scenario { variants: vec![Variant::Nominal], cases: vec![case], ..s.clone() }
}

/// The CPU time this process has used (user and system, s), from /proc/self/stat on Linux
/// (None elsewhere): on a shared machine a study's CPU time per run says more than its wall time.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name (in parentheses, which may hold spaces): utime and
    // stime are the 12th and 13th, in clock ticks of 1/100 s (USER_HZ on Linux).
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|x| x.parse::<f64>().ok());
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

/// One run's parameters and its metrics, or why it stopped.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub params: RunParams,
    pub outcome: std::result::Result<Metrics, String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(dist: Dist) -> Sample {
        Sample {
            names: vec!["x".into()],
            scale: Scale::Value,
            dist,
            min: Some(-1.0),
            max: Some(2.0),
            mean: None,
            sd: None,
            values: Vec::new(),
        }
    }

    #[test]
    fn streams_depend_on_seed_and_index_only() {
        let a: Vec<u64> = (0..4).map(|_| Rng::for_run(7, 3).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]), "the same (seed, index) starts the same stream");
        let firsts: Vec<u64> = (0..1000).map(|i| Rng::for_run(7, i).next_u64()).collect();
        let mut sorted = firsts.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), firsts.len(), "1000 runs, 1000 different streams");
        assert_ne!(Rng::for_run(7, 3).next_u64(), Rng::for_run(8, 3).next_u64());
        assert_ne!(Rng::for_run(0, 1).next_u64(), Rng::for_run(1, 0).next_u64());
    }

    #[test]
    fn draws_keep_their_bounds_and_shape() {
        let mut rng = Rng::for_run(1, 0);
        let u = sample(Dist::Uniform);
        let xs: Vec<f64> = (0..20_000).map(|_| u.draw(&mut rng)).collect();
        assert!(xs.iter().all(|x| (-1.0..=2.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!((mean - 0.5).abs() < 0.03, "uniform mean {mean}");
        let n = Sample { mean: Some(0.0), sd: Some(0.5), ..sample(Dist::Normal) };
        let ys: Vec<f64> = (0..20_000).map(|_| n.draw(&mut rng)).collect();
        assert!(ys.iter().all(|y| (-1.0..=2.0).contains(y)));
        let within_sd = ys.iter().filter(|y| y.abs() <= 0.5).count() as f64 / ys.len() as f64;
        // Truncation at -2 sd lifts the share within 1 sd from 0.683 to 0.683 / 0.977.
        assert!((within_sd - 0.699).abs() < 0.02, "share within one sd {within_sd}");
        let i = sample(Dist::Integer);
        let mut counts = [0usize; 4];
        for _ in 0..8000 {
            let k = i.draw(&mut rng);
            assert_eq!(k.fract(), 0.0);
            counts[(k + 1.0) as usize] += 1;
        }
        assert!(counts.iter().all(|&c| (1800..2200).contains(&c)), "integer -1..=2 evenly: {counts:?}");
        let c = Sample { min: None, max: None, values: vec![0.0, 1e-4], ..sample(Dist::Choice) };
        let ones = (0..4000).filter(|_| c.draw(&mut rng) == 1e-4).count();
        assert!((1800..2200).contains(&ones), "choice of two evenly: {ones}");
    }

    #[test]
    fn a_malformed_sample_is_refused() {
        assert!(sample(Dist::Uniform).check().is_ok());
        assert!(Sample { mean: Some(0.0), ..sample(Dist::Uniform) }.check().is_err());
        assert!(Sample { min: Some(3.0), ..sample(Dist::Uniform) }.check().is_err());
        assert!(sample(Dist::Normal).check().is_err(), "normal without sd");
        assert!(Sample { mean: Some(5.0), sd: Some(1.0), ..sample(Dist::Normal) }.check().is_err());
        assert!(Sample { min: Some(0.5), ..sample(Dist::Integer) }.check().is_err());
        assert!(sample(Dist::Choice).check().is_err(), "choice with bounds");
        let delay = Sample { names: vec![TORQUE_DELAY.into()], min: Some(0.0), ..sample(Dist::Integer) };
        assert!(delay.check().is_ok());
        assert!(Sample { dist: Dist::Uniform, ..delay.clone() }.check().is_err());
        assert!(Sample { scale: Scale::Factor, ..delay }.check().is_err());
    }
}
