//! The `impact` program's scene, run through the library (`dem_experiments::impact`) as the example's `main`
//! runs it, with the quick fidelity (100 steps per contact) so each run takes milliseconds in debug builds.
//! Measured values are compared with the closed forms of `dem_contact` at the stated tolerances.

use dem::dem_contact::{
    damping_ratio_from_restitution, hertz_contact_duration, hertz_max_force, hertz_max_overlap,
    linear_contact_duration, linear_max_overlap,
};
use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::impact::{run_impact, ImpactCli, NAME};
use dem_experiments::{run, Metric, Report};
mod common;

fn dir(name: &str) -> std::path::PathBuf {
    common::out_dir("impact", name)
}

fn parse(name: &str, extra: &[&str]) -> ImpactCli {
    try_parse_from(common::quick_args("impact", name, extra)).expect("valid flags")
}

fn impact(name: &str, extra: &[&str]) -> Report {
    let cli = parse(name, extra);
    let path = run(NAME, &cli.common, |exp| run_impact(exp, &cli)).expect("the run succeeds");
    Report::read(path).unwrap()
}

fn num(r: &Report, m: &str) -> f64 {
    r.metric_number(m)
        .unwrap_or_else(|| panic!("metric {m} missing"))
}

fn close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        ((got - want) / want).abs() <= rel,
        "{what}: measured {got:e}, closed form {want:e}, tolerance {rel:e} relative"
    );
}

/// Default scene (linear, e = 1, sphere of 10 mm at 1 m/s on a rigid wall, kn = 1e5 N/m): restitution 1 to 1e-6,
/// duration pi sqrt(m/k) to one step (1/100), peak overlap v sqrt(m/k) to 1e-3 (velocity Verlet at 100 steps per
/// contact); the references agree with the metrics; files written.
#[test]
fn linear_wall_matches_closed_forms() {
    let r = impact("linear-wall", &[]);
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
    assert_eq!(
        (r.experiment.as_str(), r.dim, r.particles),
        ("impact", 3, 1)
    );
    close("restitution", num(&r, "restitution_normal"), 1.0, 1e-6);
    close(
        "duration",
        num(&r, "contact_duration_s"),
        linear_contact_duration(m, 1e5, 0.0),
        0.011,
    );
    close(
        "overlap",
        num(&r, "max_overlap_m"),
        linear_max_overlap(m, 1e5, 0.0, 1.0),
        1e-3,
    );
    assert!(num(&r, "energy_error") < 1e-3);
    assert!(
        r.references.iter().all(|x| x.relative_error.abs() < 0.011),
        "{:?}",
        r.references
    );
    assert_eq!(r.get_metric("tangential_restitution"), Some(&Metric::Null));
    assert_eq!(r.files, ["time_series.csv", "normal_force.png"]);
    let dt = r.parameters.get("dt_s").and_then(|v| v.as_f64()).unwrap();
    assert_eq!(dt, r.dt_s);
}

/// Two identical Hertz particles head on (E = 1e8 Pa, nu = 0.3, e = 1): m* = m/2, R* = R/2, v = 2 m/s;
/// duration (Johnson 1985) to 1.1 % (one step of 100), peak force and overlap to 1e-3, restitution to 1e-6.
/// Damped and clamped linear (e = 0.5, no tension): restitution to 0.5 % of the clamped closed form, which is
/// not the requested 0.5; with tension it is 0.5 to 1 % (first-order dashpot error of velocity Verlet).
#[test]
fn hertz_pair_and_damped_linear() {
    let r = impact(
        "hertz-pair",
        &[
            "--target", "particle", "--model", "hertz", "--youngs", "1e8",
        ],
    );
    let m = 0.5 * 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
    let e_star = 1e8 / (2.0 * (1.0 - 0.09));
    let (r_eff, v) = (0.005, 2.0);
    assert_eq!(r.particles, 2);
    close("restitution", num(&r, "restitution_normal"), 1.0, 1e-6);
    close(
        "duration",
        num(&r, "contact_duration_s"),
        hertz_contact_duration(m, r_eff, e_star, v),
        0.011,
    );
    close(
        "force",
        num(&r, "max_normal_force_n"),
        hertz_max_force(m, r_eff, e_star, v),
        1e-3,
    );
    close(
        "overlap",
        num(&r, "max_overlap_m"),
        hertz_max_overlap(m, r_eff, e_star, v),
        1e-3,
    );
    let vz = r.get_metric("target_velocity_after_m_per_s").unwrap();
    assert!(vz.is_finite());

    let clamped = impact("clamped", &["--restitution", "0.5"]);
    let e = num(&clamped, "restitution_normal");
    let reference = clamped
        .references
        .iter()
        .find(|x| x.metric == "restitution_normal")
        .unwrap();
    assert!(
        reference.relative_error.abs() < 5e-3 && (e - 0.5).abs() > 0.04,
        "{e} {reference:?}"
    );
    let tension = impact("tension", &["--restitution", "0.5", "--allow-tension"]);
    close(
        "restitution with tension",
        num(&tension, "restitution_normal"),
        0.5,
        0.01,
    );
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
    let beta = damping_ratio_from_restitution(0.5);
    close(
        "duration with tension",
        num(&tension, "contact_duration_s"),
        linear_contact_duration(m, 1e5, beta),
        0.011,
    );
}

/// A disc sliding throughout (2D, vt = 3 m/s, mu = 0.3, e = 1): v_x' = v_x - mu (1 + e) v_n, to 1e-6; the
/// contact point still slides forward, so the rebound angle is positive; a spin is a number in 2D.
#[test]
fn sliding_disc_and_checkpoint_resume() {
    let r = impact(
        "slide-2d",
        &["--dim", "2", "--tangential-speed", "3", "--friction", "0.3"],
    );
    assert_eq!(r.dim, 2);
    close(
        "tangential restitution",
        num(&r, "tangential_restitution"),
        (3.0 - 0.6) / 3.0,
        1e-6,
    );
    assert!(num(&r, "rebound_angle_deg") > 0.0);
    assert!(r
        .get_metric("spin_after_rad_per_s")
        .unwrap()
        .as_number()
        .is_some());

    // A checkpoint, then a resumed run: the same bits.
    let full = impact(
        "ckpt",
        &[
            "--checkpoint-every",
            "5e-4",
            "--spin",
            "-1,2,3",
            "--friction",
            "0.2",
        ],
    );
    let middle_name = common::middle_checkpoint(&full);
    // a checkpoint in the middle of the run (World state and loop state, restored)
    let file = dir("ckpt").join(&middle_name);
    let resumed = impact(
        "resumed",
        &[
            "--resume",
            file.to_str().unwrap(),
            "--spin",
            "-1,2,3",
            "--friction",
            "0.2",
        ],
    );
    assert_eq!(full.metrics, resumed.metrics);
    assert_eq!((full.steps, full.dt_s), (resumed.steps, resumed.dt_s));
    let csv = |d: &str| std::fs::read(dir(d).join("time_series.csv")).unwrap();
    assert_eq!(csv("ckpt"), csv("resumed"));
    // other inputs than the checkpoint's: refused, naming --resume (exit 2)
    let cli = parse(
        "resumed-other",
        &["--resume", file.to_str().unwrap(), "--friction", "0.3"],
    );
    let e = dem_experiments::run("impact", &cli.common, |exp| {
        dem_experiments::impact::run_impact(exp, &cli)
    })
    .unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--resume"), "{e}");
}

/// Values wrong on their own exit with status 2 naming the flag and the value; a time step above the stable
/// limit exits with 1 naming both numbers.
#[test]
fn bad_flags_exit_2_and_unstable_dt_exits_1() {
    let e = try_parse_from::<ImpactCli, _, _>(["impact", "--radius", "-1"]).unwrap_err();
    assert_eq!(clap_exit_code(&e), 2);
    assert!(
        e.to_string().contains("--radius") && e.to_string().contains("-1"),
        "{e}"
    );
    for (flag, value) in [
        ("--restitution", "1.5"),
        ("--poisson", "0.5"),
        ("--spin", "1,2"),
    ] {
        let cli = try_parse_from::<ImpactCli, _, _>(["impact", flag, value]).unwrap();
        let err = cli.config().unwrap_err();
        assert_eq!(err.exit_code(), 2, "{err}");
        assert!(
            err.to_string().contains(flag) && err.to_string().contains(value),
            "{err}"
        );
    }
    let cli = parse("unstable", &["--dt", "1e-3"]);
    let err = run(NAME, &cli.common, |exp| run_impact(exp, &cli)).unwrap_err();
    assert_eq!(err.exit_code(), 1);
    let msg = err.to_string();
    assert!(msg.contains("1e-3") && msg.contains("6.472"), "{msg}");
}

/// A failed run keeps its data: a NaN velocity injected into the particle at step 50 (through the
/// library hook `run_impact_with`; no flag), stops the run at that step with exit status 1 naming the
/// non-finite state; `report.json` says `status: "failed"` and lists `time_series.csv`, which holds the 51
/// rows (t = 0 to step 50) before the failure, all finite, time growing.
#[test]
fn a_failed_impact_keeps_the_rows_so_far() {
    use dem_experiments::impact::run_impact_with;
    let cli = parse("fail", &[]);
    let e = run(NAME, &cli.common, |exp| {
        run_impact_with(exp, &cli, &mut |step| step == 50)
    })
    .unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("non-finite"), "{e}");
    let r = Report::read(dir("fail").join("report.json")).unwrap();
    assert_eq!(r.status.as_deref(), Some("failed"));
    assert!(
        r.files.iter().any(|f| f == "time_series.csv"),
        "{:?}",
        r.files
    );
    let csv = std::fs::read_to_string(dir("fail").join("time_series.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 51);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]), "time grows");
}
