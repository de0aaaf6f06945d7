//! The `oedometer` program's body run through the library as the example's `main` runs it, on a small
//! specimen (60 mm wide, 25 mm high: about 25 corn grains), so that it takes seconds in the dev profile.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::oedometer::{run_oedometer, OedometerCli, NAME};
use dem_experiments::{run, Metric, Report};

/// Two cycles to 80 kPa (default threads: `bad_flags_exit_2` runs in the same binary with them, and
/// rayon's global pool can be set up once only): the contract's metrics, files and references are there; each cycle has a positive
/// finite modulus; the floor carries at most the platen load plus the grains' weight (side-wall friction can
/// only take load off it: ratio <= 1 + weight / (80 kPa x area), about 1.003 here; 1.01 allowed for the
/// averaging) and more than half of it.
#[test]
fn small_specimen_run_writes_the_contract() {
    let out = std::env::temp_dir().join(format!("oedometer-cli-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let out = out.display().to_string();
    let cli: OedometerCli = try_parse_from([
        "oedometer",
        "--quiet",
        "--fidelity",
        "quick",
        "--width",
        "0.06",
        "--height",
        "0.025",
        "--cycles",
        "2",
        "--out",
        &out,
    ])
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
        Some(Metric::Array(v)) => assert!(v.iter().all(|q| *q > 0.5 && *q < 1.01), "{v:?}"),
        other => panic!("{other:?}"),
    }
    for f in ["stress_strain.csv", "stress_strain.png"] {
        assert!(r.files.iter().any(|x| x == f), "{f}");
    }
    assert_eq!(r.references.len(), 2);
}

/// Values wrong on their own exit with status 2 naming the flag and the value.
#[test]
fn bad_flags_exit_2() {
    for (flag, value) in [("--width", "-1"), ("--cycles", "0"), ("--material", "sand")] {
        let e = try_parse_from::<OedometerCli, _, _>(["oedometer", flag, value]).unwrap_err();
        assert_eq!(clap_exit_code(&e), 2, "{flag} {value}");
        assert!(e.to_string().contains(value), "{e}");
    }
    let cli =
        try_parse_from::<OedometerCli, _, _>(["oedometer", "--peak-stress-pa", "5e4"]).unwrap();
    let e = dem_experiments::run("oedometer", &cli.common, |exp| {
        dem_experiments::oedometer::run_oedometer(exp, &cli)
    })
    .unwrap_err();
    assert_eq!(e.exit_code(), 2);
}
