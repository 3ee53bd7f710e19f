//! What the command-line test files share: the binary under test and a
//! scratch folder per test.

// Each test file is its own crate and uses only some of these.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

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
