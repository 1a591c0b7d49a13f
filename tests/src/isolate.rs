//! Runs a test's body in a child process (the test binary itself, filtered to that one
//! test), so that a crash, an abort or a hang of the code under test fails the test instead
//! of killing or blocking the whole run. A hang is cut off after a time limit.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHILD_ENV: &str = "FMU_TESTS_ISOLATED";

/// What the child printed and how it ended.
pub struct ChildRun {
    pub success: bool,
    pub timed_out: bool,
    pub stdout: String,
    pub stderr: String,
}

/// Whether this process is the child running `test`.
fn is_child(test: &str) -> bool {
    std::env::var(CHILD_ENV).is_ok_and(|t| t == test)
}

/// In the parent: runs this test binary again for `test` only, with `body` executed there,
/// and returns how the child ended. In the child: runs `body` (its panics fail the child).
/// `test` must be the test function's name; `wrapper` a command (e.g. valgrind) to run the
/// child under.
pub fn run_isolated(test: &str, limit: Duration, wrapper: &[&str], body: impl FnOnce()) -> Option<ChildRun> {
    if is_child(test) {
        body();
        return None;
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let (program, mut args): (String, Vec<String>) = match wrapper.split_first() {
        Some((w, rest)) => {
            (w.to_string(), rest.iter().map(|s| s.to_string()).chain([exe.display().to_string()]).collect())
        }
        None => (exe.display().to_string(), vec![]),
    };
    args.extend([test, "--exact", "--nocapture", "--test-threads=1"].map(String::from));
    let mut child = Command::new(&program)
        .args(&args)
        .env(CHILD_ENV, test)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {program}: {e}"));
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let (status, timed_out) = loop {
        if let Some(status) = child.try_wait().expect("waiting for the child") {
            break (Some(status), false);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Some(ChildRun {
        success: status.is_some_and(|s| s.success()),
        timed_out,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    })
}

/// [`run_isolated`] that fails the test unless the child passed within the limit.
pub fn isolated(test: &str, limit: Duration, body: impl FnOnce()) {
    isolated_under(test, limit, &[], body)
}

/// [`isolated`] with the child run under `wrapper` (e.g. valgrind with its options).
pub fn isolated_under(test: &str, limit: Duration, wrapper: &[&str], body: impl FnOnce()) {
    if let Some(run) = run_isolated(test, limit, wrapper, body) {
        assert!(
            run.success,
            "{test} {} in its child process\n--- stdout\n{}\n--- stderr\n{}",
            if run.timed_out { format!("did not finish within {limit:?}") } else { "failed or crashed".into() },
            run.stdout,
            run.stderr
        );
        assert!(run.stdout.contains("1 passed"), "the child did not run {test} (a misspelt name?): {}", run.stdout);
    }
}

/// The same for a test written as `if !in_child(name, limit) { return; }` followed by its
/// body: true in the child, which runs the body; in the parent, false once the child passed.
pub fn in_child(test: &str, limit: Duration) -> bool {
    let mut child = false;
    isolated(test, limit, || child = true);
    child
}
