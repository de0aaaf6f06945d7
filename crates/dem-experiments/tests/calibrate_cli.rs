//! The calibration and its test primitives at the tiny sizes of the other lab CLI tests
//! ([`Sizes::tiny`]: a 60 mm shear box of about 45 grains, a 60 x 25 mm oedometer of about 20), so that
//! each test takes seconds in the dev profile. At these sizes a single shear test is noise-dominated
//! (the seeds' standard deviation of the friction angle is about 9 deg, measured over seeds 1..8), so
//! the tests below average over seeds and say what they can and cannot resolve.

use dem_experiments::calibrate::{
    calibrate, confined_modulus, run_calibrate, shear_angle, CalibrateCli, Sizes, Steps, Targets,
    NAME,
};
use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::direct_shear::{shear_test, Against};
use dem_experiments::materials::BulkMaterial;
use dem_experiments::{run, Report};
mod common;

fn corn(k: f64, mu: f64) -> BulkMaterial {
    let mut m = BulkMaterial::corn();
    m.normal_stiffness = k;
    m.shear_stiffness = k;
    m.friction = mu;
    m
}

/// Synthetic truth (issue 5): micro parameters chosen (k = 1.2 MN/m), the confined modulus they give
/// measured with our own oedometer over seeds 101..104, and the stiffness calibrated from a start at
/// 0.7 MN/m over seeds 1..4 (other fills than the target's: the calibration cannot reproduce the
/// target's bits, it must find the stiffness). Recovered within 10 % (the tolerance). At the
/// quick oedometer (100 x 40 mm, 2 cycles; 8 s here) one fill's modulus scatters by 4-11 % and the
/// mean of four by about 3 %; last run: 1.216e6 N/m (+1.3 %) in three measurements. At the tiny 60 x 25
/// mm specimen the means of two sets of eight fills differed by 12 % at the same k (measured session 5,
/// after round-off changes of the pair kernel moved every fill), so that size cannot resolve 10 %.
#[test]
fn synthetic_truth_recovers_the_stiffness() {
    let s = Sizes::for_fidelity(dem_experiments::Fidelity::Quick);
    let truth = corn(1.2e6, 0.2);
    let target_seeds: Vec<u64> = (101..=104).collect();
    let seeds: Vec<u64> = (1..=4).collect();
    let target = confined_modulus(&truth, &s, &target_seeds).unwrap();
    let mut t = Targets::corn();
    t.confined_modulus = target.median;
    let start = corn(0.7e6, 0.2);
    let steps = Steps {
        stiffness: true,
        ..Steps::NONE
    };
    let c = calibrate(&start, &t, &s, &seeds, steps, 0.02, |_| {}).unwrap();
    let k = c.material.normal_stiffness;
    eprintln!(
        "k {k:.4e} N/m for the truth 1.2e6; history {:?}",
        c.step("stiffness").unwrap().history
    );
    assert!(
        (k / 1.2e6 - 1.0).abs() < 0.10,
        "k {k} for a target {:.4e} Pa; history {:?}",
        target.median,
        c.step("stiffness").unwrap().history
    );
    assert_eq!(c.material.shear_stiffness, k);
}

/// Synthetic truth for a friction coefficient through the real root find: the particle-steel friction
/// (truth 0.15) gives a wall friction angle measured with the steel-plate shear box over seeds 1..3; the
/// calibration, started from tan(14.9 deg) = 0.266 and not told 0.15, brackets and Brent-solves for the
/// steel friction giving that angle and must recover 0.15 within 0.02 (the tolerance).
///
/// The targets come from the same seeds as the calibration, and this is why: at this 60 mm box some
/// fills jam between the side walls and shear at a fraction of the angle (seeds 101..103 at mu_w = 0.15:
/// 9.2, 7.1 and 1.1 deg, where seeds 1..6 give 8.1 to 9.5 deg), so a target from other fills is a
/// different box, not a different measurement: with the target from seeds 101..103 the calibration
/// found 0.113 (measured; reported with the calibration). With the same fills the angle is a
/// deterministic function of mu_w, and the test checks that the calibration inverts the simulator.
/// The particle-particle friction cannot be tested at this size at all (see
/// `synthetic_truth_recovers_the_particle_friction`).
#[test]
fn synthetic_truth_recovers_the_steel_friction() {
    let s = Sizes::tiny();
    let mut truth = BulkMaterial::corn();
    truth.steel_friction = 0.15;
    let target = shear_angle(&truth, &s, Against::Steel, &[1, 2, 3]).unwrap();
    let mut t = Targets::corn();
    t.steel_angle_deg = target.median;
    let steps = Steps {
        steel: true,
        ..Steps::NONE
    };
    let c = calibrate(
        &BulkMaterial::corn(),
        &t,
        &s,
        &[1, 2, 3],
        steps,
        0.02,
        |_| {},
    )
    .unwrap();
    let st = c.step("wall_friction_steel").unwrap();
    assert!(st.converged, "{st:?}");
    assert!(
        (c.material.steel_friction - 0.15).abs() < 0.02,
        "mu_w {} (target angle {:.2} deg); history {:?}",
        c.material.steel_friction,
        target.median,
        st.history
    );
    // only the steel friction was calibrated
    assert_eq!(
        c.material.glass_friction,
        BulkMaterial::corn().glass_friction
    );
}

/// Synthetic truth for the particle friction (issue 5: within 0.02) through the real friction step:
/// truth mu = 0.1 at k = 450 kN/m, its internal friction angle measured with the standard
/// calibration's 187.5 mm shear box (about 220 clumps) over seeds 1..8, and the calibration, started
/// from mu = 0.3 and not told 0.1, brackets and Brent-solves for the friction giving that angle (the
/// median of the eight fills). Ignored: 105-164 s of CPU in release (one thread), several times that in
/// the dev profile.
///
/// The protocol: the shear box filled and settled frictionless, the friction set for the test after
/// (`Sizes::shear_fill_friction = Some(0.0)`, the PFC practice), so that a seed's packing is the same
/// at every trial mu (common random numbers): raising the friction of a settled packing leaves it in
/// equilibrium, so the fills differ only from the consolidation on. With the default protocol (each
/// fill at the mu tested) every trial mu is a new random packing. Measured (release, seeds 1..8, mu =
/// 0.08, 0.09, ..., 0.12): the standard deviation of one fill's change of angle between mu and mu +
/// 0.01 is 6.7 deg at the 90 mm box with the default fill (the seeds' own is 6.3 deg: no correlation
/// left; seed 2 read 30.6, 17.2, 21.3, 37.7, 36.5 deg), 2.7 deg with the frictionless fill (seeds' 5.2
/// deg); at this box 2.4 deg with a fill at 0.2 (a fill above the tested mu collapses when the friction
/// drops; seeds' 2.1 deg) and 1.3 deg with the frictionless fill (seeds' 2.6 deg). The frictionless
/// fill's median angle here: 22.3, 23.9, 25.6, 25.1, 26.3 deg (about 100 deg per unit mu, not quite
/// monotone at 0.01), 11.8 at mu = 0 and 29.6 at 0.2 (25.4 with the default fill: the frictionless
/// fill is denser; the programs and Table 1 keep the default). The truth is where the angle is steep
/// in mu (Figure 4: it rises fast at small mu and saturates; 0.1 is the paper's lowest value).
///
/// The targets come from the same seeds as the calibration, as in the steel test, and this is why:
/// the seeds' standard deviation of the angle is 1.7-3.9 deg here, and the medians of eight fills at
/// the truth over the five seed sets below were 25.6, 24.7, 24.3, 23.8 and 23.4 deg, 2.2 deg apart,
/// about 0.02 in mu: a target from other fills tests the sampling, which the calibration reports as
/// its uncertainty (`std / sqrt(n) / slope`), not the inversion (measured: with the targets from seeds
/// 101..108, 109..116, 117..124 the calibrations over 1..8, 9..16, 17..24 found 0.0867, 0.1149 and
/// 0.0965, inside 0.02 by margins of 0.005 to 0.016, 412 s of CPU for the three). With the same fills the angle is a
/// deterministic function of mu and the test checks that the calibration inverts the simulator; the
/// start (0.3) and the root find's points (0.3, 0.2, 0 to bracket, then Brent) do not pass through
/// 0.1, so it is found, not evaluated by construction. Measured (release, one thread) over five
/// disjoint seed sets, 1..8 (this test), 9..16, 17..24, 25..32, 33..40: mu = 0.1160, 0.1010, 0.1013,
/// 0.0975, 0.0997 (5-8 measurements, 105-164 s of CPU each; this test's last run: 0.1160 in 8
/// measurements, 164 s). At the quick 90 mm box (about 50 clumps, 18 s) the same test recovered 0.110, 0.127, 0.059, 0.098, 0.106, 0.025, 0.092 over seeds 1..8, ...,
/// 49..56: three sets of seven outside 0.02 (the box jams now and then: the seeds' standard deviation
/// is 4-9 deg), so no CI-time version of this test is honest. The test it replaces (default fill, truth
/// 0.2, target from seeds 101..108, calibration from 1..8, 183 s) recovered 0.179; at the tiny 60 mm box
/// one fill's angle scatters by 9-14 deg, more than the whole effect of mu.
#[test]
#[ignore = "about 200 s of CPU in the dev profile (164 s in release); .ci/run runs it: cargo test -p dem-experiments --test calibrate_cli -- --ignored"]
fn synthetic_truth_recovers_the_particle_friction() {
    let mut s = Sizes::for_fidelity(dem_experiments::Fidelity::Standard);
    s.shear_fill_friction = Some(0.0);
    let seeds: Vec<u64> = (1..=8).collect();
    let target = shear_angle(&corn(450e3, 0.1), &s, Against::Material, &seeds).unwrap();
    let mut t = Targets::corn();
    t.friction_angle_deg = target.median;
    let steps = Steps {
        friction: true,
        ..Steps::NONE
    };
    let c = calibrate(&corn(450e3, 0.3), &t, &s, &seeds, steps, 0.02, |_| {}).unwrap();
    let st = c.step("friction").unwrap();
    eprintln!(
        "mu {} for the truth 0.1 (target {:.3} deg); history {:?}",
        c.material.friction, target.median, st.history
    );
    assert!(st.converged, "{st:?}");
    assert!(
        (c.material.friction - 0.1).abs() < 0.02,
        "mu {} (target {target:?}); history {:?}",
        c.material.friction,
        st.history
    );
    // found, not evaluated at the truth by construction
    assert!(st.history.iter().all(|h| h.0 != 0.1), "{:?}", st.history);
}

/// Physical bound (issue 5): frictionless grains shear at a much lower angle than mu = 0.3 (their angle
/// is the interlocking of the clump shapes alone). Mean over seeds 1..8: "much lower" is taken as at least
/// 5 deg lower (measured 13.7 against 21.4 deg; the means' standard errors are about 3.5 deg each).
/// Particle stiffness 900 kN/m: grain-grain contacts of 450 kN/m, those the bound was first measured with
/// (10.8 against 23.1 deg) before the lab scenes took PFC's per-particle convention. At 450 kN/m per
/// particle (225 kN/m contacts) the means were 13.2 and 17.0 deg, standard deviations 10 and 12 deg:
/// this tiny box does not resolve the effect at that stiffness with eight fills.
#[test]
fn frictionless_grains_shear_at_a_much_lower_angle() {
    let s = Sizes::tiny();
    let seeds: Vec<u64> = (1..=8).collect();
    let a0 = shear_angle(&corn(900e3, 0.0), &s, Against::Material, &seeds).unwrap();
    let a3 = shear_angle(&corn(900e3, 0.3), &s, Against::Material, &seeds).unwrap();
    assert!(a0.mean < a3.mean - 5.0, "mu 0: {a0:?}; mu 0.3: {a3:?}");
    assert!(a0.mean > -5.0, "{a0:?}");
}

/// Physical bound (issue 5: E_c grows linearly with the stiffness): doubling k from 0.9 to 1.8 MN/m
/// multiplies the confined modulus (mean over seeds 1..3) by more than 1.2 and at most by 2 (+2 % for
/// averaging): contact deformation makes it grow with k, and grain rearrangement adds a compliance that
/// does not depend on k, so the growth is at most proportional. At this size it is below proportional
/// (a factor about 1.57 measured: the paper's exact linearity is not reproduced by a 20-grain
/// specimen).
#[test]
fn confined_modulus_grows_with_the_stiffness_at_most_linearly() {
    let s = Sizes::tiny();
    let seeds = [1, 2, 3];
    let e1 = confined_modulus(&corn(0.9e6, 0.12), &s, &seeds).unwrap();
    let e2 = confined_modulus(&corn(1.8e6, 0.12), &s, &seeds).unwrap();
    let ratio = e2.mean / e1.mean;
    assert!(ratio > 1.2 && ratio <= 2.04, "ratio {ratio}: {e1:?} {e2:?}");
}

/// The fill friction of the shear protocol (`ShearParams::fill_friction`), at the tiny box (seed 3):
/// filling at the material's own friction is the default protocol, the same bits (the wall time
/// aside); filling frictionless makes the fill, and so the packing, the same whatever the friction
/// tested (0.12 or 0.3 here), while the shear still sees that friction (another angle). The default's
/// `Debug` (the checkpoint and journal keys) does not name the option.
#[test]
fn the_fill_friction_fixes_the_packing_not_the_test() {
    let s = Sizes::tiny();
    let p = |fill_friction| dem_experiments::direct_shear::ShearParams {
        against: Against::Material,
        normal_stress: s.normal_stress,
        length: s.shear_length,
        speed: s.shear_speed,
        fill_friction,
    };
    let run = |mu, fill| {
        let mut o = shear_test(&corn(450e3, mu), &p(fill), 3, None).unwrap();
        o.wall_seconds = 0.0;
        o
    };
    assert_eq!(run(0.12, None), run(0.12, Some(0.12)));
    let (a, b) = (run(0.12, Some(0.0)), run(0.3, Some(0.0)));
    assert_eq!(a.fill, b.fill);
    assert_ne!(a.friction_angle_deg, b.friction_angle_deg);
    assert!(!format!("{:?}", p(None)).contains("fill_friction"));
    assert!(format!("{:?}", p(Some(0.0))).contains("fill_friction: 0.0"));
    let mut sz = Sizes::tiny();
    assert!(!format!("{sz:?}").contains("fill_friction"));
    sz.shear_fill_friction = Some(0.0);
    assert!(format!("{sz:?}").contains("shear_fill_friction: 0.0"));
}

/// Physical bound (issue 5): the servo platen holds its normal stress (2 kPa) within 2 %, after the
/// consolidation (largest error over 0.02 s) and on average over the strain window while shearing.
#[test]
fn servo_platen_holds_the_normal_stress_within_2_percent() {
    let s = Sizes::tiny();
    let p = dem_experiments::direct_shear::ShearParams {
        against: Against::Material,
        normal_stress: 2000.0,
        length: s.shear_length,
        speed: s.shear_speed,
        fill_friction: None,
    };
    let o = shear_test(&BulkMaterial::corn(), &p, 1, None).unwrap();
    assert!(
        o.held_error_consolidated < 0.02,
        "{}",
        o.held_error_consolidated
    );
    assert!(
        (o.held_normal_stress / 2000.0 - 1.0).abs() < 0.02,
        "{}",
        o.held_normal_stress
    );
    assert!(o.wall_seconds > 0.0);
}

/// The program at tiny sizes with `--start-stiffness S` and `extra` flags, into `calibrate-cli-NAME-PID`.
fn tiny_program(name: &str, stiffness: &str, extra: &[&str]) -> dem_experiments::Result<Report> {
    let out = tiny_dir(name);
    let _ = std::fs::remove_dir_all(&out);
    let o = out.display().to_string();
    let mut args = vec![
        NAME,
        "--quiet",
        "--fidelity",
        "quick",
        "--out",
        &o,
        "--seeds",
        "2",
        "--steps",
        "density,check",
        "--container",
        "0.05,0.05",
        "--shear-length",
        "0.06",
        "--oedometer-size",
        "0.06,0.025",
        "--repose-grains",
        "40",
        "--start-stiffness",
        stiffness,
    ];
    args.extend_from_slice(extra);
    let cli: CalibrateCli = try_parse_from(args).unwrap();
    run(NAME, &cli.common, |exp| run_calibrate(exp, &cli)).map(|p| Report::read(p).unwrap())
}

fn tiny_dir(name: &str) -> std::path::PathBuf {
    common::scratch(&format!("calibrate-cli-{name}"))
}

/// The program at tiny sizes, density step and check only (the steps that do not search), two seeds,
/// default threads (the other tests of this binary start rayon's global pool with all cores): the contract's report with the calibration metrics under the names, Table 1 as
/// Markdown and CSV, and a bulk density within the iteration's 0.1 % of the target.
///
/// With a checkpoint after every evaluation (`--checkpoint-every 1e-9` s: four evaluations, the density
/// step's and the check's three), then `--resume` from the middle checkpoint: the evaluations before it are
/// replayed, the rest run, and the metrics and `table1.csv` are the same bits as the uninterrupted run's,
/// except the wall times (measured, not simulated: the `_wall_s` metrics and the CSV's last column), and
/// `calibration_history.csv` is the same bits. A checkpoint of another calibration (another start
/// stiffness) is refused naming `--resume` (exit 2). (The root finds of the other steps go through the
/// same journal: `calibration_journal::tests`.)
#[test]
fn program_writes_table1_and_the_report_and_resumes() {
    let r = tiny_program("full", "900e3", &["--checkpoint-every", "1e-9"]).unwrap();
    let out = tiny_dir("full");
    assert_eq!((r.experiment.as_str(), r.dim), ("calibrate", 2));
    for m in [
        "particle_density_kg_per_m3",
        "stiffness_n_per_m",
        "friction",
        "wall_friction_steel",
        "wall_friction_glass",
        "bulk_density_kg_per_m3",
        "confined_modulus_pa",
        "angle_of_repose_deg",
        "density_step_wall_s",
    ] {
        assert!(r.metric_number(m).is_some(), "{m} missing");
    }
    assert_eq!(r.metric_number("stiffness_n_per_m"), Some(900e3));
    let table = std::fs::read_to_string(out.join("table1.md")).unwrap();
    assert!(table.contains("| Particle density |"), "{table}");
    let csv = std::fs::read_to_string(out.join("table1.csv")).unwrap();
    assert_eq!(csv.lines().count(), 12, "{csv}");
    for f in ["table1.md", "table1.csv", "calibration_history.csv"] {
        assert!(r.files.iter().any(|x| x == f), "{f}");
    }
    // the density step converged per seed: the seeds' bulk densities are each within 0.1 %
    let hist = std::fs::read_to_string(out.join("calibration_history.csv")).unwrap();
    for line in hist.lines().filter(|l| l.starts_with("density,")) {
        let bulk: f64 = line.split(',').nth(2).unwrap().parse().unwrap();
        assert!((bulk / 778.0 - 1.0).abs() <= 1e-3, "{line}");
    }
    // the resume
    assert_eq!(r.metric_number("evaluations"), Some(4.0));
    let middle = out.join(common::middle_checkpoint(&r));
    let from = middle.to_str().unwrap();
    let resumed = tiny_program("resumed", "900e3", &["--resume", from]).unwrap();
    let no_wall = |r: &Report| {
        r.metrics
            .iter()
            .filter(|(k, _)| !k.ends_with("_wall_s"))
            .map(|(k, v)| (k.to_string(), format!("{v:?}")))
            .collect::<Vec<_>>()
    };
    assert_eq!(no_wall(&r), no_wall(&resumed));
    assert_eq!(r.simulated_s, resumed.simulated_s);
    let read = |d: &str, f: &str| std::fs::read_to_string(tiny_dir(d).join(f)).unwrap();
    let cut_wall = |csv: String| -> Vec<String> {
        csv.lines()
            .map(|l| l.rsplit_once(',').map_or(l, |x| x.0).to_string())
            .collect()
    };
    assert_eq!(
        cut_wall(read("full", "table1.csv")),
        cut_wall(read("resumed", "table1.csv"))
    );
    assert_eq!(
        read("full", "calibration_history.csv"),
        read("resumed", "calibration_history.csv")
    );
    let e = tiny_program("other", "800e3", &["--resume", from]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--resume"), "{e}");
}

/// Values wrong on their own exit with status 2 naming the flag and the value; so does `--checkpoint-every`
/// with `--sweep-only` (the sweep is not checkpointed).
#[test]
fn bad_flags_exit_2() {
    for (flag, value) in [
        ("--seeds", "0"),
        ("--start-stiffness", "-1"),
        ("--material", "sand"),
    ] {
        let e = try_parse_from::<CalibrateCli, _, _>([NAME, flag, value]).unwrap_err();
        assert_eq!(clap_exit_code(&e), 2, "{flag} {value}");
        assert!(e.to_string().contains(value), "{e}");
    }
    let cli: CalibrateCli = try_parse_from([NAME, "--steps", "density,magic"]).unwrap();
    let e = cli.steps().unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("density,magic"));
    // valid on their own, refused together: checkpoints cover the calibration, not the sweep (exit 2)
    let out = common::scratch("calibrate-cli-ckpt");
    let _ = std::fs::remove_dir_all(&out);
    let o = out.display().to_string();
    let cli: CalibrateCli = try_parse_from([
        NAME,
        "--quiet",
        "--out",
        &o,
        "--sweep-only",
        "--checkpoint-every",
        "0.1",
    ])
    .unwrap();
    let e = run(NAME, &cli.common, |exp| run_calibrate(exp, &cli)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--checkpoint-every"), "{e}");
    let cli: CalibrateCli = try_parse_from([NAME, "--oedometer-size", "0.1,-1"]).unwrap();
    assert_eq!(
        cli.sizes(dem_experiments::Fidelity::Quick)
            .unwrap_err()
            .exit_code(),
        2
    );
}

/// `--material gravel` (Table 3: density and the funnel angle of repose, section 6.1) refuses the
/// corn's flags it has no test for with exit 2 naming the flag, and wants a 3D container.
#[test]
fn gravel_refuses_the_corns_flags_with_exit_2() {
    let out = common::scratch("calibrate-cli-gravel");
    let o = out.display().to_string();
    for extra in [
        &["--sweep"][..],
        &["--target-friction-angle", "23"],
        &["--shear-length", "0.1"],
        &["--container", "0.1,0.1"],
    ] {
        let mut args = vec![NAME, "--quiet", "--out", &o, "--material", "gravel"];
        args.extend_from_slice(extra);
        let cli: CalibrateCli = try_parse_from(args).unwrap();
        let e = run(NAME, &cli.common, |exp| run_calibrate(exp, &cli)).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{extra:?}: {e}");
        assert!(e.to_string().contains(extra[0]), "{e}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
