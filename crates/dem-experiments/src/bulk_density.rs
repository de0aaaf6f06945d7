//! The `bulk_density` program (issue 5, item 1; Coetzee & Els 2009, section 3.2): fill a
//! container, let it settle, bulk density = mass of the grains inside / container volume; scale
//! the particle density by target over measured bulk density, let the assembly reach
//! equilibrium again, and repeat until within the tolerance (0.1 %; the paper needed three
//! iterations).
//!
//! **Container.** The paper fills a cylindrical container and does not give its size. Here: an
//! open box of steel plane walls (2D: the section through the cylinder's axis, times the disc
//! depth), `quick` 120 x 120 mm (10 corn lengths across), `standard` 200 x 200 mm, `paper`
//! 300 x 300 mm (a 20 L pail); gravel (3D) a cube `quick` 120 mm (150 mm until session 7: the
//! 120 mm cube reads 4.8 % lower, seed 1), `standard` 250 mm, `paper` 400 mm (20 gravel sieve
//! sizes). `--container W,H` (2D) or `W,D,H` (3D) overrides.
//!
//! **Fill protocol.** A loose non-overlapping sample (random sequential addition, solid fraction
//! about 0.35 in 2D, 0.1 in 3D) is generated in the container's footprint from the floor up, of
//! 1.3 x the mass the container holds at the target bulk density (without one: a solid fraction
//! of 0.8 in 2D, 0.58 in 3D, and 0.42 for quick gravel, what its fills settle at), so the settled
//! bed overfills the rim; it settles under gravity with PFC local damping (speed < 5 mm/s after at least 0.3 s).
//! The mass inside counts each grain whose centre of mass lies below the rim
//! ([`crate::lab::mass_in_box`]): the grains above the rim are those the lab's straight edge
//! strikes off. **Iteration.** The density is changed in place ([`Lab::with_density`]: every
//! grain at its settled pose, mass and inertia scaled) and the bed settles again; `iterations`
//! counts the measurements, the first fill included.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::experiment::{start_protocol, Experiment};
use crate::lab::{box_volume, Lab, LabDim, LabMaterial, SettleCriteria, SettleStart};
use crate::materials::BulkMaterial;
use crate::output::{vtk::VtkSeries, CirclePanel, CirclePlot, LinePlot};
use crate::report::Report;
use crate::validate::{parse_count, parse_positive, vector};
use dem::dem_clump::generate::SampleTarget;
use dem_core::{Dim, VecOps, D2, D3};

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "bulk_density";

/// The flags of `bulk_density`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "bulk_density",
    version,
    about = "Bulk density of a settled fill and the particle-density iteration",
    after_help = "Checkpoints: --checkpoint-every S saves every settling of the density iteration (the world and the densities so far); --resume FILE continues with the same bits."
)]
pub struct BulkDensityCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// The material: corn (2D) or gravel (3D).
    #[arg(long, value_enum, default_value_t = LabMaterial::Corn)]
    pub material: LabMaterial,
    /// Container inside size, m: W,H (2D) or W,D,H (3D) [default: by fidelity, see the docs].
    #[arg(long, value_name = "SIZES")]
    pub container: Option<String>,
    /// Target bulk density, kg/m^3 [default: the material's measured value; gravel has none:
    /// then one fill is measured, without iteration].
    #[arg(long, value_name = "KG_PER_M3", value_parser = parse_positive)]
    pub target_bulk_density: Option<f64>,
    /// Starting particle density, kg/m^3 [default: the paper's calibrated value].
    #[arg(long, value_name = "KG_PER_M3", value_parser = parse_positive)]
    pub start_density: Option<f64>,
    /// Relative tolerance on the bulk density, a fraction (1e-3 = 0.1 %, the paper's).
    #[arg(long, value_name = "FRACTION", default_value_t = 1e-3, value_parser = parse_positive)]
    pub tolerance: f64,
    /// Largest number of measurements.
    #[arg(long, default_value_t = 8, value_parser = parse_count)]
    pub max_iterations: usize,
}

/// The inputs of one bulk-density calibration (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct BulkDensityParams {
    /// The material.
    pub material: LabMaterial,
    /// Container inside sizes, m: one per axis, the last vertical.
    pub container: Vec<f64>,
    /// Target bulk density, kg/m^3; `None`: measure one fill.
    pub target: Option<f64>,
    /// Starting particle density, kg/m^3.
    pub start_density: f64,
    /// Relative tolerance.
    pub tolerance: f64,
    /// Largest number of measurements.
    pub max_iterations: usize,
    /// Seed of the sample.
    pub seed: u64,
    /// Settling criteria.
    pub settle: SettleCriteria,
    /// Solid fraction the settled fill is sized for when there is no target: the fill's mass is
    /// 1.3 x this x the particle density x the container volume. `None`: 0.8 (2D), 0.58 (3D), the
    /// standard and paper sizes; quick gravel [`QUICK_GRAVEL_FILL_FRACTION`].
    pub fill_fraction: Option<f64>,
}

/// The solid fraction quick gravel fills are sized for (see [`BulkDensityParams::fill_fraction`]):
/// about what they settle at (seed 1: 0.436 in the 150 mm cube and 0.415 in the 120 mm cube filled
/// for 0.58, 0.458 in the 120 mm cube filled for 0.42), so the settled bed stands about 1.2 x the
/// rim height instead of 1.9 x, with a sixth fewer grains to settle in the 120 mm cube.
pub const QUICK_GRAVEL_FILL_FRACTION: f64 = 0.42;

/// The fill fraction of `material` at fidelity `f` ([`BulkDensityParams::fill_fraction`]).
pub fn default_fill_fraction(material: LabMaterial, f: crate::Fidelity) -> Option<f64> {
    match (material, f) {
        (LabMaterial::Gravel, crate::Fidelity::Quick) => Some(QUICK_GRAVEL_FILL_FRACTION),
        _ => None,
    }
}

/// One measurement.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BulkDensityStep {
    /// Particle density used, kg/m^3.
    pub particle_density: f64,
    /// Bulk density measured, kg/m^3.
    pub bulk_density: f64,
    /// Simulated settling time, s.
    pub settle_time: f64,
    /// Whether the speed criterion was met.
    pub settled: bool,
}

/// What a calibration reached.
#[derive(Clone, Debug, PartialEq)]
pub struct BulkDensityOutcome {
    /// Every measurement, in order; the last is the result.
    pub history: Vec<BulkDensityStep>,
    /// Whether the last measurement is within the tolerance (true when there is no target).
    pub converged: bool,
    /// Clumps in the scene.
    pub clumps: usize,
    /// Particles (clump members).
    pub particles: usize,
    /// Clumps with their centre of mass inside the container at the end.
    pub clumps_inside: usize,
    /// Steps, summed over the settlings.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Simulated time, summed over the settlings, s.
    pub simulated: f64,
    /// Container volume, m^3 (2D: area x depth).
    pub volume: f64,
}

impl BulkDensityOutcome {
    /// The final measurement.
    pub fn last(&self) -> &BulkDensityStep {
        self.history.last().expect("at least one measurement")
    }
}

/// The default container of `material` at `fidelity` (module docs), m.
pub fn default_container(material: LabMaterial, f: crate::Fidelity) -> Vec<f64> {
    match material {
        LabMaterial::Corn => {
            let s = f.choose(0.12, 0.2, 0.3);
            vec![s, s]
        }
        LabMaterial::Gravel => {
            let s = f.choose(0.12, 0.25, 0.4);
            vec![s, s, s]
        }
    }
}

fn corners<D: Dim>(c: &[f64]) -> (D::Vector, D::Vector) {
    let lo = D::Vector::ZERO;
    (
        lo,
        D::Vector::from_components(c).expect("one size per axis"),
    )
}

/// Runs the calibration in dimension `D` (the material's); `hook` runs after every settling
/// chunk with the lab and the summed steps (progress, checkpoints).
pub fn run_bulk_density<D: LabDim, F>(
    p: &BulkDensityParams,
    hook: F,
) -> Result<(BulkDensityOutcome, Lab<D>)>
where
    F: FnMut(&mut dem::World<D, dem::prelude::LinearSpringDashpot>, u64) -> Result<()>,
{
    run_bulk_density_with(&p.material.bulk(), p, hook)
}

/// [`run_bulk_density`] of the material `bulk` (its stiffness, frictions and damping; the
/// density is `p.start_density`) instead of the paper's: the library primitive of the
/// calibration.
pub fn run_bulk_density_with<D: LabDim, F>(
    bulk: &BulkMaterial,
    p: &BulkDensityParams,
    mut hook: F,
) -> Result<(BulkDensityOutcome, Lab<D>)>
where
    F: FnMut(&mut dem::World<D, dem::prelude::LinearSpringDashpot>, u64) -> Result<()>,
{
    run_bulk_density_resumable(bulk, p, None, |w, st| hook(w, st.steps + w.steps()))
}

/// Where a bulk-density calibration is: what a checkpoint holds beside the world. The world of
/// density iteration `history.len() + 1` (particle density `density`) is settling since `settle`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct BulkDensityState<D: LabDim> {
    /// Particle density of the current world, kg/m^3.
    pub density: f64,
    /// The clumps' mass properties at that density ([`Lab::mass_properties`]).
    pub props: Vec<dem::dem_clump::MassProperties<D>>,
    /// The measurements done.
    pub history: Vec<BulkDensityStep>,
    /// Steps and simulated time (s) of the settlings done (each iteration's world starts at 0).
    pub steps: u64,
    /// See `steps`.
    pub simulated: f64,
    /// The time step, s.
    pub dt: f64,
    /// Where the current settling started.
    pub settle: SettleStart,
}

/// A checkpoint of [`run_bulk_density_resumable`]: the world's state and the calibration's.
pub type BulkDensityResume<D> = (
    dem::WorldState<
        D,
        <dem::prelude::LinearSpringDashpot as dem::dem_contact::ContactLaw<D>>::History,
    >,
    BulkDensityState<D>,
);

/// [`run_bulk_density_with`] that can continue from a checkpoint: `hook` runs after every settling
/// chunk with the world and the calibration's state (which, with the world's, is a checkpoint);
/// `resume` is such a checkpoint, from which the calibration continues with the same bits as the
/// run that saved it (the scene is rebuilt without simulating: walls and materials at the saved
/// density, the world's state restored into it).
pub fn run_bulk_density_resumable<D: LabDim, F>(
    bulk: &BulkMaterial,
    p: &BulkDensityParams,
    resume: Option<BulkDensityResume<D>>,
    mut hook: F,
) -> Result<(BulkDensityOutcome, Lab<D>)>
where
    F: FnMut(
        &mut dem::World<D, dem::prelude::LinearSpringDashpot>,
        &BulkDensityState<D>,
    ) -> Result<()>,
{
    let bulk = bulk.clone();
    let (lo, hi) = corners::<D>(&p.container);
    let volume = box_volume::<D>(lo, hi, bulk.depth);
    let (mut lab, mut st, mut resumed) = match resume {
        Some((world, st)) => {
            let mut lab = Lab::<D>::new(&bulk, st.density)?;
            let steel = lab.steel;
            lab.add_box_walls(lo, hi, steel)?;
            lab.restore(world, st.props.clone())?;
            (lab, st, true)
        }
        None => {
            let mut lab = Lab::<D>::new(&bulk, p.start_density)?;
            if D::N == 3 {
                // gravel falls into the container at g ([`Lab::damp_contacts_only`]); corn (2D,
                // Table 1) keeps PFC's damping of every grain
                lab.damp_contacts_only();
            }
            let steel = lab.steel;
            lab.add_box_walls(lo, hi, steel)?;
            // loose sample from the floor up: 1.3 x the mass the container holds at the target
            // (the random placement of the 3D gravel clumps stops at 10-14 % solid: 0.1 leaves room)
            let (loose, settled) = if D::N == 2 { (0.35, 0.8) } else { (0.1, 0.58) };
            let settled = p.fill_fraction.unwrap_or(settled);
            let target_bulk = p.target.unwrap_or(settled * p.start_density);
            let mass = 1.3 * target_bulk * volume;
            let height = p.container[D::N - 1] * 1.3 * target_bulk / (loose * p.start_density);
            let region = lab.region_above(lo, hi, 0.0, height);
            lab.rain(&region, SampleTarget::Mass(mass), p.seed)?;
            let dt = lab
                .world
                .dt()
                .map_err(|e| ExperimentError::run_failed(e.to_string()))?;
            let st = BulkDensityState {
                density: lab.particle_density(),
                props: lab.mass_properties().to_vec(),
                history: Vec::new(),
                steps: 0,
                simulated: 0.0,
                dt,
                settle: SettleStart {
                    time: lab.world.time(),
                    steps: lab.world.steps(),
                },
            };
            (lab, st, false)
        }
    };
    let converged = loop {
        let out = lab.settle_from(&p.settle, st.settle, resumed, |w| hook(w, &st))?;
        resumed = false;
        st.steps += out.steps;
        st.simulated += out.time;
        let bulk_density = lab.mass_in_box(lo, hi) / volume;
        st.history.push(BulkDensityStep {
            particle_density: lab.particle_density(),
            bulk_density,
            settle_time: out.time,
            settled: out.settled,
        });
        let Some(t) = p.target else { break true };
        if ((bulk_density - t) / t).abs() <= p.tolerance {
            break true;
        }
        if st.history.len() >= p.max_iterations {
            break false;
        }
        let next = lab.particle_density() * t / bulk_density;
        lab = lab.with_density(next)?;
        st.density = next;
        st.props = lab.mass_properties().to_vec();
        st.settle = SettleStart {
            time: lab.world.time(),
            steps: lab.world.steps(),
        };
    };
    let clumps_inside = lab
        .world
        .clumps()
        .bodies()
        .iter()
        .filter(|b| {
            (0..D::N).all(|k| b.position.get(k) >= lo.get(k) && b.position.get(k) < hi.get(k))
        })
        .count();
    let outcome = BulkDensityOutcome {
        history: st.history,
        converged,
        clumps: lab.world.clumps().len(),
        particles: lab.world.particles.len(),
        clumps_inside,
        steps: st.steps,
        dt: st.dt,
        simulated: st.simulated,
        volume,
    };
    Ok((outcome, lab))
}

impl BulkDensityCli {
    /// The resolved inputs; bad values exit 2 naming the flag.
    pub fn params(&self, f: crate::Fidelity, seed: u64) -> Result<BulkDensityParams> {
        let dim = self.material.dim() as usize;
        let container = match &self.container {
            Some(s) => {
                let v = vector("--container", s, dim)?;
                if v.iter().any(|&x| x <= 0.0) {
                    return Err(ExperimentError::bad_flag(
                        "--container",
                        s,
                        "every size must be > 0",
                    ));
                }
                v
            }
            None => default_container(self.material, f),
        };
        let bulk = self.material.bulk();
        Ok(BulkDensityParams {
            material: self.material,
            container,
            target: self
                .target_bulk_density
                .or_else(|| bulk.target("bulk_density_kg_per_m3").map(|t| t.value)),
            start_density: self.start_density.unwrap_or(bulk.particle_density),
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            seed,
            settle: SettleCriteria::default(),
            fill_fraction: default_fill_fraction(self.material, f),
        })
    }
}

/// Runs the program: the body of `main`.
pub fn run_bulk_density_program(exp: &mut Experiment, cli: &BulkDensityCli) -> Result<Report> {
    let dim = exp
        .common()
        .dim_among(cli.material.dim(), &[cli.material.dim()])?;
    let p = cli.params(exp.fidelity(), exp.seed())?;
    match dim {
        2 => program::<D2>(exp, &p),
        _ => program::<D3>(exp, &p),
    }
}

fn program<D: LabDim>(exp: &mut Experiment, p: &BulkDensityParams) -> Result<Report> {
    let (inputs, resumed, progress) =
        start_protocol::<D, _, BulkDensityState<D>>(Some(exp), p, 200_000, "filling and settling")?;
    // the schedule counts the simulated time summed over the settlings
    let now = resumed.as_ref().map_or(0.0, |r| {
        r.protocol.simulated + r.time_s - r.protocol.settle.time
    });
    let resume = resumed.map(|r| (r.world, r.protocol));
    let mut checkpoints = exp.checkpoint_schedule(0.0, now);
    let (outcome, lab) =
        run_bulk_density_resumable::<D, _>(&p.material.bulk(), p, resume, |w, st| {
            let steps = st.steps + w.steps() - st.settle.steps;
            progress.set_position(steps);
            if checkpoints.due(st.simulated + w.time() - st.settle.time) {
                exp.save_checkpoint_at(w, &inputs, st, steps)?;
            }
            Ok(())
        })?;
    progress.finish();
    let bulk = p.material.bulk();
    let last = *outcome.last();
    let n: Vec<f64> = (1..=outcome.history.len()).map(|i| i as f64).collect();
    let pd: Vec<f64> = outcome.history.iter().map(|s| s.particle_density).collect();
    let bd: Vec<f64> = outcome.history.iter().map(|s| s.bulk_density).collect();
    let st: Vec<f64> = outcome.history.iter().map(|s| s.settle_time).collect();
    let ok: Vec<f64> = outcome
        .history
        .iter()
        .map(|s| s.settled as u8 as f64)
        .collect();
    exp.write_csv_columns(
        "iterations.csv",
        &[
            "iteration",
            "particle_density_kg_per_m3",
            "bulk_density_kg_per_m3",
            "settle_time_s",
            "settled",
        ],
        &[&n, &pd, &bd, &st, &ok],
    )?;
    let mut plot = LinePlot::new("Bulk density iteration", "iteration", "density (kg/m^3)")
        .series_xy("bulk (measured)", &n, &bd)
        .series_xy("particle", &n, &pd);
    if let Some(t) = p.target {
        plot = plot.series_xy("target bulk", &[1.0, n.len() as f64], &[t, t]);
    }
    exp.write_plot("iterations.png", &plot)?;
    picture::<D>(exp, &lab, &p.container)?;
    let mut series = VtkSeries::new(exp.out_dir(), "bulk_density")?;
    series.write_frame(lab.world.time(), &lab.world.particles, &lab.world.walls)?;
    for f in [
        "bulk_density.pvd",
        "bulk_density_000000.vtu",
        "bulk_density_walls.pvd",
        "bulk_density_walls_000000.vtp",
    ] {
        if exp.path(f).exists() {
            exp.record_file(f);
        }
    }

    let mut r = exp.report(D::N as u8);
    r.particles(outcome.particles)
        .stepping(outcome.steps, outcome.dt);
    r.simulated_s = outcome.simulated;
    r.metric("bulk_density_kg_per_m3", last.bulk_density)
        .metric("particle_density_kg_per_m3", last.particle_density)
        .metric("iterations", outcome.history.len() as f64)
        .metric("converged", outcome.converged as u8 as f64)
        .metric("solid_fraction", last.bulk_density / last.particle_density)
        .metric("clumps", outcome.clumps as f64)
        .metric("clumps_inside", outcome.clumps_inside as f64)
        .metric("container_volume_m3", outcome.volume)
        .metric_array("bulk_density_history_kg_per_m3", &bd)
        .metric_array("particle_density_history_kg_per_m3", &pd)
        .metric_array("settle_time_s", &st);
    for t in ["bulk_density_kg_per_m3", "particle_density_kg_per_m3"] {
        if let Some(t) = bulk.target(t) {
            r.add_reference(t.metric, t.value, t.source)?;
        }
    }
    r.parameter("material", p.material.as_str())
        .parameter_serialized("container_m", &p.container)?
        .parameter_serialized("target_bulk_density_kg_per_m3", &p.target)?
        .parameter("start_density_kg_per_m3", p.start_density)
        .parameter("tolerance", p.tolerance)
        .parameter("max_iterations", p.max_iterations as f64)
        .parameter("normal_stiffness_n_per_m", bulk.normal_stiffness)
        .parameter("shear_stiffness_n_per_m", bulk.shear_stiffness)
        .parameter("friction", bulk.friction)
        .parameter("steel_friction", bulk.steel_friction)
        .parameter("local_damping", bulk.local_damping)
        .parameter("depth_m", bulk.depth)
        .parameter("settle_speed_m_per_s", p.settle.speed)
        .parameter("settle_min_time_s", p.settle.min_time)
        .parameter("settle_max_time_s", p.settle.max_time)
        .parameter("fill_overfill_factor", 1.3);
    if let (None, Some(x)) = (p.target, p.fill_fraction) {
        r.parameter("fill_sized_for_solid_fraction", x);
    }
    Ok(r)
}

/// `container.png`: the settled fill, front view (3D: x-z), mm, with the rim drawn as a row of dots.
fn picture<D: LabDim>(exp: &mut Experiment, lab: &Lab<D>, c: &[f64]) -> Result<()> {
    let p = &lab.world.particles;
    let up = D::N - 1;
    let mut panel = CirclePanel {
        title: "settled fill (mm); grey dots: container".into(),
        ..Default::default()
    };
    for i in 0..p.len() {
        let x = D::to_3d(p.position[i]);
        let colour = if x[up] < c[up] { 0 } else { 1 };
        panel
            .circles
            .push((x.x * 1e3, x[up] * 1e3, p.radius[i] * 1e3, colour));
    }
    let (w, h) = (c[0] * 1e3, c[up] * 1e3);
    for k in 0..=40 {
        let f = k as f64 / 40.0;
        for (x, y) in [(0.0, f * h), (w, f * h), (f * w, 0.0), (f * w, h)] {
            panel.circles.push((x, y, 0.4, 5));
        }
    }
    panel.notes = vec![format!(
        "{} grains; blue: centre below the rim",
        lab.world.clumps().len()
    )];
    CirclePlot {
        panels: vec![panel],
        panel_size: (600, 700),
    }
    .write_png(exp.path("container.png"))?;
    exp.record_file("container.png");
    Ok(())
}
