//! Helpers for the integration tests: load a packaged FMU from `dist/` with the `fmi`
//! crate (an importer written independently of this project) and drive it by variable
//! name, with value references looked up in the modelDescription.xml it ships.

pub mod counting_alloc;
pub mod host;
pub mod isolate;
pub mod raw;
pub mod sim;
pub mod timing;

use std::path::PathBuf;

use fmi::fmi2::import::Fmi2Import;

/// What the integration tests load besides the sources: the packaged FMUs and the builds
/// with the test-only hooks, which `./test.sh` makes before it runs `cargo test`.
pub const ARTIFACTS: [&str; 4] = [
    "dist/CranePlant.fmu",
    "dist/CraneController.fmu",
    "target/hooks/debug/libcrane_plant.so",
    "target/hooks/debug/libcrane_controller.so",
];

/// Stops the test binary with one message when the artifacts are missing (a fresh clone
/// under `cargo test --workspace`), instead of every test failing on its own. The message
/// goes to the process's stderr directly: the test harness does not capture it.
pub fn require_artifacts() {
    static CHECKED: std::sync::Once = std::sync::Once::new();
    CHECKED.call_once(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let missing: Vec<&str> = ARTIFACTS.iter().copied().filter(|a| !root.join(a).exists()).collect();
        if !missing.is_empty() {
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "\nfmu-tests: missing {}.\nThe integration tests run on the packaged FMUs: run ./test.sh (it installs what the tests \
                 need, packages dist/, builds target/hooks, then runs cargo test and the Python tests).\n",
                missing.join(", ")
            );
            std::process::exit(101);
        }
    });
}

/// `dist/<name>.fmu` of this checkout; the test command runs `./package.sh` first.
pub fn dist_fmu(name: &str) -> PathBuf {
    require_artifacts();
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("dist").join(format!("{name}.fmu"))
}

pub fn import(name: &str) -> Fmi2Import {
    fmi::import::from_path::<Fmi2Import>(dist_fmu(name)).expect("the fmi crate imports the FMU")
}

pub use sim::Sim;

/// This process's resident memory in KiB (Linux).
pub fn resident_kib() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|p| p.parse().ok()).expect("resident pages");
    pages * 4
}

/// A new instance, panicking with the importer's message if instantiation fails.
pub fn new_sim(import: &Fmi2Import, instance_name: &str) -> Sim {
    Sim::new(import, instance_name).expect("fmi2Instantiate")
}

/// The plant's measured state in the order of q = [y_T, φ_R, b_C, φ_L] and q̇: the
/// runner's measurement list.
pub use runner::cosim::MEASUREMENTS as PLANT_STATE;

/// The paper's linear model (1)–(7), written here from the paper, independently of the
/// models' code.
pub mod paper {
    use nalgebra::{SMatrix, SVector};

    pub type Mat8 = SMatrix<f64, 8, 8>;

    /// Nominal parameters (docs/model-and-control.md, section 1), written here again rather than taken from the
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

/// Twelve parameters of the controller's gain design, each a little off its default: what a
/// master that sets one variable at a time changes in initialization mode (the
/// initialisation-cost test and bench).
pub const DESIGN_PARAMETERS: [(&str, f64); 12] = [
    ("m_T", 1510.0),
    ("J_Lx", 251.0),
    ("s_L", 0.61),
    ("d_T", 501.0),
    ("d_C", 1001.0),
    // Slightly softer than the defaults (0.5): the defaults' whole-loop certificate holds with
    // a small margin at the robustness corners, and 0.51 with the other changes fails there.
    ("alpha_y", 0.49),
    ("alpha_b", 0.49),
    ("bryson_y_T", 0.752),
    ("bryson_y_L", 1.206),
    ("bryson_b_C", 0.0619),
    ("bryson_F_MT", 3001.0),
    ("bryson_F_MC", 4310.0),
];
