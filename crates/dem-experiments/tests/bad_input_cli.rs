//! Bad command-line values of the `impact` program: each exits with status 2 and a message naming
//! the flag and the value (CONTRACT.md), exactly as listed in `docs/bad-input.md`. Values clap
//! rejects (unparsable, or refused by a value parser) give clap's first line; values checked by
//! the program's own validators give an `ExperimentError::BadFlag`.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::impact::ImpactCli;

mod common;
use common::scratch as tmp;

/// (flag, value, exit status, first line of the message)
fn outcome(flag: &str, value: &str) -> (i32, String) {
    match try_parse_from::<ImpactCli, _, _>(["impact", flag, value]) {
        Err(e) => (
            clap_exit_code(&e),
            e.to_string().lines().next().unwrap_or("").to_string(),
        ),
        Ok(cli) => match cli.config() {
            Err(e) => (e.exit_code(), e.to_string()),
            Ok(_) => (0, "accepted".into()),
        },
    }
}

#[test]
fn bad_flag_values_exit_2_naming_flag_and_value() {
    let cases = [
        (
            "--radius",
            "-1",
            "error: invalid value '-1' for '--radius <M>': must be > 0",
        ),
        (
            "--radius",
            "0",
            "error: invalid value '0' for '--radius <M>': must be > 0",
        ),
        (
            "--radius",
            "abc",
            "error: invalid value 'abc' for '--radius <M>': not a number",
        ),
        (
            "--radius",
            "nan",
            "error: invalid value 'nan' for '--radius <M>': must be finite",
        ),
        (
            "--density",
            "-2500",
            "error: invalid value '-2500' for '--density <KG_PER_M3>': must be > 0",
        ),
        (
            "--kn",
            "0",
            "error: invalid value '0' for '--kn <N_PER_M>': must be > 0",
        ),
        (
            "--youngs",
            "-1e7",
            "error: invalid value '-1e7' for '--youngs <PA>': must be > 0",
        ),
        (
            "--friction",
            "-0.1",
            "error: invalid value '-0.1' for '--friction <MU>': must be >= 0",
        ),
        (
            "--restitution",
            "0",
            "invalid value '0' for '--restitution': must be in (0, 1]",
        ),
        (
            "--restitution",
            "1.5",
            "invalid value '1.5' for '--restitution': must be in (0, 1]",
        ),
        (
            "--restitution",
            "inf",
            "error: invalid value 'inf' for '--restitution <E>': must be finite",
        ),
        (
            "--poisson",
            "0.5",
            "invalid value '0.5' for '--poisson': must be in (-1, 0.5)",
        ),
        (
            "--poisson",
            "-1",
            "invalid value '-1' for '--poisson': must be in (-1, 0.5)",
        ),
        (
            "--dt",
            "-1e-6",
            "error: invalid value '-1e-6' for '--dt <S>': must be > 0",
        ),
        (
            "--normal-speed",
            "0",
            "error: invalid value '0' for '--normal-speed <M_PER_S>': must be > 0",
        ),
        (
            "--spin",
            "1,2",
            "invalid value '1,2' for '--spin': expected 3 comma-separated numbers, got 2",
        ),
        (
            "--spin",
            "1,nan,3",
            "invalid value '1,nan,3' for '--spin': component 'nan' must be finite",
        ),
        (
            "--fidelity",
            "fast",
            "error: invalid value 'fast' for '--fidelity <FIDELITY>'",
        ),
        (
            "--threads",
            "0",
            "error: invalid value '0' for '--threads <N>': must be at least 1",
        ),
        ("--dim", "4", "error: invalid value '4' for '--dim <2|3>'"),
        ("--bogus", "1", "error: unexpected argument '--bogus' found"),
    ];
    let mut wrong = Vec::new();
    for (flag, value, want) in cases {
        let (code, msg) = outcome(flag, value);
        if code != 2 || msg != want {
            wrong.push(format!(
                "{flag} {value}: exit {code}\n   got  {msg}\n   want {want}"
            ));
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

/// Bad values of the laboratory programs' own flags and of the checkpoint flags: exit status 2, the first
/// line of the message exactly as in `docs/bad-input.md`.
#[test]
fn lab_program_flags_exit_2_with_the_documented_message() {
    use dem_experiments::direct_shear::DirectShearCli;
    use dem_experiments::oedometer::OedometerCli;
    use dem_experiments::silo_2d::Silo2dCli;
    fn first<P: clap::Parser>(args: &[&str]) -> (i32, String) {
        match try_parse_from::<P, _, _>(args.iter().copied()) {
            Err(e) => (
                clap_exit_code(&e),
                e.to_string().lines().next().unwrap_or("").to_string(),
            ),
            Ok(_) => (0, "accepted".into()),
        }
    }
    let cases: Vec<((i32, String), &str)> = vec![
        (
            first::<OedometerCli>(&["oedometer", "--width", "-1"]),
            "error: invalid value '-1' for '--width <M>': must be > 0",
        ),
        (
            first::<OedometerCli>(&["oedometer", "--cycles", "0"]),
            "error: invalid value '0' for '--cycles <N>': must be at least 1",
        ),
        (
            first::<DirectShearCli>(&["direct_shear", "--normal-stress-pa", "-5"]),
            "error: invalid value '-5' for '--normal-stress-pa <PA>': must be > 0",
        ),
        (
            first::<DirectShearCli>(&["direct_shear", "--against", "wood"]),
            "error: invalid value 'wood' for '--against <AGAINST>'",
        ),
        (
            first::<Silo2dCli>(&["silo_2d", "--opening-mm", "-5"]),
            "error: invalid value '-5' for '--opening-mm <MM>': must be > 0",
        ),
        (
            first::<Silo2dCli>(&["silo_2d", "--checkpoint-every", "0"]),
            "error: invalid value '0' for '--checkpoint-every <S>': must be > 0",
        ),
        (
            first::<Silo2dCli>(&["silo_2d", "--resume", "/no/such.ckpt"]),
            "error: invalid value '/no/such.ckpt' for '--resume <FILE>': no such file",
        ),
    ];
    let mut wrong = Vec::new();
    for ((code, got), want) in &cases {
        if *code != 2 || got != want {
            wrong.push(format!("exit {code}: {got:?}, want {want:?}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// `clump_gallery` has no time loop: the checkpoint flags are refused with exit status 2 naming the flag.
#[test]
fn clump_gallery_refuses_checkpoint_flags() {
    use dem_experiments::clump_gallery::{run_clump_gallery, ClumpGalleryCli};
    let out = tmp("clump-gallery-ckpt");
    let o = out.display().to_string();
    let cli: ClumpGalleryCli = try_parse_from([
        "clump_gallery",
        "--quiet",
        "--threads",
        "1",
        "--checkpoint-every",
        "1",
        "--out",
        &o,
    ])
    .unwrap();
    let e = dem_experiments::run("clump_gallery", &cli.common, |exp| {
        run_clump_gallery(exp, &cli)
    })
    .unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert_eq!(
        e.to_string(),
        "invalid value '1' for '--checkpoint-every': clump_gallery generates samples and draws them: no time loop to checkpoint"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// `error_vs_runtime` times whole runs of another program: its own checkpoint flags are refused with exit
/// status 2 naming the flag and why (a checkpoint of the timed program goes through `--args`).
#[test]
fn error_vs_runtime_refuses_checkpoint_flags() {
    use dem_experiments::error_vs_runtime::{run_error_vs_runtime, ErrorVsRuntimeCli};
    let out = tmp("evr-ckpt");
    let o = out.display().to_string();
    let resume = tmp("evr-ckpt.ckpt");
    std::fs::write(&resume, b"x").unwrap();
    let r = resume.display().to_string();
    for (flag, value) in [("--checkpoint-every", "1"), ("--resume", r.as_str())] {
        let cli: ErrorVsRuntimeCli = try_parse_from([
            "error_vs_runtime",
            "--quiet",
            "--experiment",
            "impact",
            "--out",
            &o,
            flag,
            value,
        ])
        .unwrap();
        let e = dem_experiments::run("error_vs_runtime", &cli.common, |exp| {
            run_error_vs_runtime(exp, &cli)
        })
        .unwrap_err();
        assert_eq!(e.exit_code(), 2, "{flag}");
        assert_eq!(
            e.to_string(),
            format!(
                "invalid value '{value}' for '{flag}': error_vs_runtime times whole runs of another program, and a \
                 resumed run would time only its rest (pass the flag in --args to checkpoint that program)"
            )
        );
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&resume);
}

/// `clump_gallery` draws the paper's Figures 20 and 21 from its sample: `figure20_shapes.png` and
/// `figure21_sizes.png` are written and listed, and the sampled shape fractions (400 clumps) are within
/// four binomial standard deviations `sqrt(p (1 - p) / n)` of the requested ones (a false alarm about 1 in
/// 15 000 per shape for a correct sampler).
#[test]
fn clump_gallery_draws_figures_20_and_21() {
    use dem_experiments::clump_gallery::{run_clump_gallery, ClumpGalleryCli};
    let out = tmp("clump-gallery-figs");
    let o = out.display().to_string();
    let cli: ClumpGalleryCli =
        try_parse_from(["clump_gallery", "--quiet", "--count", "400", "--out", &o]).unwrap();
    let path = dem_experiments::run("clump_gallery", &cli.common, |exp| {
        run_clump_gallery(exp, &cli)
    })
    .unwrap();
    let r = dem_experiments::Report::read(path).unwrap();
    for f in ["figure20_shapes.png", "figure21_sizes.png"] {
        assert!(r.files.iter().any(|x| x == f), "{f} in {:?}", r.files);
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    let text = std::fs::read_to_string(out.join("sample_report.json")).unwrap();
    let rep: dem::dem_clump::generate::SampleReport = serde_json::from_str(&text).unwrap();
    assert_eq!(rep.count, 400);
    for t in &rep.templates {
        let p = t.requested_fraction;
        let sd = (p * (1.0 - p) / 400.0).sqrt();
        assert!(
            (t.achieved_fraction - p).abs() <= 4.0 * sd,
            "{}: {} vs {p}",
            t.name,
            t.achieved_fraction
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Runs `args` (program name first) as the program's `main` does, quiet, one thread, into a fresh
/// directory: the exit status and the first line of the message (clap's, or the program's own check's).
/// Every case below is refused before anything is simulated.
fn program_outcome(args: &[&str]) -> (i32, String) {
    use dem_experiments::*;
    fn go<P: clap::Parser + Sync>(
        args: &[&str],
        common: impl Fn(&P) -> &CommonArgs,
        body: impl Fn(&mut Experiment, &P) -> Result<Report> + Send + Sync,
    ) -> (i32, String) {
        let out = tmp(&format!(
            "bad-input-cli-{}",
            args.join("_").replace(['/', ' '], "-")
        ));
        let o = out.display().to_string();
        let mut all = vec![args[0], "--quiet", "--threads", "1", "--out", &o];
        all.extend_from_slice(&args[1..]);
        let first = |s: String| s.lines().next().unwrap_or("").to_string();
        let outcome = match try_parse_from::<P, _, _>(all.iter().copied()) {
            Err(e) => (clap_exit_code(&e), first(e.to_string())),
            Ok(cli) => match run(args[0], common(&cli), |exp| body(exp, &cli)) {
                Err(e) => (e.exit_code(), first(e.to_string())),
                Ok(_) => (0, "accepted".into()),
            },
        };
        let _ = std::fs::remove_dir_all(&out);
        outcome
    }
    match args[0] {
        "impact" => go(args, |c: &impact::ImpactCli| &c.common, impact::run_impact),
        "free_rotation" => go(
            args,
            |c: &free_rotation::FreeRotationCli| &c.common,
            free_rotation::run_free_rotation,
        ),
        "oedometer" => go(
            args,
            |c: &oedometer::OedometerCli| &c.common,
            oedometer::run_oedometer,
        ),
        "direct_shear" => go(
            args,
            |c: &direct_shear::DirectShearCli| &c.common,
            direct_shear::run_direct_shear,
        ),
        "bulk_density" => go(
            args,
            |c: &bulk_density::BulkDensityCli| &c.common,
            bulk_density::run_bulk_density_program,
        ),
        "angle_of_repose" => go(
            args,
            |c: &angle_of_repose::AngleOfReposeCli| &c.common,
            angle_of_repose::run_angle_of_repose_program,
        ),
        "calibrate" => go(
            args,
            |c: &calibrate::CalibrateCli| &c.common,
            calibrate::run_calibrate,
        ),
        "silo_2d" => go(
            args,
            |c: &silo_2d::Silo2dCli| &c.common,
            silo_2d::run_silo_2d,
        ),
        "bucket_2d" => go(
            args,
            |c: &bucket_2d::Bucket2dCli| &c.common,
            bucket_2d::run_bucket_2d,
        ),
        "dragline_3d" => go(
            args,
            |c: &dragline_3d::Dragline3dCli| &c.common,
            dragline_3d::run_dragline_3d,
        ),
        "error_vs_runtime" => go(
            args,
            |c: &error_vs_runtime::ErrorVsRuntimeCli| &c.common,
            error_vs_runtime::run_error_vs_runtime,
        ),
        other => panic!("no such program {other}"),
    }
}

/// The bad values each program's own CLI test tries (`*_cli::bad_flags_exit_2*`, which check the exit
/// status and that the message names the flag and the value), with the exact first line of the message,
/// as listed in `docs/bad-input.md` ("Every program's flags"). Exit status 2 unless the case says 1.
#[test]
fn every_programs_tested_bad_flags_give_the_documented_message() {
    let cases: &[(&[&str], i32, &str)] = &[
        (
            &["free_rotation", "--dt", "-1"],
            2,
            "error: invalid value '-1' for '--dt <S>': must be > 0",
        ),
        (
            &["free_rotation", "--inertia", "1,2"],
            2,
            "invalid value '1,2' for '--inertia': expected 3 comma-separated numbers, got 2",
        ),
        (
            &["free_rotation", "--inertia", "1,-2,3"],
            2,
            "invalid value '1,-2,3' for '--inertia': every moment must be > 0",
        ),
        (
            &["free_rotation", "--omega", "1,x,3"],
            2,
            "invalid value '1,x,3' for '--omega': component 'x' not a number",
        ),
        (
            &["free_rotation", "--orientation", "1,1,0,0"],
            2,
            "invalid value '1,1,0,0' for '--orientation': must be a unit quaternion (norm 1.4142135623730951)",
        ),
        (
            &["free_rotation", "--dim", "2"],
            2,
            "invalid value '2' for '--dim': this program runs only in dimension 3",
        ),
        (
            &["bucket_2d", "--rig-angle-deg", "30"],
            2,
            "invalid value '30' for '--rig-angle-deg': must be in [0, 25) degrees (below corn's angle of repose, or the bed slides)",
        ),
        (
            &["bucket_2d", "--drag-damping", "1.5"],
            2,
            "invalid value '1.5' for '--drag-damping': must be in [0, 1)",
        ),
        (
            &["bucket_2d", "--effective-weight-n", "-1"],
            2,
            "error: invalid value '-1' for '--effective-weight-n <N>': must be > 0",
        ),
        (
            &["calibrate", "--seeds", "0"],
            2,
            "error: invalid value '0' for '--seeds <N>': must be at least 1",
        ),
        (
            &["calibrate", "--start-stiffness", "-1"],
            2,
            "error: invalid value '-1' for '--start-stiffness <N_PER_M>': must be > 0",
        ),
        (
            &["calibrate", "--material", "sand"],
            2,
            "error: invalid value 'sand' for '--material <MATERIAL>'",
        ),
        (
            &["calibrate", "--steps", "density,magic"],
            2,
            "invalid value 'density,magic' for '--steps': steps are density, stiffness, friction, walls (or steel, glass), check",
        ),
        (
            &["calibrate", "--sweep-only", "--checkpoint-every", "0.1"],
            2,
            "invalid value 'given' for '--checkpoint-every': not with --sweep or --sweep-only (checkpoints cover the calibration's evaluations, not the sweep)",
        ),
        (
            &["calibrate", "--oedometer-size", "0.1,-1"],
            2,
            "invalid value '0.1,-1' for '--oedometer-size': every size must be > 0",
        ),
        (
            &["calibrate", "--material", "gravel", "--sweep"],
            2,
            "invalid value 'given' for '--sweep': not used by the gravel calibration (section 6.1: density and the funnel angle of repose only)",
        ),
        (
            &["calibrate", "--material", "gravel", "--target-friction-angle", "23"],
            2,
            "invalid value 'given' for '--target-friction-angle': not used by the gravel calibration (section 6.1: density and the funnel angle of repose only)",
        ),
        (
            &["calibrate", "--material", "gravel", "--shear-length", "0.1"],
            2,
            "invalid value 'given' for '--shear-length': not used by the gravel calibration (section 6.1: density and the funnel angle of repose only)",
        ),
        (
            &["calibrate", "--material", "gravel", "--container", "0.1,0.1"],
            2,
            "invalid value '0.1,0.1' for '--container': expected 3 comma-separated numbers, got 2",
        ),
        (
            &["direct_shear", "--normal-stress-pa", "-5"],
            2,
            "error: invalid value '-5' for '--normal-stress-pa <PA>': must be > 0",
        ),
        (
            &["direct_shear", "--against", "wood"],
            2,
            "error: invalid value 'wood' for '--against <AGAINST>'",
        ),
        (
            &["direct_shear", "--material", "sand"],
            2,
            "error: invalid value 'sand' for '--material <MATERIAL>'",
        ),
        (
            &["direct_shear", "--speed", "0"],
            2,
            "error: invalid value '0' for '--speed <M_PER_S>': must be > 0",
        ),
        (
            &["oedometer", "--width", "-1"],
            2,
            "error: invalid value '-1' for '--width <M>': must be > 0",
        ),
        (
            &["oedometer", "--cycles", "0"],
            2,
            "error: invalid value '0' for '--cycles <N>': must be at least 1",
        ),
        (
            &["oedometer", "--material", "sand"],
            2,
            "error: invalid value 'sand' for '--material <MATERIAL>'",
        ),
        (
            &["oedometer", "--peak-stress-pa", "5e4"],
            2,
            "invalid value '50000' for '--peak-stress-pa': must be at least 80 kPa (eq. 6 needs the 80 kPa point)",
        ),
        (
            &["dragline_3d", "--drag-damping", "1.5"],
            2,
            "invalid value '1.5' for '--drag-damping': must be in [0, 1)",
        ),
        (
            &["dragline_3d", "--bucket-mass-kg", "-1"],
            2,
            "error: invalid value '-1' for '--bucket-mass-kg <KG>': must be > 0",
        ),
        (
            &["dragline_3d", "--hitch-height-mm", "200"],
            2,
            "invalid value '200' for '--hitch-height-mm': must be at most the bucket's 175 mm side height",
        ),
        (
            &["dragline_3d", "--lip-attack-deg", "70"],
            2,
            "invalid value '70' for '--lip-attack-deg': must be in [0, 60]",
        ),
        (
            &["dragline_3d", "--dim", "2"],
            2,
            "invalid value '2' for '--dim': this program runs only in dimension 3",
        ),
        (
            &["bulk_density", "--material", "sand"],
            2,
            "error: invalid value 'sand' for '--material <MATERIAL>'",
        ),
        (
            &["bulk_density", "--tolerance", "-1"],
            2,
            "error: invalid value '-1' for '--tolerance <FRACTION>': must be > 0",
        ),
        (
            &["bulk_density", "--container", "0.1,-0.1"],
            2,
            "invalid value '0.1,-0.1' for '--container': every size must be > 0",
        ),
        (
            &["angle_of_repose", "--method", "pour"],
            2,
            "error: invalid value 'pour' for '--method <METHOD>'",
        ),
        (
            &["angle_of_repose", "--drop-height", "-0.1"],
            2,
            "error: invalid value '-0.1' for '--drop-height <M>': must be > 0",
        ),
        (
            &["angle_of_repose", "--grains", "x"],
            2,
            "error: invalid value 'x' for '--grains <N>': not a whole number",
        ),
        (
            &["error_vs_runtime", "--experiment", "teleport"],
            2,
            "error: invalid value 'teleport' for '--experiment <EXPERIMENT>'",
        ),
        (
            &["impact", "--restitution", "1.5"],
            2,
            "invalid value '1.5' for '--restitution': must be in (0, 1]",
        ),
        (
            &["impact", "--poisson", "0.5"],
            2,
            "invalid value '0.5' for '--poisson': must be in (-1, 0.5)",
        ),
        (
            &["impact", "--spin", "1,2"],
            2,
            "invalid value '1,2' for '--spin': expected 3 comma-separated numbers, got 2",
        ),
        (
            &["silo_2d", "--no-such-flag"],
            2,
            "error: unexpected argument '--no-such-flag' found",
        ),
        (
            &["silo_2d", "--discharge-damping", "1.5"],
            2,
            "invalid value '1.5' for '--discharge-damping': must be in [0, 1)",
        ),
        (
            &["silo_2d", "--stiffness-scale", "2"],
            2,
            "invalid value '2' for '--stiffness-scale': must be in (0, 1]: a shortcut softens, it does not stiffen",
        ),
        (
            &["silo_2d", "--time-step-safety", "1.5"],
            2,
            "invalid value '1.5' for '--time-step-safety': must be in (0, 1]: a fraction of the stable time step",
        ),
        (
            &["silo_2d", "--width-mm", "100", "--opening-mm", "150"],
            1,
            "impossible inputs: opening 150 mm is not smaller than the silo width 100 mm",
        ),
        (
            &["silo_2d", "--dim", "3", "--sweep-openings"],
            2,
            "invalid value 'given' for '--sweep-openings': not with --dim 3 (the slab runs one opening)",
        ),
    ];
    let mut wrong = Vec::new();
    for (args, code, want) in cases {
        let (c, got) = program_outcome(args);
        if c != *code || got != *want {
            wrong.push(format!("{args:?}: exit {c}\n   got  {got}\n   want {want}"));
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

/// Every program's `--help` (exit status 0) lists the flags of CONTRACT.md and says, in a line starting
/// `Checkpoints:`, what `--checkpoint-every` and `--resume` cover in that program or why it refuses them.
/// (`dragline_3d`'s help is checked for the flags only: its checkpoint support is being finished on
/// another branch.)
#[test]
fn every_programs_help_lists_the_contract_flags_and_its_checkpoints() {
    use dem_experiments::*;
    fn help<P: clap::Parser + std::fmt::Debug>(name: &str) -> String {
        let e = try_parse_from::<P, _, _>([name, "--help"]).unwrap_err();
        assert_eq!(clap_exit_code(&e), 0, "{name}");
        e.to_string()
    }
    let helps = [
        ("impact", help::<impact::ImpactCli>("impact")),
        (
            "free_rotation",
            help::<free_rotation::FreeRotationCli>("free_rotation"),
        ),
        ("oedometer", help::<oedometer::OedometerCli>("oedometer")),
        (
            "direct_shear",
            help::<direct_shear::DirectShearCli>("direct_shear"),
        ),
        (
            "bulk_density",
            help::<bulk_density::BulkDensityCli>("bulk_density"),
        ),
        (
            "angle_of_repose",
            help::<angle_of_repose::AngleOfReposeCli>("angle_of_repose"),
        ),
        ("calibrate", help::<calibrate::CalibrateCli>("calibrate")),
        (
            "clump_gallery",
            help::<clump_gallery::ClumpGalleryCli>("clump_gallery"),
        ),
        ("silo_2d", help::<silo_2d::Silo2dCli>("silo_2d")),
        ("bucket_2d", help::<bucket_2d::Bucket2dCli>("bucket_2d")),
        (
            "error_vs_runtime",
            help::<error_vs_runtime::ErrorVsRuntimeCli>("error_vs_runtime"),
        ),
        (
            "dragline_3d",
            help::<dragline_3d::Dragline3dCli>("dragline_3d"),
        ),
    ];
    let mut wrong = Vec::new();
    for (name, text) in &helps {
        for flag in dem_experiments::cli::CONTRACT_FLAGS {
            if !text.contains(flag) {
                wrong.push(format!("{name}: no {flag}"));
            }
        }
        if !text.lines().any(|l| l.starts_with("Checkpoints:")) {
            wrong.push(format!("{name}: no 'Checkpoints:' line"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
