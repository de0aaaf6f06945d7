//! What the CLI tests share: a fresh output directory per test and the flags of a quiet, quick,
//! single-threaded run, so each test states only what it changes.
//!
//! Each test binary includes this module and uses a part of it.
#![allow(dead_code)]

use std::path::PathBuf;

/// The scratch path `name` of these tests: under cargo's `CARGO_TARGET_TMPDIR` (the target
/// directory's `tmp/`, which `cargo clean` removes), not the system temp dir, and without the
/// process id, so a rerun reuses the same paths instead of leaving one more set behind. Each test
/// clears its own path before it writes there.
pub fn scratch(name: &str) -> PathBuf {
    std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// The output directory of test `name` of `program` ([`scratch`]).
pub fn out_dir(program: &str, name: &str) -> PathBuf {
    scratch(&format!("{program}-cli-test-{name}"))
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

/// The array metric `m` of `report`; the test fails if it is missing or not an array.
pub fn array_metric(report: &dem_experiments::Report, m: &str) -> Vec<f64> {
    match report.get_metric(m) {
        Some(dem_experiments::Metric::Array(v)) => v.clone(),
        other => panic!("metric {m}: {other:?}"),
    }
}

/// The flag-value pairs of `defaults` less those whose flag `extra` sets, then `extra`: a test's
/// defaults with what it changes.
pub fn merged_flags<'a>(defaults: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    let mut args: Vec<&str> = defaults
        .chunks(2)
        .filter(|kv| !extra.contains(&kv[0]))
        .flatten()
        .copied()
        .collect();
    args.extend_from_slice(extra);
    args
}

/// The middle one (in name order, which is step order) of the checkpoint files a report lists; the
/// test fails unless there are at least two, so a resume from it continues a run that went on.
pub fn middle_checkpoint(report: &dem_experiments::Report) -> String {
    let mut ckpts: Vec<&String> = report
        .files
        .iter()
        .filter(|f| f.contains("checkpoint"))
        .collect();
    ckpts.sort();
    assert!(ckpts.len() >= 2, "{:?}", report.files);
    ckpts[ckpts.len() / 2].clone()
}

/// Checks that the series `vtk/NAME.pvd` in `dir` lists more than two frames and that each file it
/// lists is in `dir/vtk` (a resumed run copies the frames written before its checkpoint).
pub fn assert_pvd_frames_on_disk(dir: &std::path::Path, name: &str) {
    let pvd = std::fs::read_to_string(dir.join("vtk").join(format!("{name}.pvd"))).unwrap();
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert!(files.len() > 2, "{pvd}");
    for f in files {
        assert!(dir.join("vtk").join(f).is_file(), "{f}");
    }
}

/// Whether `needle` occurs in `haystack` (a checkpoint's bytes, say).
pub fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}
