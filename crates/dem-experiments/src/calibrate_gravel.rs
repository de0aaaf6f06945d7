//! `calibrate --material gravel`: the 3D calibration of the crushed rock of the dragline
//! (Coetzee & Els 2009, section 6.1, Table 3), by the paper's logic for gravel.
//!
//! The paper ran "the same calibration procedure as for the corn", with two differences it
//! states: the shear box was too small for the rock, so the internal friction angle was not
//! measured, and "the angle of repose is a good indication of the internal friction angle":
//! the particle friction was varied "until the same angle was obtained" in a funnel test of the
//! same size and mass as the experiment. Table 3 gives the calibrated parameters and the target
//! angle only: the measured bulk density and confined modulus of the rock are not in the paper,
//! and the exponent of the stiffness is lost in our copy ("1.75 10^? N/m").
//!
//! So the gravel calibration is:
//! 1. **Density**: the bulk density of a settled fill of the gravel at Table 3's particle density
//!    1518 kg/m^3 (one fill per seed, [`crate::bulk_density`] in 3D, no iteration: there is no
//!    measured bulk density to iterate to; `--target-bulk-density` turns on the ratio iteration).
//! 2. **Friction**: a root find on the particle friction for the funnel angle of repose
//!    ([`crate::angle_of_repose`], `--method funnel`) of 41 deg (Table 3), bracketed from Table 3's
//!    0.53 and refined by Brent's method ([`find_root`](crate::calibrate::find_root) with [`GRAVEL_ROOT`]: within 1 deg or a
//!    bracket of 0.02, at most 6 measurements; a heap's angle scatters by a few degrees between
//!    seeds, so a finer tolerance would chase noise). A heap whose one flank is too short to fit
//!    is measured on the other ([`crate::heap`]); only a heap with no fittable flank fails.
//! 3. **Check**: the angle of repose and the bulk density at the calibrated friction.
//!
//! The stiffness is not calibrated (no measured modulus): Table 3's value as we read it,
//! 1.75e5 N/m ([`BulkMaterial::gravel`]), is used throughout and reported. The table written is
//! Table 3: parameter, paper, ours, with the wall time of each step.
//!
//! **Quick** ([`GravelSizes::for_fidelity`], session 8) is a fast look, not a calibration to
//! trust: one seed, 60-grain heaps, [`GRAVEL_ROOT_QUICK`] (3 heaps at most, 3 deg), one 120 mm
//! fill (the check's; the density step records Table 3's particle density without a fill when
//! no target bulk density is given). Standard and paper are as before.
//!
//! `--checkpoint-every` / `--resume` work as for the corn: every evaluation (a fill, a heap over the
//! seeds) goes through a [`Journal`]; a checkpoint is the list of evaluations done, and a resumed
//! calibration replays them and runs the rest (granularity: one evaluation).

use crate::angle_of_repose::{run_angle_of_repose_with, Method, ReposeParams};
use crate::bulk_density::{run_bulk_density_with, BulkDensityParams};
use crate::calibrate::{
    add_table_references, density_runs, find_root_batch, over_seeds_sim, record_steps,
    sem_over_slope, table_csv, table_markdown, write_history, write_text, CalibrateCli,
    Calibration, RootOptions, StepRecord, TableRow,
};
use crate::calibration_journal::{Journal, StepClock};
use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::experiment::Experiment;
use crate::fidelity::Fidelity;
use crate::lab::{LabDim, LabMaterial, SettleCriteria};
use crate::materials::BulkMaterial;
use crate::report::Report;
use crate::validate::vector;
use dem_core::D3;

/// Table 3's target angle of repose, deg.
pub const TABLE3_REPOSE_DEG: f64 = 41.0;

/// The friction root find of the gravel at standard and paper: mu in [0, 1.5], first step 0.1,
/// bracket 0.02, 1 deg, 6 measurements (module docs).
pub const GRAVEL_ROOT: RootOptions = RootOptions {
    lo: 0.0,
    hi: 1.5,
    step: 0.1,
    x_tol: 0.02,
    f_tol: 1.0,
    max_evals: 6,
    lookahead: false,
};

/// The friction root find of the gravel at quick, a fast look (session 8): first step 0.2,
/// bracket 0.05, 3 deg, 3 measurements, the bracketing's points two at a time (session 10:
/// [`RootOptions::lookahead`], two heaps side by side on two cores: 75 -> 53 s of wall for the
/// quick calibration, the same points and result). A quick heap (60 grains, one seed) scatters by many
/// degrees between seeds (100-grain heaps at mu = 0.53, seeds 1-3: 34.6, 12.4 and 22.8 deg), so
/// a 1 deg tolerance chases noise, and a step of 0.1 in mu moves the angle by less than that.
pub const GRAVEL_ROOT_QUICK: RootOptions = RootOptions {
    lo: 0.0,
    hi: 1.5,
    step: 0.2,
    x_tol: 0.05,
    f_tol: 3.0,
    max_evals: 3,
    lookahead: true,
};

/// The sizes of the gravel tests (and, since session 8, the root find and whether the density
/// step fills a container: both are part of a calibration's journal key, so journals of earlier
/// sessions do not resume).
#[derive(Clone, Debug, PartialEq)]
pub struct GravelSizes {
    /// Bulk-density container, m: width, depth, height.
    pub container: Vec<f64>,
    /// The solid fraction the fill is sized for without a target
    /// ([`crate::bulk_density::BulkDensityParams::fill_fraction`]).
    pub fill_fraction: Option<f64>,
    /// Grains poured through the funnel.
    pub repose_grains: usize,
    /// Funnel outlet diameter, m.
    pub outlet: f64,
    /// Funnel outlet height above the base, m.
    pub drop_height: f64,
    /// The friction root find ([`GRAVEL_ROOT`], quick [`GRAVEL_ROOT_QUICK`]).
    pub root: RootOptions,
    /// Whether the density step fills the container when no target bulk density is given (false
    /// at every fidelity since session 9; true runs the extra fill). Without a target the
    /// particle density is Table 3's and the fill only measures a bulk density at the start's
    /// friction, which the check measures again at the calibrated one.
    pub density_fill_without_target: bool,
}

impl GravelSizes {
    /// The sizes at fidelity `f`: heaps of 60, 300 and 1000 grains through the funnel of
    /// `angle_of_repose --method funnel` (outlet 5 grain sizes, 95 mm, at
    /// [`crate::angle_of_repose::funnel_height`]: 150, 250, 350 mm above the base), and the
    /// container and fill of `bulk_density --material gravel` at quick and standard (120 and 250
    /// mm cubes; paper takes standard's 250 mm cube, since the paper has no gravel bulk density to
    /// compare with and `bulk_density`'s 400 mm paper cube holds about 60 kg of gravel). No
    /// density-step fill without a target bulk density (it would calibrate nothing: the check
    /// measures the bulk density at the calibrated friction; until session 9 standard and paper
    /// filled twice). Quick is a fast look (session 8): 60 grains, [`GRAVEL_ROOT_QUICK`]. (A 100
    /// mm quick fill was tried: the generator could not place its 48 clumps.)
    pub fn for_fidelity(f: Fidelity) -> Self {
        let fill = f.choose(f, Fidelity::Standard, Fidelity::Standard);
        Self {
            container: crate::bulk_density::default_container(LabMaterial::Gravel, fill),
            fill_fraction: crate::bulk_density::default_fill_fraction(LabMaterial::Gravel, fill),
            repose_grains: f.choose(60, 300, 1000),
            outlet: 5.0 * D3::grain_size(),
            drop_height: crate::angle_of_repose::funnel_height(f),
            root: f.choose(GRAVEL_ROOT_QUICK, GRAVEL_ROOT, GRAVEL_ROOT),
            density_fill_without_target: false,
        }
    }
}

/// The angle of repose of `m` (deg, funnel, 3D) over `seeds`.
pub fn repose_angle(
    m: &BulkMaterial,
    s: &GravelSizes,
    seeds: &[u64],
) -> Result<crate::calibrate::Stats> {
    Ok(repose_angle_sim(m, s, seeds)?.0)
}

/// [`repose_angle`] and the simulated time of its heaps, summed over the seeds (s).
pub fn repose_angle_sim(
    m: &BulkMaterial,
    s: &GravelSizes,
    seeds: &[u64],
) -> Result<(crate::calibrate::Stats, f64)> {
    over_seeds_sim(seeds, |seed| {
        let p = ReposeParams {
            material: LabMaterial::Gravel,
            method: Method::Funnel,
            grains: s.repose_grains,
            drop_height: s.drop_height,
            outlet: s.outlet,
            seed,
        };
        let o = run_angle_of_repose_with::<D3, _>(m, &p, |_| Ok(()))?.0;
        Ok((o.angle_deg(), o.simulated))
    })
}

/// The journal key of evaluation `kind` of material `m` at sizes `s` over `seeds`.
fn key(kind: &str, m: &BulkMaterial, s: &GravelSizes, seeds: &[u64]) -> String {
    format!("gravel {kind}: {m:?}; {s:?}; seeds {seeds:?}")
}

fn bulk_params(
    m: &BulkMaterial,
    s: &GravelSizes,
    target: Option<f64>,
    seed: u64,
) -> BulkDensityParams {
    BulkDensityParams {
        material: LabMaterial::Gravel,
        container: s.container.clone(),
        target,
        start_density: m.particle_density,
        tolerance: 1e-3,
        max_iterations: 8,
        seed,
        settle: SettleCriteria::default(),
        fill_fraction: s.fill_fraction,
    }
}

/// Runs the gravel calibration (module docs) of `start` to the angle of repose
/// `target_repose_deg` (and, with `target_bulk`, the ratio iteration of the particle density).
/// `steps` = (density, friction, check).
pub fn calibrate_gravel(
    start: &BulkMaterial,
    target_repose_deg: f64,
    target_bulk: Option<f64>,
    s: &GravelSizes,
    seeds: &[u64],
    steps: (bool, bool, bool),
    progress: impl FnMut(&str),
) -> Result<Calibration> {
    calibrate_gravel_with(
        start,
        target_repose_deg,
        target_bulk,
        s,
        seeds,
        steps,
        progress,
        &mut Journal::default(),
    )
}

/// [`calibrate_gravel`] with every evaluation through `journal`: replayed from a checkpoint, or run
/// and recorded ([`crate::calibration_journal`]), as the corn's calibration does.
#[allow(clippy::too_many_arguments)]
pub fn calibrate_gravel_with(
    start: &BulkMaterial,
    target_repose_deg: f64,
    target_bulk: Option<f64>,
    s: &GravelSizes,
    seeds: &[u64],
    steps: (bool, bool, bool),
    mut progress: impl FnMut(&str),
    journal: &mut Journal,
) -> Result<Calibration> {
    if start.dim != 3 {
        return Err(ExperimentError::impossible(
            "calibrate_gravel: the material must be 3D (gravel)",
        ));
    }
    let mut m = start.clone();
    let mut out = Vec::new();
    if steps.0 && target_bulk.is_none() && !s.density_fill_without_target {
        // the particle density is Table 3's; the check measures the bulk density (GravelSizes)
        progress("density: Table 3's particle density, no fill (quick: the check fills)");
        out.push(StepRecord {
            name: "density",
            value: m.particle_density,
            uncertainty: None,
            reached: Vec::new(),
            evaluations: 0,
            converged: true,
            wall_seconds: 0.0,
            history: Vec::new(),
        });
    } else if steps.0 {
        progress("density: settled fills");
        let clock = StepClock::start(journal);
        let k = key(&format!("density to {target_bulk:?}"), &m, s, seeds);
        let runs = density_runs::<D3, _>(&m, seeds, journal, k, |seed| {
            bulk_params(&m, s, target_bulk, seed)
        })?;
        let wall = clock.seconds(journal);
        let rho = crate::calibrate::Stats::of(runs.iter().map(|r| r.0).collect(), wall);
        let bulk = crate::calibrate::Stats::of(runs.iter().map(|r| r.1).collect(), wall);
        m.particle_density = rho.median;
        out.push(StepRecord {
            name: "density",
            value: rho.median,
            uncertainty: target_bulk.and(rho.sem()),
            reached: vec![("bulk_density_kg_per_m3", bulk)],
            evaluations: runs.iter().map(|r| r.2).max().unwrap_or(0),
            converged: runs.iter().all(|r| r.3),
            wall_seconds: wall,
            history: runs.iter().map(|r| (r.0, r.1, r.2 as f64)).collect(),
        });
    }
    if steps.1 {
        progress("friction: root find on the funnel angle of repose");
        let clock = StepClock::start(journal);
        let base = m.clone();
        let r = find_root_batch(
            |mus| {
                let mats: Vec<BulkMaterial> = mus
                    .iter()
                    .map(|&mu| BulkMaterial {
                        friction: mu,
                        ..base.clone()
                    })
                    .collect();
                let keys = mats.iter().map(|mm| key("repose", mm, s, seeds)).collect();
                journal.stats_par(keys, |k| repose_angle_sim(&mats[k], s, seeds))
            },
            base.friction,
            target_repose_deg,
            &s.root,
        )?;
        m.friction = r.x;
        out.push(StepRecord {
            name: "friction",
            value: r.x,
            uncertainty: sem_over_slope(&r.at, r.slope),
            reached: vec![("angle_of_repose_deg", r.at.clone())],
            evaluations: r.history.len(),
            converged: r.bracketed,
            wall_seconds: clock.seconds(journal),
            history: r.history,
        });
    }
    if steps.2 {
        progress("check: bulk density and angle of repose");
        let clock = StepClock::start(journal);
        let bulk = journal.stats(key("check bulk density", &m, s, seeds), || {
            over_seeds_sim(seeds, |seed| {
                let p = bulk_params(&m, s, None, seed);
                let o = run_bulk_density_with::<D3, _>(&m, &p, |_, _| Ok(()))?.0;
                Ok((o.last().bulk_density, o.simulated))
            })
        })?;
        // the friction step's last measurement is at the calibrated friction: measure again
        // only when that step did not run
        let rep = match out.iter().find(|x| x.name == "friction") {
            Some(f) => f.reached[0].1.clone(),
            None => journal.stats(key("repose", &m, s, seeds), || {
                repose_angle_sim(&m, s, seeds)
            })?,
        };
        out.push(StepRecord {
            name: "check",
            value: f64::NAN,
            uncertainty: None,
            reached: vec![
                ("bulk_density_kg_per_m3", bulk),
                ("angle_of_repose_deg", rep),
            ],
            evaluations: 2,
            converged: true,
            wall_seconds: clock.seconds(journal),
            history: Vec::new(),
        });
    }
    Ok(Calibration {
        material: m,
        steps: out,
    })
}

/// Table 3 (paper / ours) of a gravel calibration.
pub fn table3(c: &Calibration, target_repose_deg: f64) -> Vec<TableRow> {
    let step_s = |n: &str| c.step(n).map(|s| s.wall_seconds);
    let m = &c.material;
    let micro = |property, metric, unit, paper, ours: f64, step: &'static str| {
        let st = c.step(step);
        TableRow {
            property,
            metric,
            unit,
            measured: None,
            paper: Some(paper),
            ours: Some(ours),
            spread: st.and_then(|s| s.uncertainty),
            step: if st.is_some() { step } else { "given" },
            step_seconds: step_s(step),
        }
    };
    let reached = |metric: &str| c.reached(metric);
    let rep = reached("angle_of_repose_deg");
    let bulk = reached("bulk_density_kg_per_m3");
    let who = |metric: &str, fallback: &'static str| {
        c.steps
            .iter()
            .rev()
            .find(|s| s.reached.iter().any(|(x, _)| *x == metric))
            .map_or(fallback, |s| s.name)
    };
    vec![
        micro(
            "Particle density",
            "particle_density_kg_per_m3",
            "kg/m^3",
            1518.0,
            m.particle_density,
            "density",
        ),
        micro(
            "Contact stiffness k_n = k_s (exponent lost in our copy: 1.75e5 taken, not calibrated)",
            "stiffness_n_per_m",
            "N/m",
            1.75e5,
            m.normal_stiffness,
            "not calibrated",
        ),
        micro(
            "Friction coefficient",
            "friction",
            "-",
            0.53,
            m.friction,
            "friction",
        ),
        TableRow {
            property: "Angle of repose",
            metric: "angle_of_repose_deg",
            unit: "deg",
            measured: Some(target_repose_deg),
            paper: None,
            ours: rep.map(|s| s.median),
            spread: rep.map(|s| s.std),
            step: who("angle_of_repose_deg", "friction"),
            step_seconds: step_s(who("angle_of_repose_deg", "friction")),
        },
        TableRow {
            property: "Bulk density (not in the paper)",
            metric: "bulk_density_kg_per_m3",
            unit: "kg/m^3",
            measured: None,
            paper: None,
            ours: bulk.map(|s| s.median),
            spread: bulk.map(|s| s.std),
            step: who("bulk_density_kg_per_m3", "density"),
            step_seconds: step_s(who("bulk_density_kg_per_m3", "density")),
        },
    ]
}

/// The gravel sizes of the flags: `--container W,D,H` and `--repose-grains` override the
/// fidelity's; bad values exit 2.
fn sizes(cli: &CalibrateCli, f: Fidelity) -> Result<GravelSizes> {
    let mut s = GravelSizes::for_fidelity(f);
    if let Some(c) = &cli.container {
        let v = vector("--container", c, 3)?;
        if v.iter().any(|&x| x <= 0.0) {
            return Err(ExperimentError::bad_flag(
                "--container",
                c,
                "every size must be > 0",
            ));
        }
        s.container = v;
    }
    if let Some(n) = cli.repose_grains {
        s.repose_grains = n;
    }
    Ok(s)
}

/// The gravel branch of the `calibrate` program (module docs).
pub fn run_calibrate_gravel(exp: &mut Experiment, cli: &CalibrateCli) -> Result<Report> {
    for (flag, given) in [
        ("--sweep", cli.sweep || cli.sweep_only),
        ("--shear-length", cli.shear_length.is_some()),
        ("--oedometer-size", cli.oedometer_size.is_some()),
        ("--cycles", cli.cycles.is_some()),
        (
            "--target-friction-angle",
            cli.target_friction_angle.is_some(),
        ),
        (
            "--target-confined-modulus",
            cli.target_confined_modulus.is_some(),
        ),
        ("--target-steel-angle", cli.target_steel_angle.is_some()),
        ("--target-glass-angle", cli.target_glass_angle.is_some()),
    ] {
        if given {
            return Err(ExperimentError::bad_flag(
                flag,
                "given",
                "not used by the gravel calibration (section 6.1: density and the funnel angle of repose only)",
            ));
        }
    }
    // the checkpoint key: every flag but the common ones that do not change the results
    let inputs = {
        let mut k = cli.clone();
        k.common = CommonArgs::default();
        crate::experiment::run_inputs(exp.common(), &k)
    };
    let saved = match exp.common().resume.clone() {
        Some(path) => crate::calibration_journal::read_checkpoint(&path, &inputs)?,
        None => Vec::new(),
    };
    let mut steps = (false, false, false);
    for w in cli
        .steps
        .split(',')
        .map(str::trim)
        .filter(|w| !w.is_empty())
    {
        match w {
            "density" => steps.0 = true,
            "friction" => steps.1 = true,
            "check" => steps.2 = true,
            // the corn's steps that gravel has no test for (module docs)
            "stiffness" | "walls" | "steel" | "glass" => {}
            _ => {
                return Err(ExperimentError::bad_flag(
                    "--steps",
                    &cli.steps,
                    "steps are density, stiffness, friction, walls (or steel, glass), check",
                ))
            }
        }
    }
    let fid = exp.fidelity();
    let s = sizes(cli, fid)?;
    let n = cli.seeds.unwrap_or(fid.choose(1, 2, 3));
    let seeds: Vec<u64> = (0..n as u64).map(|i| exp.seed().wrapping_add(i)).collect();
    let start = cli.start();
    let target_repose = cli.target_repose_angle.unwrap_or(TABLE3_REPOSE_DEG);
    let quiet = exp.quiet();
    let replay = saved.len();
    let every = exp.common().checkpoint_every;
    // the schedule counts the evaluations' simulated seconds, summed
    let done_s: f64 = saved.iter().map(|e| e.simulated_s).sum();
    let mut checkpoints = crate::experiment::CheckpointSchedule::new(every, 0.0, done_s);
    let ex = &mut *exp;
    let ckey = inputs.clone();
    let mut journal = Journal::new(
        saved,
        Some(Box::new(
            move |evals: &[crate::calibration_journal::Evaluation], t: f64| {
                if checkpoints.due(t) {
                    crate::calibration_journal::write_checkpoint(ex, &ckey, evals)?;
                }
                Ok(())
            },
        )),
    );
    let c = calibrate_gravel_with(
        &start,
        target_repose,
        cli.target_bulk_density,
        &s,
        &seeds,
        steps,
        |msg| {
            if !quiet {
                eprintln!("calibrate: {msg}");
            }
        },
        &mut journal,
    )?;
    let evaluations = journal.evaluations().len();
    let simulated = journal.simulated_s();
    drop(journal);
    if exp.common().resume.is_some() && !quiet {
        eprintln!("calibrate: {replay} evaluations replayed from the checkpoint");
    }
    let mut r = exp.report(3);
    r.simulated_s = simulated;
    r.metric("evaluations", evaluations as f64);
    let m = &c.material;
    r.metric("particle_density_kg_per_m3", m.particle_density)
        .metric("stiffness_n_per_m", m.normal_stiffness)
        .metric("friction", m.friction);
    if let Some(f) = c.step("friction") {
        r.metric_opt("friction_uncertainty", f.uncertainty);
    }
    for (metric, std) in [
        ("bulk_density_kg_per_m3", "bulk_density_std_kg_per_m3"),
        ("angle_of_repose_deg", "angle_of_repose_std_deg"),
    ] {
        if let Some(st) = c.reached(metric) {
            r.metric(metric, st.median).metric(std, st.std);
        }
    }
    record_steps(&mut r, &c);
    let rows = table3(&c, target_repose);
    add_table_references(
        &mut r,
        &rows,
        "Coetzee & Els 2009, Table 3 (the target)",
        "Coetzee & Els 2009, Table 3, calibrated",
    )?;
    let header = format!(
        "Table 3 (gravel, 3D): Coetzee & Els 2009 and ours ({fid} fidelity, {n} seeds); ours ± the seeds' standard deviation (macro) or the parameter's uncertainty (micro)"
    );
    write_text(exp, "table3.md", &table_markdown(&rows, &header))?;
    write_text(exp, "table3.csv", &table_csv(&rows))?;
    write_history(exp, &c)?;
    r.parameter("material", "gravel")
        .parameter_serialized("seeds", &seeds)?
        .parameter("steps", cli.steps.as_str())
        .parameter("start_density_kg_per_m3", start.particle_density)
        .parameter("start_stiffness_n_per_m", start.normal_stiffness)
        .parameter("start_friction", start.friction)
        .parameter("base_friction", start.steel_friction)
        .parameter("local_damping", start.local_damping)
        .parameter("target_angle_of_repose_deg", target_repose)
        .parameter_serialized("target_bulk_density_kg_per_m3", &cli.target_bulk_density)?
        .parameter_serialized("container_m", &s.container)?
        .parameter_serialized("fill_sized_for_solid_fraction", &s.fill_fraction)?
        .parameter("repose_grains", s.repose_grains as f64)
        .parameter("funnel_outlet_m", s.outlet)
        .parameter("funnel_height_m", s.drop_height)
        .parameter("friction_root_step", s.root.step)
        .parameter("friction_root_x_tol", s.root.x_tol)
        .parameter("friction_root_f_tol_deg", s.root.f_tol)
        .parameter("friction_root_max_evals", s.root.max_evals as f64)
        .parameter(
            "density_fill_without_target",
            s.density_fill_without_target as u8 as f64,
        );
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::Stats;
    use crate::calibration_journal::{Evaluation, Outcome};

    fn saved(k: String, v: f64) -> Evaluation {
        Evaluation {
            key: k,
            result: Ok(Outcome::Stats(Stats::of(vec![v], 0.0))),
            simulated_s: 1.0,
        }
    }

    /// Without a target bulk density (quick since session 8, every fidelity since session 9) the
    /// density step records Table 3's particle density and runs no fill (the journal stays
    /// empty, nothing is simulated); quick's root find is the fast look's, standard's the full
    /// one.
    #[test]
    fn quick_density_step_without_a_target_runs_no_fill() {
        let m = BulkMaterial::gravel();
        let s = GravelSizes::for_fidelity(Fidelity::Quick);
        assert_eq!(s.root, GRAVEL_ROOT_QUICK);
        assert!(!s.density_fill_without_target);
        let standard = GravelSizes::for_fidelity(Fidelity::Standard);
        assert_eq!(standard.root, GRAVEL_ROOT);
        assert!(!standard.density_fill_without_target);
        let mut j = Journal::new(Vec::new(), None);
        let c = calibrate_gravel_with(
            &m,
            41.0,
            None,
            &s,
            &[1],
            (true, false, false),
            |_| {},
            &mut j,
        )
        .unwrap();
        assert!(j.evaluations().is_empty());
        let d = c.step("density").unwrap();
        assert_eq!((d.value, d.evaluations), (1518.0, 0));
        assert!(c.reached("bulk_density_kg_per_m3").is_none());
    }

    /// A resumed gravel calibration replays the journal's saved evaluations in order instead of
    /// running them (here the check's bulk density and heap, which would take minutes to simulate):
    /// it returns their values and runs nothing; a checkpoint of another calibration (other seeds)
    /// is refused naming `--resume` (exit 2) before anything runs.
    #[test]
    fn replays_saved_evaluations_and_refuses_another_calibration() {
        let m = BulkMaterial::gravel();
        let s = GravelSizes::for_fidelity(Fidelity::Quick);
        let seeds = [1u64];
        let evals = vec![
            saved(key("check bulk density", &m, &s, &seeds), 600.0),
            saved(key("repose", &m, &s, &seeds), 40.0),
        ];
        let mut j = Journal::new(evals.clone(), None);
        let c = calibrate_gravel_with(
            &m,
            41.0,
            None,
            &s,
            &seeds,
            (false, false, true),
            |_| {},
            &mut j,
        )
        .unwrap();
        assert_eq!(j.replayed(), 2);
        assert_eq!(j.simulated_s(), 2.0);
        assert_eq!(c.reached("bulk_density_kg_per_m3").unwrap().median, 600.0);
        assert_eq!(c.reached("angle_of_repose_deg").unwrap().median, 40.0);
        let mut j = Journal::new(evals, None);
        let e = calibrate_gravel_with(
            &m,
            41.0,
            None,
            &s,
            &[2],
            (false, false, true),
            |_| {},
            &mut j,
        )
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("--resume"), "{e}");
    }
}
