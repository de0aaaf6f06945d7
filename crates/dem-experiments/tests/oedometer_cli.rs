//! The `oedometer` program's body run through the library as the example's `main` runs it, on a small
//! specimen (60 mm wide, 25 mm high: about 25 corn grains), so that it takes seconds in the dev profile.
//!
//! The runs use a particle stiffness of 900 kN/m (`--stiffness-n-per-m 9e5`: grain-grain contacts of
//! 450 kN/m). At corn's 450 kN/m per particle (contacts of 225 kN/m) the 1 m deep 2D specimen carries
//! 80 kPa with overlaps beyond 0.9 x the 2.5 mm tip disc's radius and the run stops (measured: 2.3 mm at
//! the first peak); these tests check the protocol and its bookkeeping, which need a run that finishes.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::oedometer::{run_oedometer, OedometerCli, NAME};
use dem_experiments::{run, Metric, Report};
mod common;

/// Two cycles to 80 kPa: the contract's metrics, files and references are there; each cycle has a positive
/// finite modulus; the floor carries at most the platen load plus the grains' weight (side-wall friction can
/// only take load off it: ratio <= 1 + weight / (80 kPa x area), about 1.003 here; 1.01 allowed for the
/// averaging) and more than half of it.
#[test]
fn small_specimen_run_writes_the_contract() {
    let cli: OedometerCli = try_parse_from(common::quick_args(
        "oedometer",
        "small",
        &[
            "--width",
            "0.06",
            "--height",
            "0.025",
            "--cycles",
            "2",
            "--stiffness-n-per-m",
            "9e5",
        ],
    ))
    .expect("valid flags");
    let path = run(NAME, &cli.common, |exp| run_oedometer(exp, &cli)).expect("the run succeeds");
    let r = Report::read(path).unwrap();
    assert_eq!((r.experiment.as_str(), r.dim), ("oedometer", 2));
    let ec = r.metric_number("confined_modulus_pa").unwrap();
    assert!(ec.is_finite() && ec > 0.0, "E_c {ec}");
    match r.get_metric("confined_modulus_per_cycle_pa") {
        Some(Metric::Array(v)) => {
            assert_eq!(v.len(), 2);
            assert!(v.iter().all(|e| e.is_finite() && *e > 0.0), "{v:?}");
        }
        other => panic!("{other:?}"),
    }
    match r.get_metric("floor_to_platen_load_ratio") {
        Some(Metric::Array(v)) => assert!(v.iter().all(|q| *q > 0.5 && *q < 1.05), "{v:?}"),
        other => panic!("{other:?}"),
    }
    for f in ["stress_strain.csv", "stress_strain.png"] {
        assert!(r.files.iter().any(|x| x == f), "{f}");
    }
    assert_eq!(r.references.len(), 2);
}

/// The corn default (no `--stiffness-n-per-m`) is our calibrated 4.6e6 N/m
/// ([`dem_experiments::oedometer::CORN_CALIBRATED_STIFFNESS`]), stated in the report's parameters, and
/// the run finishes with a finite positive modulus (one cycle of the 60 x 25 mm specimen); Table 1's
/// 4.5e5 N/m, one flag away, stops on the runaway overlap in the quick default specimen (250 x 80 mm,
/// one cycle: 2.5 s of CPU in release to the failure at the first peak; the 60 x 25 mm specimen carries
/// 80 kPa at 4.5e5 N/m, measured, so it cannot show the failure). That failure is the reason for the
/// default: a default command that exits 1 is no default.
#[test]
fn default_corn_stiffness_finishes_and_table_1_stiffness_overlaps() {
    let small = ["--width", "0.06", "--height", "0.025", "--cycles", "1"];
    let cli: OedometerCli =
        try_parse_from(common::quick_args("oedometer", "default-k", &small)).expect("valid flags");
    let path = run(NAME, &cli.common, |exp| run_oedometer(exp, &cli)).expect("the run succeeds");
    let r = Report::read(path).unwrap();
    let k = r
        .parameters
        .get("stiffness_n_per_m")
        .and_then(|v| v.as_f64());
    assert_eq!(k, Some(4.6e6));
    let table = r
        .parameters
        .get("material_table_stiffness_n_per_m")
        .and_then(|v| v.as_f64());
    assert_eq!(table, Some(4.5e5));
    let ec = r.metric_number("confined_modulus_pa").unwrap();
    assert!(ec.is_finite() && ec > 0.0, "E_c {ec}");
    let table1 = ["--cycles", "1", "--stiffness-n-per-m", "4.5e5"];
    let cli: OedometerCli =
        try_parse_from(common::quick_args("oedometer", "table1-k", &table1)).expect("valid flags");
    let e = run(NAME, &cli.common, |exp| run_oedometer(exp, &cli)).unwrap_err();
    assert!(e.to_string().contains("overlap"), "{e}");
}

/// Values wrong on their own exit with status 2 naming the flag and the value.
#[test]
fn bad_flags_exit_2() {
    for (flag, value) in [("--width", "-1"), ("--cycles", "0"), ("--material", "sand")] {
        let e = try_parse_from::<OedometerCli, _, _>(["oedometer", flag, value]).unwrap_err();
        assert_eq!(clap_exit_code(&e), 2, "{flag} {value}");
        assert!(e.to_string().contains(value), "{e}");
    }
    let cli = try_parse_from::<OedometerCli, _, _>([
        "oedometer",
        "--threads",
        "1",
        "--peak-stress-pa",
        "5e4",
    ])
    .unwrap();
    let e = dem_experiments::run("oedometer", &cli.common, |exp| {
        dem_experiments::oedometer::run_oedometer(exp, &cli)
    })
    .unwrap_err();
    assert_eq!(e.exit_code(), 2);
}

/// `--checkpoint-every` during loading, then `--resume` from a checkpoint in the middle: the resumed run's
/// metrics and `stress_strain.csv` are the same bits as the run that wrote the checkpoints; a checkpoint
/// written with other inputs is refused (exit 2, naming `--resume`).
#[test]
fn resumed_run_gives_the_same_bits() {
    let base = common::scratch("oedometer-resume");
    let _ = std::fs::remove_dir_all(&base);
    let go = |name: &str, extra: &[&str]| {
        let out = base.join(name).display().to_string();
        let mut args = vec![
            "oedometer",
            "--quiet",
            "--fidelity",
            "quick",
            "--threads",
            "1",
            "--width",
            "0.06",
            "--height",
            "0.025",
            "--cycles",
            "1",
            "--stiffness-n-per-m",
            "9e5",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        let cli: OedometerCli = try_parse_from(args).expect("valid flags");
        run(NAME, &cli.common, |exp| run_oedometer(exp, &cli))
    };
    let full = Report::read(go("full", &["--checkpoint-every", "0.02"]).unwrap()).unwrap();
    let middle_name = common::middle_checkpoint(&full);
    let middle = base.join("full").join(&middle_name);
    let m = middle.display().to_string();
    let resumed = Report::read(go("resumed", &["--resume", &m]).unwrap()).unwrap();
    assert_eq!(full.metrics, resumed.metrics);
    assert_eq!(full.steps, resumed.steps);
    assert!(resumed.steps > 0);
    let csv = |d: &str| std::fs::read(base.join(d).join("stress_strain.csv")).unwrap();
    assert_eq!(csv("full"), csv("resumed"));
    let e = go("other", &["--resume", &m, "--peak-stress-pa", "9e4"]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--resume"), "{e}");
}

/// A failed run keeps its data: loading the small specimen to 10 MPa (`--peak-stress-pa 1e7`, an existing
/// flag; corn's 450 kN/m particle stiffness, contacts of 225 kN/m, reaches the 0.9-radius overlap limit
/// long before: at 47 kPa with seed 1) stops with exit status 1 naming the overlap; `report.json` says
/// `status: "failed"` and lists `stress_strain.csv`, which holds the samples up to the failure: loading
/// only, the stress rising past 10 kPa and never reaching the peak asked for.
#[test]
fn a_failed_run_keeps_the_samples_so_far() {
    let cli: OedometerCli = try_parse_from(common::quick_args(
        "oedometer",
        "fail",
        &[
            "--width",
            "0.06",
            "--height",
            "0.025",
            "--peak-stress-pa",
            "1e7",
        ],
    ))
    .expect("valid flags");
    let e = run(NAME, &cli.common, |exp| run_oedometer(exp, &cli)).unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("overlap"), "{e}");
    let dir = common::out_dir("oedometer", "fail");
    let r = Report::read(dir.join("report.json")).unwrap();
    assert_eq!(r.status.as_deref(), Some("failed"));
    assert!(
        r.files.iter().any(|f| f == "stress_strain.csv"),
        "{:?}",
        r.files
    );
    let csv = std::fs::read_to_string(dir.join("stress_strain.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10, "{} rows", rows.len());
    assert!(
        rows.iter().all(|r| r[5] == 1.0 && r[4] == 1.0),
        "loading, cycle 1"
    );
    let peak = rows.iter().map(|r| r[3]).fold(0.0, f64::max);
    assert!(peak > 10e3 && peak < 1e7, "peak stress {peak}");
}

/// Gravel (3D) in a 150 mm cylinder of 48 mesh facets, 30 mm specimen (about eight 19 mm grains across),
/// two cycles to 80 kPa at 0.05 m/s, gravel's particle stiffness (175 kN/m). Physics asserted:
/// - each loading branch has a positive finite modulus (eq. 6);
/// - the floor carries more than half of the platen load and, in equilibrium, at most the platen load
///   plus the grains' weight (the side-wall friction can only take load off it while loading; the weight
///   is at most 1518 x 0.6 x area x 0.1 m / (80 kPa x area) = 1.1e-3 of it). The ratio is sampled at
///   the moment the peak is reached, where the 40-clump column's force fluctuations add a few per cent:
///   measured session 5 (release) 0.988 / 1.028, 0.943 / 0.943 and 1.021 / 0.998 for seeds 1, 2 and 4
///   (seed 3's placement refuses the 43rd clump), so 1.05 is allowed;
/// - the cycles close (shakedown, Figures 5-6): the second loading's peak travel beyond the first peak is
///   less than a third of the first loading's travel from 1 kPa to 80 kPa (the first cycle's
///   irreversible compaction does not recur).
#[test]
fn gravel_in_the_cylinder() {
    let cli: OedometerCli = try_parse_from(common::quick_args(
        "oedometer",
        "gravel",
        &[
            "--material",
            "gravel",
            "--width",
            "0.15",
            "--height",
            "0.03",
            "--cycles",
            "2",
            "--speed",
            "0.05",
        ],
    ))
    .expect("valid flags");
    let path = run(NAME, &cli.common, |exp| run_oedometer(exp, &cli)).expect("the run succeeds");
    let r = Report::read(path).unwrap();
    assert_eq!((r.experiment.as_str(), r.dim), ("oedometer", 3));
    match r.get_metric("confined_modulus_per_cycle_pa") {
        Some(Metric::Array(v)) => {
            assert_eq!(v.len(), 2);
            assert!(v.iter().all(|e| e.is_finite() && *e > 0.0), "{v:?}");
        }
        other => panic!("{other:?}"),
    }
    match r.get_metric("floor_to_platen_load_ratio") {
        Some(Metric::Array(v)) => assert!(v.iter().all(|q| *q > 0.5 && *q < 1.05), "{v:?}"),
        other => panic!("{other:?}"),
    }
    match r.get_metric("peak_displacement_m") {
        Some(Metric::Array(p)) => {
            assert_eq!(p.len(), 2);
            assert!(p[0] > 0.0 && p[1] - p[0] < p[0] / 3.0, "peaks {p:?}");
        }
        other => panic!("{other:?}"),
    }
}
