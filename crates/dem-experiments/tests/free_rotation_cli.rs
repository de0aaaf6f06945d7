//! The `free_rotation` program's body, run through the library as the example's `main` runs it: a quick run
//! writes the contract's metrics and CSV, conserves energy and angular momentum and follows the analytic
//! solution; a checkpoint resumes to the same bits; bad flags exit with status 2.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::free_rotation::{run_free_rotation, FreeRotationCli, NAME};
use dem_experiments::{run, Report};
mod common;

fn dir(name: &str) -> std::path::PathBuf {
    common::out_dir("free_rotation", name)
}

fn parse(name: &str, extra: &[&str]) -> FreeRotationCli {
    try_parse_from(common::quick_args("free_rotation", name, extra)).expect("valid flags")
}

fn go(name: &str, extra: &[&str]) -> Report {
    let cli = parse(name, extra);
    let path =
        run(NAME, &cli.common, |exp| run_free_rotation(exp, &cli)).expect("the run succeeds");
    Report::read(path).unwrap()
}

fn arr(r: &Report, m: &str) -> Vec<f64> {
    match r.get_metric(m) {
        Some(dem_experiments::Metric::Array(v)) => v.clone(),
        other => panic!("metric {m}: {other:?}"),
    }
}

/// Quick run (defaults: I = 1,2,3, w = 0.01,2,0.01 near the unstable intermediate axis, dt = 1e-3 s, 20 s):
/// every contract metric present; the world angular momentum conserved to 1e-12 relative (the scheme conserves
/// it to round-off); kinetic energy to 1e-5 (O(dt^2) bounded error); the body-frame angular velocity within
/// 1e-3 rad/s of the analytic solution throughout (measured ~2e-4 at dt = 1e-3); the CSV has a header and
/// one row per step from t = 0.
#[test]
fn quick_run_writes_the_contract_and_matches_the_analytic_solution() {
    let r = go("quick", &[]);
    assert_eq!(
        (r.experiment.as_str(), r.dim, r.particles, r.steps),
        ("free_rotation", 3, 1, 20_000)
    );
    let l0 = arr(&r, "angular_momentum_world_before_kg_m2_per_s");
    let l1 = arr(&r, "angular_momentum_world_after_kg_m2_per_s");
    let n0 = l0.iter().map(|x| x * x).sum::<f64>().sqrt();
    for k in 0..3 {
        assert!((l0[k] - l1[k]).abs() < 1e-12 * n0, "L {l0:?} -> {l1:?}");
    }
    let e0 = r.metric_number("kinetic_energy_before_j").unwrap();
    let e1 = r.metric_number("kinetic_energy_after_j").unwrap();
    assert!(((e1 - e0) / e0).abs() < 1e-5, "E {e0} -> {e1}");
    assert_eq!(arr(&r, "omega_body_after_rad_per_s").len(), 3);
    let err = r.metric_number("omega_body_error_max_rad_per_s").unwrap();
    assert!(err < 1e-3, "max error {err:e}");
    let csv = std::fs::read_to_string(dir("quick").join("omega_body.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("time_s,w1_rad_per_s,w2_rad_per_s,w3_rad_per_s")
    );
    assert_eq!(lines.count(), 20_001);
    assert!(
        r.files.iter().any(|f| f == "omega_body.csv")
            && r.files.iter().any(|f| f == "omega_body.png")
    );
    assert!(!r.references.is_empty());
}

/// A checkpoint at 0.25 s, then a resumed run: the same metrics, bit for bit.
#[test]
fn checkpoint_resumes_to_the_same_bits() {
    let extra = [
        "--duration",
        "0.5",
        "--omega",
        "1,0.3,-2",
        "--orientation",
        "0.6,0.8,0,0",
    ];
    let mut with = extra.to_vec();
    with.extend(["--checkpoint-every", "0.25"]);
    let full = go("ckpt", &with);
    let ckpt = full
        .files
        .iter()
        .find(|f| f.contains("checkpoint"))
        .expect("a checkpoint written");
    let file = dir("ckpt").join(ckpt);
    let mut res = extra.to_vec();
    res.extend(["--resume", file.to_str().unwrap()]);
    let resumed = go("resumed", &res);
    assert_eq!(full.metrics, resumed.metrics);
}

/// Values wrong on their own exit with status 2 naming the flag and the value.
#[test]
fn bad_flags_exit_2() {
    let e = try_parse_from::<FreeRotationCli, _, _>(["free_rotation", "--dt", "-1"]).unwrap_err();
    assert_eq!(clap_exit_code(&e), 2);
    assert!(
        e.to_string().contains("--dt") && e.to_string().contains("-1"),
        "{e}"
    );
    for (flag, value) in [
        ("--inertia", "1,2"),
        ("--inertia", "1,-2,3"),
        ("--omega", "1,x,3"),
        ("--orientation", "1,1,0,0"),
    ] {
        let cli = try_parse_from::<FreeRotationCli, _, _>(["free_rotation", flag, value]).unwrap();
        let err = cli.config().unwrap_err();
        assert_eq!(err.exit_code(), 2, "{err}");
        assert!(
            err.to_string().contains(flag) && err.to_string().contains(value),
            "{err}"
        );
    }
    let cli = try_parse_from::<FreeRotationCli, _, _>(["free_rotation", "--dim", "2"]).unwrap();
    assert_eq!(cli.config().unwrap_err().exit_code(), 2);
}
