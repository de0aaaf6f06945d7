//! The `direct_shear` program's body run through the library as the example's `main` runs it, on the smallest
//! box that still shears like a granular layer (`--length 0.09`: 26 corn grains, about two layers), so that it
//! takes about a second in the dev profile. At `--length 0.06` the 12 grains form 1.5 layers and roll over the
//! plate instead of sliding on it (plate friction angle 1.4 deg measured, seed 1): too small to test friction.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::direct_shear::{run_direct_shear, DirectShearCli, NAME};
use dem_experiments::{run, Metric, Report};
mod common;

fn dir(name: &str) -> std::path::PathBuf {
    common::out_dir("direct_shear", name)
}

fn go(name: &str, extra: &[&str]) -> Report {
    let mut args = vec!["--length", "0.09"];
    args.extend_from_slice(extra);
    let cli: DirectShearCli =
        try_parse_from(common::quick_args("direct_shear", name, &args)).expect("valid flags");
    let path = run(NAME, &cli.common, |exp| run_direct_shear(exp, &cli)).expect("the run succeeds");
    Report::read(path).unwrap()
}

/// A steel plate under the upper half at 2 kPa: the report has the contract's metrics, files and references;
/// the servo platen holds 2 kPa within 2 % (issue 5) after consolidation and on average while shearing; the
/// plate's own shear-to-normal ratio cannot exceed the Coulomb bound mu_steel = tan(14.9 deg) (1e-9) and is
/// above half of it (the grains slide on the plate once the box has moved 6.5 % of its length).
///
/// Ignored on main after the merges (plate angle 1.44 deg); passes again since the loose fill is 3 x, not
/// 2.4 x, the settled height (`lab_scene::LOOSE_HEIGHT_FACTOR`): a different fill of this 60 mm box. Small
/// boxes now and then jam between their side walls (see `calibrate`'s docs), so the 1.44 deg was likely
/// that fill's jam rather than a bug of the plate; not proven.
#[test]
fn steel_plate_run_writes_the_contract_and_holds_the_stress() {
    let r = go("steel", &["--against", "steel"]);
    assert_eq!((r.experiment.as_str(), r.dim), ("direct_shear", 2));
    let angle = r.metric_number("friction_angle_deg").unwrap();
    assert!(angle > 0.0 && angle < 60.0, "angle {angle}");
    for m in ["shear_stress_pa", "shear_displacement_m"] {
        assert!(
            matches!(r.get_metric(m), Some(Metric::Array(v)) if v.len() > 10),
            "{m}"
        );
    }
    let held = r.metric_number("normal_stress_pa").unwrap();
    assert!((held / 2000.0 - 1.0).abs() < 0.02, "held {held}");
    assert!(r.metric_number("normal_stress_error_consolidated").unwrap() < 0.02);
    let plate = r.metric_number("plate_friction_angle_deg").unwrap();
    let bound = 14.9f64;
    assert!(
        plate <= bound + 1e-9 && plate > 0.5 * bound,
        "plate {plate}"
    );
    assert!(r.metric_number("inertial_number").unwrap() < 1e-3);
    for f in ["shear_stress.csv", "shear_stress.png"] {
        assert!(r.files.iter().any(|x| x == f), "{f}");
    }
    assert_eq!(r.references.len(), 2);
}

/// Values wrong on their own exit with status 2 naming the flag and the value.
#[test]
fn bad_flags_exit_2() {
    for (flag, value) in [
        ("--normal-stress-pa", "-5"),
        ("--against", "wood"),
        ("--material", "sand"),
        ("--speed", "0"),
    ] {
        let e = try_parse_from::<DirectShearCli, _, _>(["direct_shear", flag, value]).unwrap_err();
        assert_eq!(clap_exit_code(&e), 2, "{flag} {value}");
        assert!(e.to_string().contains(value), "{e}");
    }
}

/// `--checkpoint-every 0.1` while shearing (0.59 s of shear on the 90 mm box), then `--resume` from a middle checkpoint: the
/// metrics and `shear_stress.csv` are the same bits as the run that wrote the checkpoints.
#[test]
fn resumed_shear_gives_the_same_bits() {
    let full = go("ckpt-full", &["--checkpoint-every", "0.1"]);
    let middle_name = common::middle_checkpoint(&full);
    let middle = dir("ckpt-full").join(&middle_name);
    let resumed = go("ckpt-resumed", &["--resume", middle.to_str().unwrap()]);
    assert_eq!(full.metrics, resumed.metrics);
    assert_eq!(full.steps, resumed.steps);
    let csv = |d: &str| std::fs::read(dir(d).join("shear_stress.csv")).unwrap();
    assert_eq!(csv("ckpt-full"), csv("ckpt-resumed"));
}

/// A failed run keeps its data: a NaN velocity injected into clump 0 after shear step 2000 (through the
/// library hook [`run_direct_shear_with`] and `World::clump_velocity_mut`; no flag; until session 9 into
/// particle 0's velocity, which the clump stages now overwrite, a member carrying no state of its own)
/// stops the run at the next step with exit status 1 naming the non-finite state; `report.json` says `status: "failed"` and lists `shear_stress.csv`, which holds the
/// samples up to the failure (18 with seed 1, at least 5 asserted; all finite, the displacement growing).
#[test]
fn a_failed_shear_keeps_the_samples_so_far() {
    use dem_experiments::direct_shear::run_direct_shear_with;
    let cli: DirectShearCli = try_parse_from(common::quick_args(
        "direct_shear",
        "fail",
        &["--length", "0.09"],
    ))
    .expect("valid flags");
    let e = run(NAME, &cli.common, |exp| {
        run_direct_shear_with(exp, &cli, &mut |w, step| {
            if step == 2000 {
                w.clump_velocity_mut(0).expect("a clump").x = f64::NAN;
            }
        })
    })
    .unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("non-finite"), "{e}");
    let r = Report::read(dir("fail").join("report.json")).unwrap();
    assert_eq!(r.status.as_deref(), Some("failed"));
    assert!(
        r.files.iter().any(|f| f == "shear_stress.csv"),
        "{:?}",
        r.files
    );
    let csv = std::fs::read_to_string(dir("fail").join("shear_stress.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 5, "{} rows", rows.len());
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    assert!(
        rows.windows(2).all(|w| w[1][0] > w[0][0]),
        "displacement grows"
    );
}

/// Gravel (3D) on a steel plate at 2 kPa, in a 150 x 150 mm box of mesh walls (70 mm high: the upper
/// half of 35 mm filled, about eight 19 mm grains across, two high), sheared at 30 mm/s (inertial
/// number 2.6e-3, to keep the test near 10 s in the dev profile). Physics asserted: the servo platen
/// holds 2 kPa within 2 % (issue 5) on average while shearing; the plate's own shear-to-normal ratio
/// cannot exceed the Coulomb bound atan(0.53) = 27.9 deg (1e-9). Not asserted at this size (measured
/// session 5, seeds 1-4, release): the largest servo error over 0.02 s after the consolidation (6.2 %,
/// 0.1 %, 0.9 %, 86 %: one of 54 clumps of up to 82 mm rolling under the platen moves it) and the sign of
/// the plate angle (3.9, -9.1, 12.9, 16.2 deg: the mean over the window of two layers of grains).
/// Measured (seed 1, at 10 mm/s): plate 3.6 deg, box 4.9 deg: two layers of gravel on the plate roll more than they
/// slide (as the 2D 60 mm box did), so no lower bound nearer the Coulomb one is asserted at this size.
#[test]
fn gravel_on_a_steel_plate() {
    let cli: DirectShearCli = try_parse_from(common::quick_args(
        "direct_shear",
        "gravel-steel",
        &[
            "--material",
            "gravel",
            "--against",
            "steel",
            "--length",
            "0.15",
        ],
    ))
    .expect("valid flags");
    let path = run(NAME, &cli.common, |exp| run_direct_shear(exp, &cli)).expect("the run succeeds");
    let r = Report::read(path).unwrap();
    assert_eq!((r.experiment.as_str(), r.dim), ("direct_shear", 3));
    let held = r.metric_number("normal_stress_pa").unwrap();
    assert!((held / 2000.0 - 1.0).abs() < 0.02, "held {held}");
    assert!(r
        .metric_number("normal_stress_error_consolidated")
        .unwrap()
        .is_finite());
    let plate = r.metric_number("plate_friction_angle_deg").unwrap();
    let bound = 0.53f64.atan().to_degrees();
    assert!(plate.is_finite() && plate <= bound + 1e-9, "plate {plate}");
    let angle = r.metric_number("friction_angle_deg").unwrap();
    assert!(angle.is_finite(), "angle {angle}");
}

/// Gravel (3D) against the material (the program's default `--against`), which failed at quick before
/// session 6 ("the fill did not settle within 3 s": a 3D gravel pack creeps for seconds after landing;
/// the fill's cap is now 5 s in 3D, [`dem_experiments::lab_scene::SceneDim::FILL_MAX_TIME`]). The
/// 150 mm box (70 mm high, the whole height filled) at the quick gravel speed 0.03 m/s, the smallest
/// size that still has two grain layers per half; here (seed 1) the fill settles at 3.07 s, past the old
/// 3 s cap, so this run failed before (measured, release: 131 s wall on the loaded machine, 272 spheres,
/// 457 029 steps, 24.4 deg). Asserted: the run succeeds, the fill settled within
/// the cap (its time is reported), the servo holds 2 kPa within 2 % on average while shearing (issue 5),
/// and the friction angle is a finite angle between 0 and 90 deg (no tighter bound at two layers: the
/// steel-plate test's doc gives the scatter).
#[test]
fn gravel_against_the_material_runs() {
    let cli: DirectShearCli = try_parse_from(common::quick_args(
        "direct_shear",
        "gravel-material",
        &["--material", "gravel", "--length", "0.15"],
    ))
    .expect("valid flags");
    let path = run(NAME, &cli.common, |exp| run_direct_shear(exp, &cli)).expect("the run succeeds");
    let r = Report::read(path).unwrap();
    assert_eq!((r.experiment.as_str(), r.dim), ("direct_shear", 3));
    let speed = r
        .parameters
        .get("shear_speed_m_per_s")
        .and_then(|v| v.as_f64());
    assert_eq!(speed, Some(0.03));
    let fill = r.metric_number("fill_time_s").unwrap();
    assert!(fill > 0.0 && fill <= 5.0 + 1e-3, "fill {fill} s");
    assert_eq!(
        r.metric_number("fill_settled"),
        Some(1.0),
        "the fill settled"
    );
    let held = r.metric_number("normal_stress_pa").unwrap();
    assert!((held / 2000.0 - 1.0).abs() < 0.02, "held {held}");
    let angle = r.metric_number("friction_angle_deg").unwrap();
    assert!(
        angle.is_finite() && angle > 0.0 && angle < 90.0,
        "angle {angle}"
    );
}
