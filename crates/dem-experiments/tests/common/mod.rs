//! What the CLI tests share: a fresh output directory per test and the flags of a quiet, quick,
//! single-threaded run, so each test states only what it changes.

use std::path::PathBuf;

/// The output directory of test `name` of `program`, unique to this test process.
pub fn out_dir(program: &str, name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("{program}-cli-test-{}-{name}", std::process::id()))
}

/// The command line `program --quiet --fidelity quick --threads 1 --out DIR EXTRA...` of test `name`,
/// with DIR (from [`out_dir`]) removed first so the run starts from nothing.
pub fn quick_args(program: &str, name: &str, extra: &[&str]) -> Vec<String> {
    let out = out_dir(program, name);
    let _ = std::fs::remove_dir_all(&out);
    let mut args: Vec<String> = [
        program,
        "--quiet",
        "--fidelity",
        "quick",
        "--threads",
        "1",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(out.display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}
