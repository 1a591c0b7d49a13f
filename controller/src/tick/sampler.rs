//! The tick grid of the sampled controller, like a PLC task: ticks at t_0 + k T_s, counted
//! from the start (never accumulated, so the grid does not drift). One implementation for
//! the FMU, whose steps hold any number of ticks, and the C API, one tick per call.

/// Ticks closer than this fraction of T_s to a step's end belong to the next step; closer
/// to its start, to this one (rounding of t and h).
const TICK_TOLERANCE: f64 = 1e-9;

/// The coarsest resolution of time, as a fraction of T_s, at which ticks stay apart.
const FINEST_PERIOD_FRACTION: f64 = 1e-3;

/// Where the grid is, between ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    period: f64,
    start: f64,
    next: u64,
}

/// Time's resolution is too coarse for the sampling period: consecutive ticks would round
/// together (at t = 1e300 every tick is the same number) and the grid is lost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unresolvable {
    pub period: f64,
    pub time: f64,
    pub resolution: f64,
}

impl std::fmt::Display for Unresolvable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the sampling period T_s = {} s cannot be resolved at t = {} s, where time's resolution is {:.3e} s (at \
             most T_s/1000 is needed)",
            self.period, self.time, self.resolution
        )
    }
}

impl std::error::Error for Unresolvable {}

impl Sampler {
    /// The grid of period `period` (T_s > 0), first tick at t = 0.
    pub fn new(period: f64) -> Sampler {
        Sampler { period, start: 0.0, next: 0 }
    }

    /// A grid saved as its start and the number of the next tick, checked against the
    /// `time` it was saved at: started by then, the next tick due within a period of it
    /// (which also bounds the work of the next step).
    pub fn restored(period: f64, start: f64, next: u64, time: f64) -> Result<Sampler, String> {
        let s = Sampler { period, start, next };
        let at = s.next_time();
        let tol = 1e-9 * (1.0 + time.abs()) + 1e-6 * period;
        let started = start <= time + tol;
        if !started || !(time - period - tol..=time + period + tol).contains(&at) {
            return Err(format!(
                "the next tick {next} at {at} s (start {start} s, T_s = {period} s) does not follow the time {time} s"
            ));
        }
        Ok(s)
    }

    pub fn period(&self) -> f64 {
        self.period
    }

    /// t_0, the time of tick 0.
    pub fn start_time(&self) -> f64 {
        self.start
    }

    /// The number of the next tick.
    pub fn next_tick(&self) -> u64 {
        self.next
    }

    /// Tick 0 at `t0`.
    pub fn restart(&mut self, t0: f64) {
        self.start = t0;
        self.next = 0;
    }

    /// The time of the next tick, t_0 + k T_s.
    pub fn next_time(&self) -> f64 {
        self.start + self.next as f64 * self.period
    }

    /// Takes the next tick and returns its time (a caller that runs one tick per call).
    pub fn take(&mut self) -> f64 {
        let t = self.next_time();
        self.next += 1;
        t
    }

    /// The number of ticks that [`Sampler::run`] over [t, t + h) may take at most, or the
    /// refusal when time cannot resolve the grid there.
    pub fn step_work(&self, t: f64, h: f64) -> Result<f64, Unresolvable> {
        let end = t + h;
        let resolution = end.abs().max(t.abs()) * f64::EPSILON;
        if resolution > FINEST_PERIOD_FRACTION * self.period {
            return Err(Unresolvable { period: self.period, time: end, resolution });
        }
        Ok((h / self.period).ceil() + 1.0)
    }

    /// Runs `tick` at every tick time inside [t, t + h) (none, one or many); ticks before `t`
    /// (a step that started late) are passed over.
    pub fn run(&mut self, t: f64, h: f64, mut tick: impl FnMut(f64)) {
        let eps = TICK_TOLERANCE * self.period;
        loop {
            let tick_time = self.next_time();
            if tick_time >= t + h - eps {
                break;
            }
            if tick_time >= t - eps {
                tick(tick_time);
            }
            self.next += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticks(s: &mut Sampler, t: f64, h: f64) -> Vec<f64> {
        let mut out = Vec::new();
        s.run(t, h, |tick| out.push(tick));
        out
    }

    #[test]
    fn steps_of_any_size_see_each_tick_once_on_the_grid() {
        let mut s = Sampler::new(1e-3);
        s.restart(0.5);
        // Steps shorter, longer and equal to T_s, and one of a rounded length.
        let mut all = Vec::new();
        let mut t = 0.5;
        for h in [2.5e-4, 2.5e-4, 5e-4, 3e-3, 1e-3, 0.1 + 0.2 - 0.3 + 1e-3] {
            let got = ticks(&mut s, t, h);
            assert!(got.len() as f64 <= s.step_work(t, h).unwrap(), "{h}: {got:?}");
            all.extend(got);
            t += h;
        }
        let expected: Vec<f64> = (0..all.len()).map(|k| 0.5 + k as f64 * 1e-3).collect();
        assert_eq!(all, expected);
        assert_eq!(s.next_time(), 0.5 + all.len() as f64 * 1e-3);
        // One tick per call, on the same grid.
        let mut c = Sampler::new(1e-3);
        assert_eq!([c.take(), c.take(), c.take()], [0.0, 1e-3, 2.0 * 1e-3]);
    }

    #[test]
    fn an_unresolvable_grid_is_refused() {
        let s = Sampler::new(1e-3);
        assert_eq!(s.step_work(0.0, 1e-3), Ok(2.0));
        let e = s.step_work(1e300, 1e-3).unwrap_err();
        assert_eq!(e.period, 1e-3);
        assert!(e.to_string().contains("T_s = 0.001 s cannot be resolved"), "{e}");
        // The refusal rule: a time t resolves only to t·ε, which must stay within
        // FINEST_PERIOD_FRACTION·T_s, so the last time is t* = FINEST_PERIOD_FRACTION·T_s / ε
        // (4.5e9 s for 1 ms to 1 µs).
        let last = FINEST_PERIOD_FRACTION * 1e-3 / f64::EPSILON;
        assert!(s.step_work(0.99 * last, 1e-3).is_ok());
        assert!(s.step_work(1.01 * last, 1e-3).is_err());
    }

    #[test]
    fn a_restored_grid_must_have_started_and_be_due_within_a_period() {
        assert_eq!(Sampler::restored(1e-3, 0.0, 50, 0.05).unwrap().next_time(), 0.05);
        for (start, next, time) in [(0.0, 0, 0.05), (0.0, u64::MAX, 0.05), (1.0, 0, 0.05), (0.0, 52, 0.05)] {
            let e = Sampler::restored(1e-3, start, next, time).unwrap_err();
            assert!(e.contains("next tick") && e.contains("does not follow the time"), "{e}");
        }
    }
}
