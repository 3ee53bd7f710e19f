//! What the command-line test files share: the binary under test and a
//! scratch folder per test.

// Each test file is its own crate and uses only some of these.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The stochray binary this test run built.
pub fn stochray() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stochray"))
}

/// An empty folder for the test `name`, unique to this process and to the
/// test file (the crate this module is compiled into).
pub fn scratch(name: &str) -> PathBuf {
    let file = module_path!().split("::").next().unwrap_or("cli");
    let dir = std::env::temp_dir().join(format!("stochray-{file}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `command` (stdin closed, its output kept) and kills it after
/// `seconds`: a case that hangs fails instead of holding up the suite.
pub fn finishes_within(command: &mut Command, seconds: u64) -> Output {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(seconds) {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "still running after {seconds} s: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}
