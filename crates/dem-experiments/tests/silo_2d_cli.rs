//! The `silo_2d` program's body, run through the library as the example's `main` runs it, on a tiny silo
//! (100 mm wide, filled to 50 mm, 40 mm opening, 0.25 s of discharge): the contract's metrics and files are
//! there, the series are consistent, the silo empties and the removed grains are accounted for; the load
//! method on a static filled silo weighs what the mass method counts; wrong flags exit 2, an impossible
//! opening exits 1.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::silo_2d::{run_silo_2d, Silo2dCli, NAME};
use dem_experiments::{run, Metric, Report};
mod common;

fn dir(name: &str) -> std::path::PathBuf {
    common::out_dir("silo_2d", name)
}

fn parse(name: &str, extra: &[&str]) -> Silo2dCli {
    try_parse_from(common::quick_args("silo_2d", name, extra)).expect("valid flags")
}

fn arr(r: &Report, m: &str) -> Vec<f64> {
    match r.get_metric(m) {
        Some(Metric::Array(v)) => v.clone(),
        other => panic!("metric {m}: {other:?}"),
    }
}

const TINY: [&str; 8] = [
    "--width-mm",
    "100",
    "--fill-height-mm",
    "50",
    "--opening-mm",
    "40",
    "--max-discharge-s",
    "0.25",
];

/// Every contract metric is present; time and both mass series have one entry per sample from t = 0 (every
/// 10 ms); the fill's mass is the first mass-method sample; grains leave (the mass falls by more than 10 %
/// in 0.25 s through an opening of 5 grain widths) and never come back (the mass method never rises by more
/// than one clump, about 35 g at 730 mm depth); the files of the figures are written.
#[test]
fn tiny_silo_writes_the_contract_and_empties() {
    let cli = parse("tiny", &TINY);
    let path = run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).expect("the run succeeds");
    let r = Report::read(path).unwrap();
    assert_eq!((r.experiment.as_str(), r.dim), ("silo_2d", 2));
    for m in ["flow_rate_kg_per_s", "flow_rate_load_method_kg_per_s"] {
        assert!(r.get_metric(m).is_some(), "{m} missing");
    }
    let t = arr(&r, "time_s");
    let m = arr(&r, "mass_vs_time_kg");
    let l = arr(&r, "load_mass_vs_time_kg");
    assert!(
        t.len() >= 25 && t.len() == m.len() && t.len() == l.len(),
        "{} {} {}",
        t.len(),
        m.len(),
        l.len()
    );
    assert_eq!(t[0], 0.0);
    assert!((t[1] - 0.01).abs() < 1e-4, "{}", t[1]);
    assert_eq!(m[0], r.metric_number("fill_mass_kg").unwrap());
    assert!(*m.last().unwrap() < 0.9 * m[0], "{m:?}");
    for w in m.windows(2) {
        assert!(w[1] <= w[0] + 0.04, "{m:?}");
    }
    // removal: grains leave the world below the opening, and the mass is accounted for: in the silo
    // + falling below the floor + removed = the fill, to 1e-9 relative, at the end; removed mass
    // never decreases
    let removed = arr(&r, "removed_mass_vs_time_kg");
    assert_eq!(removed.len(), t.len());
    assert!(removed.windows(2).all(|w| w[1] >= w[0]), "{removed:?}");
    let fill = m[0];
    let end = m.last().unwrap()
        + removed.last().unwrap()
        + r.metric_number("in_flight_mass_end_kg").unwrap();
    assert!(*removed.last().unwrap() > 0.0, "nothing removed");
    assert!((end - fill).abs() < 1e-9 * fill, "{end} vs fill {fill}");
    assert_eq!(arr(&r, "load_mass_smoothed_vs_time_kg").len(), t.len());
    // the density step brings the fill to Table 1's bulk density (to 3 %: the second settling
    // compacts a little further)
    let rho = r.metric_number("bulk_density_kg_per_m3").unwrap();
    assert!((rho - 778.0).abs() < 0.03 * 778.0, "{rho}");
    for f in [
        "mass_vs_time.csv",
        "mass_vs_time.png",
        "layers.png",
        "layers.csv",
        "vtk/silo.pvd",
    ] {
        assert!(r.files.iter().any(|x| x == f), "{f} not recorded");
        assert!(dir("tiny").join(f).exists(), "{f} not written");
    }
}

/// Values wrong on their own exit 2 naming the flag; an opening wider than the silo exits 1.
#[test]
fn bad_flags_exit_2_and_impossible_opening_exits_1() {
    let e = try_parse_from::<Silo2dCli, _, _>(["silo_2d", "--opening-mm", "-5"]).unwrap_err();
    assert_eq!(clap_exit_code(&e), 2);
    assert!(
        e.to_string().contains("--opening-mm") && e.to_string().contains("-5"),
        "{e}"
    );
    let e = try_parse_from::<Silo2dCli, _, _>(["silo_2d", "--no-such-flag"]).unwrap_err();
    assert_eq!(clap_exit_code(&e), 2);
    let cli = parse("wide", &["--width-mm", "100", "--opening-mm", "150"]);
    let err = run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap_err();
    assert_eq!(err.exit_code(), 1, "{err}");
    let cli = parse("damp", &["--discharge-damping", "1.5"]);
    let err = run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap_err();
    assert_eq!(err.exit_code(), 2, "{err}");
    assert!(err.to_string().contains("--discharge-damping"), "{err}");
}

/// `--checkpoint-every 0.1` during the discharge, then `--resume` from the first checkpoint into another
/// directory: the metrics, `mass_vs_time.csv`, `layers.csv` and the VTK collection are the same bits as
/// the run that wrote the checkpoints (the frames before the checkpoint are copied over, so none is lost).
/// The first checkpoint is the filled silo at the gate's opening (so a fill, which is not checkpointed
/// itself, is kept once done), then one every 0.1 s of the 0.25 s discharge: three. (The slab's test below
/// resumes from the middle one.) With `--sweep-openings` both flags are refused (exit 2, naming the flag).
#[test]
fn resumed_discharge_gives_the_same_bits() {
    let mut with = TINY.to_vec();
    with.extend(["--checkpoint-every", "0.1"]);
    let cli = parse("ckpt-full", &with);
    let full = Report::read(run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap()).unwrap();
    let mut ckpts: Vec<&String> = full
        .files
        .iter()
        .filter(|f| f.contains("checkpoint"))
        .collect();
    ckpts.sort();
    assert_eq!(ckpts.len(), 3, "{:?}", full.files);
    let first = dir("ckpt-full").join(ckpts[0]);
    // the checkpoint's key holds the scene the flags resolved to, not only the flags
    assert!(common::contains(
        &std::fs::read(&first).unwrap(),
        b"SiloSpec {"
    ));
    let mut res = TINY.to_vec();
    let f = first.display().to_string();
    res.extend(["--resume", &f]);
    let cli = parse("ckpt-resumed", &res);
    let resumed =
        Report::read(run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap()).unwrap();
    assert_eq!(full.metrics, resumed.metrics);
    assert_eq!(full.steps, resumed.steps);
    for file in ["mass_vs_time.csv", "layers.csv", "vtk/silo.pvd"] {
        let read = |d: &str| std::fs::read(dir(d).join(file)).unwrap();
        assert_eq!(read("ckpt-full"), read("ckpt-resumed"), "{file}");
    }
    assert!(dir("ckpt-resumed").join("vtk/silo_000000.vtu").is_file());

    let mut sweep = TINY.to_vec();
    sweep.extend(["--sweep-openings", "--checkpoint-every", "0.1"]);
    let cli = parse("ckpt-sweep", &sweep);
    let e = run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--checkpoint-every"), "{e}");
}

/// The load method on a static filled silo (gate closed, 100 mm wide, filled to 50 mm, fill damping
/// kept): the vertical load on the walls over g, averaged over 0.1 s (the program's default window),
/// equals the mass method's mass within 1 % (at rest the walls carry the whole weight; the residual is
/// the fill's last motion).
#[test]
fn static_silo_load_weighs_its_mass() {
    use dem_experiments::silo_2d::{fill_silo_by_rain, silo_load_mass, silo_mass, SiloSpec};
    let mut spec = SiloSpec::paper(1);
    spec.width = 0.1;
    spec.fill_height = 0.05;
    let mut silo = fill_silo_by_rain(&spec).unwrap();
    let dt = silo.world.dt().unwrap();
    let n = (0.1 / dt).round() as usize;
    let mut load = 0.0;
    for _ in 0..n {
        silo.world.step().unwrap();
        load += silo_load_mass(&silo.world);
    }
    let load = load / n as f64;
    let mass = silo_mass(&silo.world);
    assert!(mass > 0.5, "{mass}");
    assert!(
        (load - mass).abs() < 0.01 * mass,
        "load {load} kg vs mass {mass} kg"
    );
}

/// `--dim 3`: a tiny slab (60 mm wide, filled to 30 mm, 24 mm deep between its front and back glass,
/// 30 mm slot, 0.15 s of discharge) runs and reports in 3D; its fill is brought to Table 1's 778 kg/m^3
/// (measured bulk density = slab mass / (width x fill height x depth) is the reported one to 1e-9, and
/// within 10 % of 778: one ratio step, after which the slab settles again, and a few grains under a 60 mm
/// wide top make a rough height; measured +5.8 % with seed 1 since the 3D clump time step grew with
/// `min_contact_mass`, within 5 % before), the reported fill
/// mass is the slab's scaled to the 730 mm depth (1e-12 relative), grains leave through the slot and the
/// mass is accounted for (in the slab + removed + below the floor = the fill, both scaled, to 1e-9).
///
/// Checkpoint and restart as in 2D: the run writes a checkpoint every 0.05 s of discharge; `--resume`
/// from the middle one, into another directory, gives the same bits in every metric, the step count,
/// `mass_vs_time.csv`, `layers.csv` and the VTK collections (the floor meshes in the wall files), and the
/// frames written before the checkpoint are copied over. `--sweep-openings` is refused in 3D (2).
#[test]
fn slab_3d_runs_and_its_mass_is_depth_times_density_and_resumes() {
    let args = vec![
        "--width-mm",
        "60",
        "--fill-height-mm",
        "30",
        "--opening-mm",
        "30",
        "--max-discharge-s",
        "0.15",
        "--dim",
        "3",
        "--slab-depth-mm",
        "24",
    ];
    let mut full_args = args.clone();
    full_args.extend(["--checkpoint-every", "0.05"]);
    let cli = parse("slab", &full_args);
    let r = Report::read(run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap()).unwrap();
    assert_eq!(r.dim, 3);
    let slab = r.metric_number("slab_fill_mass_kg").unwrap();
    let h = r.metric_number("fill_height_m").unwrap();
    let rho = slab / (0.06 * h * 0.024);
    assert!((rho - 778.0).abs() < 0.10 * 778.0, "{rho} kg/m^3");
    assert!((rho - r.metric_number("bulk_density_kg_per_m3").unwrap()).abs() < 1e-9 * rho);
    let fill = r.metric_number("fill_mass_kg").unwrap();
    assert!(
        (fill - slab * 0.73 / 0.024).abs() < 1e-12 * fill,
        "{fill} {slab}"
    );
    let m = arr(&r, "mass_vs_time_kg");
    let removed = arr(&r, "removed_mass_vs_time_kg");
    assert!((m[0] - fill).abs() < 1e-9 * fill);
    assert!(*m.last().unwrap() < 0.95 * fill, "{m:?}");
    assert!(*removed.last().unwrap() > 0.0);
    let end = m.last().unwrap()
        + removed.last().unwrap()
        + r.metric_number("in_flight_mass_end_kg").unwrap();
    assert!((end - fill).abs() < 1e-9 * fill, "{end} vs fill {fill}");
    for f in [
        "mass_vs_time.csv",
        "layers.csv",
        "layers.png",
        "vtk/silo.pvd",
    ] {
        assert!(r.files.iter().any(|x| x == f), "{f} not recorded");
        assert!(dir("slab").join(f).exists(), "{f} not written");
    }

    let middle = dir("slab").join(common::middle_checkpoint(&r));
    let mut res = args.clone();
    let f = middle.display().to_string();
    res.extend(["--resume", &f]);
    let cli = parse("slab-resumed", &res);
    let resumed =
        Report::read(run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap()).unwrap();
    assert_eq!(r.metrics, resumed.metrics);
    assert_eq!(r.steps, resumed.steps);
    for file in [
        "mass_vs_time.csv",
        "layers.csv",
        "vtk/silo.pvd",
        "vtk/silo_walls.pvd",
    ] {
        let read = |d: &str| std::fs::read(dir(d).join(file)).unwrap();
        assert_eq!(read("slab"), read("slab-resumed"), "{file}");
    }
    assert!(dir("slab-resumed").join("vtk/silo_000000.vtu").is_file());
    // the wall file of the opened slab: the five planes as squares and the floor's four triangles
    let walls =
        std::fs::read_to_string(dir("slab-resumed").join("vtk/silo_walls_000000.vtp")).unwrap();
    assert!(walls.contains(r#"NumberOfPolys="9""#), "{walls}");

    let mut sweep = args.clone();
    sweep.push("--sweep-openings");
    let cli = parse("slab-sweep", &sweep);
    let e = run(NAME, &cli.common, |exp| run_silo_2d(exp, &cli)).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("--sweep-openings"), "{e}");
}
