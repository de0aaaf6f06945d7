//! The `bulk_density` and `angle_of_repose` programs through the library, as their examples run them: a tiny
//! bulk-density calibration writes the contract's report and converges; bad flags exit with status 2.

use dem_experiments::angle_of_repose::{AngleOfReposeCli, NAME as REPOSE};
use dem_experiments::bulk_density::{run_bulk_density_program, BulkDensityCli, NAME};
use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::{run, Report};
mod common;

/// A 50 x 50 mm corn container (about 40 grains): the report has the contract's metrics; the iteration
/// converges to within the 0.1 % tolerance of 778 kg/m^3 (Table 1) in at most the 8 measurements allowed;
/// the solid fraction of a settled 2D clump packing lies between 0.6 and 0.92 (below the hexagonal disc
/// packing's 0.907 plus the clumps' overlap of members, above a loose random packing).
#[test]
fn tiny_bulk_density_run_converges_and_writes_the_report() {
    let cli: BulkDensityCli = try_parse_from(common::quick_args(
        "bulk_density",
        "tiny",
        &["--container", "0.05,0.05"],
    ))
    .unwrap();
    let path = run(NAME, &cli.common, |exp| run_bulk_density_program(exp, &cli)).unwrap();
    let r = Report::read(path).unwrap();
    assert_eq!((r.experiment.as_str(), r.dim), ("bulk_density", 2));
    let b = r.metric_number("bulk_density_kg_per_m3").unwrap();
    assert!(((b - 778.0) / 778.0).abs() <= 1e-3, "bulk {b}");
    let rho = r.metric_number("particle_density_kg_per_m3").unwrap();
    let phi = b / rho;
    assert!(phi > 0.6 && phi < 0.92, "solid fraction {phi}");
    let it = r.metric_number("iterations").unwrap();
    assert!((1.0..=8.0).contains(&it));
    assert!(r
        .references
        .iter()
        .any(|x| x.metric == "bulk_density_kg_per_m3" && x.value == 778.0));
    for f in ["iterations.csv", "iterations.png", "container.png"] {
        assert!(r.files.iter().any(|x| x == f), "{f} missing");
    }
}

/// Values wrong on their own exit with status 2 naming the flag and the value.
#[test]
fn bad_flags_exit_2() {
    for args in [
        vec!["bulk_density", "--material", "sand"],
        vec!["bulk_density", "--tolerance", "-1"],
    ] {
        let e = try_parse_from::<BulkDensityCli, _, _>(args.clone()).unwrap_err();
        assert_eq!(clap_exit_code(&e), 2, "{args:?}");
        assert!(e.to_string().contains(args[2]), "{e}");
    }
    let cli: BulkDensityCli = try_parse_from(["bulk_density", "--container", "0.1,-0.1"]).unwrap();
    let e = cli.params(dem_experiments::Fidelity::Quick, 1).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--container") && e.to_string().contains("0.1,-0.1"));
    for args in [
        vec![REPOSE, "--method", "pour"],
        vec![REPOSE, "--drop-height", "-0.1"],
        vec![REPOSE, "--grains", "x"],
    ] {
        let e = try_parse_from::<AngleOfReposeCli, _, _>(args.clone()).unwrap_err();
        assert_eq!(clap_exit_code(&e), 2, "{args:?}");
        assert!(e.to_string().contains(args[2]), "{e}");
    }
}

/// The method follows the material when it is not given, as the paper poured each (section 3.5: corn
/// dropped; section 6.1: gravel through a funnel), and the material follows the method; an explicit
/// pair is kept as given.
#[test]
fn method_and_material_default_to_the_papers_pairs() {
    use dem_experiments::angle_of_repose::Method;
    use dem_experiments::lab::LabMaterial;
    let pick = |args: &[&str]| {
        let mut v = vec![REPOSE];
        v.extend_from_slice(args);
        let cli: AngleOfReposeCli = try_parse_from(v).unwrap();
        let p = cli.params(dem_experiments::Fidelity::Quick, 1);
        (p.material, p.method)
    };
    assert_eq!(pick(&[]), (LabMaterial::Corn, Method::Drop));
    assert_eq!(
        pick(&["--material", "gravel"]),
        (LabMaterial::Gravel, Method::Funnel)
    );
    assert_eq!(
        pick(&["--method", "funnel"]),
        (LabMaterial::Gravel, Method::Funnel)
    );
    assert_eq!(
        pick(&["--material", "corn"]),
        (LabMaterial::Corn, Method::Drop)
    );
    assert_eq!(
        pick(&["--material", "gravel", "--method", "drop"]),
        (LabMaterial::Gravel, Method::Drop)
    );
}

fn bulk(name: &str, extra: &[&str]) -> Report {
    let mut args = vec!["--container", "0.05,0.05"];
    args.extend_from_slice(extra);
    let cli: BulkDensityCli =
        try_parse_from(common::quick_args("bulk_density", name, &args)).unwrap();
    Report::read(run(NAME, &cli.common, |exp| run_bulk_density_program(exp, &cli)).unwrap())
        .unwrap()
}

/// The tiny calibration with `--checkpoint-every 0.2` (s of settling, summed over the density iterations;
/// two iterations of 0.54 and 0.30 s with seed 1, so checkpoints fall in both), then `--resume` from each of
/// its checkpoints: the metrics (density history included) and `iterations.csv` are the same bits as the run
/// that wrote them. The checkpoint names count the steps summed over the iterations: they sort in time order.
#[test]
fn bulk_density_resumes_to_the_same_bits() {
    let full = bulk("ckpt-full", &["--checkpoint-every", "0.2"]);
    assert!(full.metric_number("iterations").unwrap() >= 2.0);
    let mut ckpts: Vec<&String> = full
        .files
        .iter()
        .filter(|f| f.contains("checkpoint"))
        .collect();
    ckpts.sort();
    assert!(ckpts.len() >= 3, "{ckpts:?}");
    let csv =
        |d: &str| std::fs::read(common::out_dir("bulk_density", d).join("iterations.csv")).unwrap();
    for (k, c) in ckpts.iter().enumerate() {
        let from = common::out_dir("bulk_density", "ckpt-full").join(c);
        let name = format!("ckpt-resumed-{k}");
        let resumed = bulk(&name, &["--resume", from.to_str().unwrap()]);
        assert_eq!(full.metrics, resumed.metrics, "from {c}");
        assert_eq!(
            (full.steps, full.simulated_s),
            (resumed.steps, resumed.simulated_s)
        );
        assert_eq!(csv("ckpt-full"), csv(&name), "from {c}");
    }
}

fn repose(name: &str, extra: &[&str]) -> Report {
    let cli: AngleOfReposeCli =
        try_parse_from(common::quick_args("angle_of_repose", name, extra)).unwrap();
    let path = run(REPOSE, &cli.common, |exp| {
        dem_experiments::angle_of_repose::run_angle_of_repose_program(exp, &cli)
    })
    .unwrap();
    Report::read(path).unwrap()
}

/// A tiny heap of `method` with `--checkpoint-every EVERY`, then `--resume` from its checkpoints number
/// `picks` (0 the first; `usize::MAX` the last): the metrics and `profile.csv` are the same bits as the run
/// that wrote them.
fn repose_resumes(method: &str, extra: &[&str], every: &str, picks: &[usize]) {
    let mut base = vec!["--method", method];
    base.extend_from_slice(extra);
    let tag = |t: &str| format!("{method}-{t}");
    let with = |t: &str, more: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(more);
        repose(&tag(t), &a)
    };
    let full = with("full", &["--checkpoint-every", every]);
    let mut ckpts: Vec<&String> = full
        .files
        .iter()
        .filter(|f| f.contains("checkpoint"))
        .collect();
    ckpts.sort();
    assert!(ckpts.len() >= 2, "{ckpts:?}");
    let csv = |t: &str| {
        std::fs::read(common::out_dir("angle_of_repose", &tag(t)).join("profile.csv")).unwrap()
    };
    for (k, c) in picks
        .iter()
        .map(|&i| ckpts[i.min(ckpts.len() - 1)])
        .enumerate()
    {
        let from = common::out_dir("angle_of_repose", &tag("full")).join(c);
        let t = format!("resumed-{k}");
        let resumed = with(&t, &["--resume", from.to_str().unwrap()]);
        assert_eq!(full.metrics, resumed.metrics, "from {c}");
        assert_eq!(
            (full.steps, full.simulated_s),
            (resumed.steps, resumed.simulated_s)
        );
        assert_eq!(csv("full"), csv(&t), "from {c}");
    }
}

/// Drop method, corn (2D), 40 grains in two batches (seed 1: 0.25 s each), checkpoints every 0.15 s: the
/// first is taken while the first batch falls (the resumed run rains the second batch into the restored
/// world), the last in the final settling.
#[test]
fn repose_drop_resumes_to_the_same_bits() {
    repose_resumes("drop", &["--grains", "40"], "0.15", &[0, usize::MAX]);
}

/// Funnel method, gravel (3D), 20 grains in one batch through the mesh funnel (a 120 mm outlet): the last
/// checkpoint, in the final settling (seed 1: from 0.55 s on; the pour's resume is the drop test's, and a
/// resume from the pour here would rerun most of the 5 s debug run).
#[test]
fn repose_funnel_resumes_to_the_same_bits() {
    repose_resumes(
        "funnel",
        &["--grains", "20", "--outlet", "0.12"],
        "0.15",
        &[usize::MAX],
    );
}

/// Quick gravel fills are sized for the solid fraction they settle at (0.42, not the 0.58 of standard
/// and paper) in a 120 mm cube: the parsed defaults at quick and at standard, and the sample generated
/// (stopped after the first 200-step check, before anything settles) holds 1.3 x 0.42 x
/// 1518 kg/m^3 x the volume, to within the last grain drawn (the generator stops at the first grain that
/// reaches the target: at most one 82 mm grain, 0.1 kg, over).
#[test]
fn quick_gravel_fill_is_sized_for_what_it_settles_at() {
    use dem_experiments::bulk_density::{run_bulk_density, QUICK_GRAVEL_FILL_FRACTION};
    use dem_experiments::lab::SettleCriteria;
    use dem_experiments::Fidelity;
    let cli: BulkDensityCli = try_parse_from([NAME, "--material", "gravel"]).unwrap();
    let quick = cli.params(Fidelity::Quick, 1).unwrap();
    assert_eq!(quick.container, vec![0.12; 3]);
    assert_eq!(quick.fill_fraction, Some(0.42));
    let standard = cli.params(Fidelity::Standard, 1).unwrap();
    assert_eq!(standard.container, vec![0.25; 3]);
    assert_eq!(standard.fill_fraction, None);
    let corn: BulkDensityCli = try_parse_from([NAME]).unwrap();
    assert_eq!(corn.params(Fidelity::Quick, 1).unwrap().fill_fraction, None);

    let mut p = quick;
    p.settle = SettleCriteria {
        min_time: 0.0,
        max_time: 0.0,
        ..SettleCriteria::default()
    };
    let (_, lab) = run_bulk_density::<dem_core::D3, _>(&p, |_, _| Ok(())).unwrap();
    let want = 1.3 * QUICK_GRAVEL_FILL_FRACTION * 1518.0 * 0.12f64.powi(3);
    let got = lab.clump_mass();
    assert!(got >= want && got < want + 0.1, "{got} kg for {want} kg");
}

/// The quick gravel heap of `angle_of_repose` is 100 grains (150 until session 7); corn keeps 200;
/// standard pours 1000 of either. The quick calibration pours 60 (a fast look, session 8).
#[test]
fn quick_gravel_heap_sizes() {
    use dem_experiments::Fidelity;
    let grains = |args: &[&str], f: Fidelity| {
        let mut v = vec![REPOSE];
        v.extend_from_slice(args);
        let cli: AngleOfReposeCli = try_parse_from(v).unwrap();
        cli.params(f, 1).grains
    };
    assert_eq!(grains(&["--material", "gravel"], Fidelity::Quick), 100);
    assert_eq!(grains(&[], Fidelity::Quick), 200);
    assert_eq!(grains(&["--material", "gravel"], Fidelity::Standard), 1000);
    let gravel = dem_experiments::calibrate_gravel::GravelSizes::for_fidelity(Fidelity::Quick);
    assert_eq!(gravel.repose_grains, 60);
}

/// The funnel stays topped up (session 8): the second 20-grain batch of a gravel pour through the
/// 95 mm funnel is released as soon as the first has fallen below the generation region (the
/// funnel's upper half), while grains of the first are still in the funnel, and before the 1 s
/// wait of the old protocol, which released it only once every grain had left the funnel (seed 1:
/// released at 0.50 s, 4 of the first 20 grains still in the funnel). The pour is stopped by the
/// hook right after the second release (0.5 s simulated of 20 grains).
#[test]
fn funnel_releases_the_next_batch_while_the_funnel_still_holds_grains() {
    use dem_experiments::angle_of_repose::{
        run_angle_of_repose_resumable, Method, ReposeParams, ReposePhase,
    };
    use dem_experiments::lab::LabMaterial;
    let p = ReposeParams {
        material: LabMaterial::Gravel,
        method: Method::Funnel,
        grains: 40,
        drop_height: 0.15,
        outlet: 5.0 * <dem_core::D3 as dem_experiments::lab::LabDim>::grain_size(),
        seed: 1,
    };
    let mut seen = None;
    let r = run_angle_of_repose_resumable::<dem_core::D3, _>(
        &LabMaterial::Gravel.bulk(),
        &p,
        None,
        |w, st| {
            if st.batches == 2 {
                let ReposePhase::Pouring { t0 } = st.phase else {
                    panic!("pouring")
                };
                let in_funnel = w.clumps().bodies()[..20]
                    .iter()
                    .filter(|b| b.position.z > p.drop_height)
                    .count();
                seen = Some((t0, in_funnel));
                return Err(dem_experiments::ExperimentError::run_failed("stop"));
            }
            Ok(())
        },
    );
    let Err(e) = r else {
        panic!("the hook stops the pour")
    };
    assert!(e.to_string().contains("stop"), "{e}");
    let (t0, in_funnel) = seen.expect("a second batch");
    assert!(t0 < 1.0, "second batch at {t0} s");
    assert!(
        in_funnel > 0,
        "{in_funnel} of the first batch in the funnel at {t0} s"
    );
}
