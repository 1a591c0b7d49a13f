//! Helpers for the integration tests: load a packaged FMU from `dist/` with the `fmi`
//! crate (an importer written independently of this project) and drive it by variable
//! name, with value references looked up in the modelDescription.xml it ships.

pub mod counting_alloc;
pub mod raw;

use std::collections::HashMap;
use std::path::PathBuf;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;

/// `dist/<name>.fmu` of this checkout; the test command runs `./package.sh` first.
pub fn dist_fmu(name: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("dist").join(format!("{name}.fmu"));
    assert!(path.exists(), "{} is missing: run ./package.sh (the test command does) first", path.display());
    path
}

pub fn import(name: &str) -> Fmi2Import {
    fmi::import::from_path::<Fmi2Import>(dist_fmu(name)).expect("the fmi crate imports the FMU")
}

/// One co-simulation instance addressed by variable names.
pub struct Sim {
    pub instance: InstanceCS,
    vrs: HashMap<String, u32>,
    pub time: f64,
}

impl Sim {
    pub fn new(import: &Fmi2Import, instance_name: &str) -> Sim {
        let vrs = import
            .model_description()
            .get_model_variables()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        let instance = import.instantiate_cs(instance_name, false, true).expect("fmi2Instantiate");
        Sim { instance, vrs, time: 0.0 }
    }

    pub fn vr(&self, name: &str) -> u32 {
        *self.vrs.get(name).unwrap_or_else(|| panic!("no variable {name} in modelDescription.xml"))
    }

    pub fn set(&mut self, name: &str, value: f64) {
        let vr = self.vr(name);
        self.instance.set_real(&[vr], &[value]).unwrap_or_else(|e| panic!("set {name} = {value}: {e}"));
    }

    pub fn try_set(&mut self, name: &str, value: f64) -> bool {
        let vr = self.vr(name);
        self.instance.set_real(&[vr], &[value]).is_ok()
    }

    pub fn set_bool(&mut self, name: &str, value: bool) {
        let vr = self.vr(name);
        self.instance.set_boolean(&[vr], &[value as i32]).unwrap_or_else(|e| panic!("set {name}: {e}"));
    }

    pub fn get(&mut self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut v = [f64::NAN];
        self.instance.get_real(&[vr], &mut v).unwrap_or_else(|e| panic!("get {name}: {e}"));
        v[0]
    }

    pub fn get_many(&mut self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| self.vr(n)).collect();
        let mut v = vec![f64::NAN; names.len()];
        self.instance.get_real(&vrs, &mut v).expect("fmi2GetReal");
        v
    }

    pub fn get_bool(&mut self, name: &str) -> bool {
        let vr = self.vr(name);
        let mut v = [0];
        self.instance.get_boolean(&[vr], &mut v).unwrap_or_else(|e| panic!("get {name}: {e}"));
        v[0] != 0
    }

    /// Sets the parameters, then initialises for a run from 0 without stop time.
    pub fn initialise(&mut self, reals: &[(&str, f64)], booleans: &[(&str, bool)]) {
        for &(n, v) in reals {
            self.set(n, v);
        }
        for &(n, v) in booleans {
            self.set_bool(n, v);
        }
        self.instance.setup_experiment(None, 0.0, None).expect("fmi2SetupExperiment");
        self.instance.enter_initialization_mode().expect("fmi2EnterInitializationMode");
        self.instance.exit_initialization_mode().expect("fmi2ExitInitializationMode");
        self.time = 0.0;
    }

    pub fn step(&mut self, h: f64) {
        self.instance.do_step(self.time, h, true).unwrap_or_else(|e| panic!("fmi2DoStep at {}: {e}", self.time));
        self.time += h;
    }

    /// `n` steps of `h`, with communication points computed as k*h like most masters.
    pub fn run(&mut self, h: f64, n: usize) {
        let t0 = self.time;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            self.instance.do_step(t, h, true).unwrap_or_else(|e| panic!("fmi2DoStep at {t}: {e}"));
        }
        self.time = t0 + n as f64 * h;
    }
}

/// The plant's measured state in the order of q = [y_T, φ_R, b_C, φ_L] and q̇.
pub const PLANT_STATE: [&str; 8] = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"];

/// Measurements the controller takes from the plant, by the same names.
pub const MEASUREMENTS: [&str; 8] = PLANT_STATE;

/// One sample of a closed-loop run.
#[derive(Clone, Debug)]
pub struct Sample {
    pub t: f64,
    pub y_l: f64,
    pub y_l_ref: f64,
    pub phi_l: f64,
    pub phi_l_ref: f64,
    pub tau: [f64; 2],
}

/// A target change at time t.
#[derive(Clone, Copy, Debug)]
pub struct TargetChange {
    pub t: f64,
    pub y_l: f64,
    pub phi_l: f64,
}

/// Plant and controller coupled through FMI, the controller first in each step
/// (Gauss–Seidel: its torque computed from the measurements at t acts on [t, t + h]).
pub fn closed_loop(
    plant_params: &[(&str, f64)],
    plant_bools: &[(&str, bool)],
    controller_params: &[(&str, f64)],
    controller_ints: &[(&str, i32)],
    controller_bools: &[(&str, bool)],
    targets: &[TargetChange],
    t_end: f64,
    h: f64,
) -> Vec<Sample> {
    let plant_fmu = import("CranePlant");
    let controller_fmu = import("CraneController");
    let mut plant = Sim::new(&plant_fmu, "plant");
    let mut ctrl = Sim::new(&controller_fmu, "controller");
    plant.initialise(plant_params, plant_bools);
    for &(n, v) in controller_params {
        ctrl.set(n, v);
    }
    for &(n, v) in controller_ints {
        let vr = ctrl.vr(n);
        ctrl.instance.set_integer(&[vr], &[v]).unwrap_or_else(|e| panic!("set {n}: {e}"));
    }
    // Measurements and scheduling inputs are known before initialisation.
    let meas = plant.get_many(&MEASUREMENTS);
    for (n, v) in MEASUREMENTS.iter().zip(&meas) {
        ctrl.set(n, *v);
    }
    let m_l = plant.get("m_L_meas");
    let l_r0 = plant.get("l_R0_meas");
    ctrl.set("m_L", m_l);
    ctrl.set("l_R0", l_r0);
    ctrl.initialise(&[], controller_bools);
    let n = (t_end / h).round() as usize;
    let mut out = Vec::with_capacity(n);
    let mut next_target = 0;
    for k in 0..n {
        let t = k as f64 * h;
        while next_target < targets.len() && targets[next_target].t <= t + 1e-12 {
            ctrl.set("y_L_target", targets[next_target].y_l);
            ctrl.set("phi_L_target", targets[next_target].phi_l);
            next_target += 1;
        }
        let meas = plant.get_many(&MEASUREMENTS);
        for (name, v) in MEASUREMENTS.iter().zip(&meas) {
            ctrl.set(name, *v);
        }
        ctrl.set("m_L", m_l);
        ctrl.set("l_R0", l_r0);
        ctrl.instance.do_step(t, h, true).unwrap_or_else(|e| panic!("controller step at {t}: {e}"));
        let c = ctrl.get_many(&["tau_MT", "tau_MC", "y_L_ref", "phi_L_ref"]);
        plant.set("tau_MT", c[0]);
        plant.set("tau_MC", c[1]);
        let y = plant.get_many(&["y_L", "phi_L"]);
        out.push(Sample { t, y_l: y[0], y_l_ref: c[2], phi_l: y[1], phi_l_ref: c[3], tau: [c[0], c[1]] });
        plant.instance.do_step(t, h, true).unwrap_or_else(|e| panic!("plant step at {t}: {e}"));
    }
    out
}

/// The paper's linear model (1)–(7), written here from the paper, independently of the
/// models' code.
pub mod paper {
    use nalgebra::{SMatrix, SVector};

    pub type Mat8 = SMatrix<f64, 8, 8>;

    /// Nominal parameters (design note §5), written here again rather than taken from the
    /// plant's code.
    pub struct P {
        pub m_t: f64,
        pub j_mt: f64,
        pub k_gt: f64,
        pub j_mc: f64,
        pub k_gc: f64,
        pub m_l: f64,
        pub j_lx: f64,
        pub s_l: f64,
        pub l: f64,
        pub d_t: f64,
        pub d_c: f64,
        pub g: f64,
    }

    pub const NOMINAL: P = P {
        m_t: 1500.0,
        j_mt: 0.02,
        k_gt: 150.0,
        j_mc: 0.002,
        k_gc: 628.0,
        m_l: 930.0,
        j_lx: 250.0,
        s_l: 0.6,
        l: 4.85,
        d_t: 500.0,
        d_c: 1000.0,
        g: 9.81,
    };

    /// ẋ = A x + B u of the paper's (1)–(7), x = [q, q̇], u = [F_MT, F_MC].
    pub fn paper_state_space(p: &P) -> (Mat8, SMatrix<f64, 8, 2>) {
        let (m, l, s, g) = (p.m_l, p.l, p.s_l, p.g);
        let m11 = p.m_t + p.j_mt * p.k_gt * p.k_gt + m;
        #[rustfmt::skip]
        let mm = SMatrix::<f64, 4, 4>::new(
            m11,   m * l,     m,                          m * s,
            m * l, m * l * l, m * l,                      m * l * s,
            m,     m * l,     m + p.j_mc * p.k_gc * p.k_gc, m * s,
            m * s, m * l * s, m * s,                      m * s * s + p.j_lx,
        );
        let d = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::new(p.d_t, 0.0, p.d_c, 0.0));
        #[rustfmt::skip]
        let k = SMatrix::<f64, 4, 4>::new(
            0.0, 0.0,       0.0,   0.0,
            0.0, m * l * g, 0.0,   0.0,
            0.0, 0.0,       0.0,   m * g,
            0.0, 0.0,       m * g, m * s * g,
        );
        let mut fu = SMatrix::<f64, 4, 2>::zeros();
        fu[(0, 0)] = 1.0;
        fu[(2, 1)] = 1.0;
        let minv = mm.try_inverse().unwrap();
        let mut a = Mat8::zeros();
        a.fixed_view_mut::<4, 4>(0, 4).copy_from(&SMatrix::<f64, 4, 4>::identity());
        a.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-minv * k));
        a.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-minv * d));
        let mut b = SMatrix::<f64, 8, 2>::zeros();
        b.fixed_view_mut::<4, 2>(4, 0).copy_from(&(minv * fu));
        (a, b)
    }
}
