//! The `oedometer` program: the confined compression test of Coetzee & Els 2009, section 3.4,
//! in 2D (corn) and 3D (gravel, `--material gravel`), one protocol generic over the dimension
//! ([`OedometerDim`]).
//!
//! 3D: the cylinder is a prism of [`CYLINDER_FACETS`] rigid mesh facets tangent to the circle
//! (radius exact at the facets' middles, 0.21 % large at their edges), the platen load is over
//! the polygon's area. Gravel at quick: a 150 mm cylinder, 60 mm specimen, 0.04 m/s
//! ([`OedometerParams::for_material`]). Table 3 gives no bulk density: the fill's mass is that of
//! a solid fraction of 0.6 ([`fill_bulk_density`]).
//!
//! ## Scene
//! A cylinder 250 mm in diameter (2D: a channel 250 mm wide) of steel walls (the material's
//! steel friction), filled with corn clumps of mass `778 kg/m^3 x 250 mm x 80 mm x depth`
//! ([`crate::lab_scene::fill_corn_local`]) settled under gravity: an 80 mm specimen. A steel top platen is then
//! driven at constant speed (displacement control, the lab's 2 mm/min sped up): down until the
//! platen stress reaches 80 kPa, up until it falls to 1 kPa ("back to near 0"), three times.
//! Displacement control, not a servo following a stress ramp, because it fixes the strain rate
//! and so the quasi-static check; the stress is the grains' load on the platen over
//! `width x depth`, averaged over each output interval (a platen travel of 0.01 mm).
//!
//! ## Measurement
//! Strain = platen travel since it first carried 1 kPa / the specimen height then. Confined
//! modulus of each loading branch (paper eq. 6): `E_c = (s80 - s10) / (e80 - e10)`, the strains
//! at 10 kPa and 80 kPa found by linear interpolation on the branch ([`confined_modulus`]);
//! `confined_modulus_pa` is the mean of the second and third cycles (the stable ones, as the
//! paper). Quasi-static check: `I = (v / h) d sqrt(rho_p / 10 kPa)` with `d` = 8 mm.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result, ResultExt};
use crate::experiment::{start_protocol, CheckpointSchedule, Experiment};
use crate::lab::unit;
use crate::lab_scene::{
    fill_bulk_density, fill_local, grain_width, lab_world, FillOutcome, LabWorld, SceneDim,
};
use crate::materials::BulkMaterial;
use crate::output::LinePlot;
use crate::report::Report;
use crate::validate::parse_positive;
use dem::dem_clump::generate::Container;
use dem::dem_walls::{MeshGeometry, MeshWall};
use dem::prelude::*;
use dem_core::{DVec2, DVec3};
use std::sync::Arc;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "oedometer";

/// The stresses of eq. 6, Pa: 10 kPa and 80 kPa.
pub const MODULUS_STRESSES: (f64, f64) = (10e3, 80e3);

/// Largest overlap allowed, as a fraction of the smaller radius: 0.9. At 80 kPa over a 1 m
/// depth (2D) the contact forces are several hundred N: grain-grain contacts of 450 kN/m (a
/// particle stiffness of 900 kN/m) overlap by a third to a half of the 2.5 mm tip disc's radius,
/// so the world's default stop at 0.5 would end the test at the first peak; at corn's 450 kN/m
/// per particle (225 kN/m contacts) even 0.9 is passed (2.3 mm measured) and the run stops.
pub const MAX_OVERLAP: f64 = 0.9;

/// Unloading stops at this platen stress, Pa.
pub const UNLOAD_STRESS: f64 = 1e3;

/// The corn particle stiffness `k_n = k_s` the program uses when `--stiffness-n-per-m` is not
/// given, N/m: 4.6e6, the stiffness our calibration found for the measured 1.60 MPa at standard
/// fidelity (`calibrate --fidelity standard`, README, Table 1 section: 4.60e6 +- 0.13e6 N/m).
/// Table 1's 450 kN/m ([`crate::materials::BulkMaterial::corn`]) is `--stiffness-n-per-m 4.5e5`:
/// at it our 1 m deep 2D specimen cannot carry 80 kPa (a grain-grain overlap passes
/// [`MAX_OVERLAP`] x the tip disc's radius at the first peak and the run exits 1), so the default
/// is the stiffness at which the test finishes and reproduces the measured modulus. Gravel keeps
/// its material's stiffness (Table 3 gives no modulus to calibrate against).
pub const CORN_CALIBRATED_STIFFNESS: f64 = 4.6e6;

/// The flags of `oedometer`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "oedometer",
    version,
    about = "Confined compression test (Coetzee & Els 2009, section 3.4)",
    after_help = "Checkpoints: --checkpoint-every S saves the loading and unloading cycles every S s of simulated time; --resume FILE continues them with the same bits. The fill is not checkpointed (a kill there restarts the run)."
)]
pub struct OedometerCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// The bulk material (corn: 2D).
    #[arg(long, default_value = "corn", value_parser = ["corn", "gravel"])]
    pub material: String,
    /// Cylinder diameter (2D: width), m [default: 0.25; gravel at quick 0.15].
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub width: Option<f64>,
    /// Specimen height, m [default: 0.08; gravel at quick 0.06].
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub height: Option<f64>,
    /// Peak stress of each cycle, Pa.
    #[arg(long, value_name = "PA", default_value_t = 80e3, value_parser = parse_positive)]
    pub peak_stress_pa: f64,
    /// Load-unload cycles.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = crate::validate::parse_count)]
    pub cycles: usize,
    /// Platen speed, m/s [default: 0.02 quick (gravel 0.04), 0.01 standard, 0.005 paper].
    #[arg(long, value_name = "M_PER_S", value_parser = parse_positive)]
    pub speed: Option<f64>,
    /// PFC particle stiffness k_n = k_s, N/m [default: corn 4.6e6, our calibration at standard
    /// fidelity (Table 1's 450 kN/m, `--stiffness-n-per-m 4.5e5`, cannot carry 80 kPa in our 1 m
    /// deep 2D specimen: the run stops on a runaway overlap); gravel its material's 1.75e5]: a
    /// grain-grain contact has half of it, a grain-wall contact all of it.
    #[arg(long, value_name = "N_PER_M", value_parser = parse_positive)]
    pub stiffness_n_per_m: Option<f64>,
}

/// The confined modulus of one loading branch (paper eq. 6), Pa: `(s_hi - s_lo) / (e_hi - e_lo)`
/// with `e_lo`, `e_hi` the strains where the stress first reaches `s_lo` and `s_hi`, by linear
/// interpolation between samples. `None` if the branch does not reach `s_hi` or the strains do
/// not increase.
pub fn confined_modulus(strain: &[f64], stress: &[f64], s_lo: f64, s_hi: f64) -> Option<f64> {
    let at = |s: f64| -> Option<f64> {
        let n = strain.len().min(stress.len());
        if n > 0 && stress[0] >= s {
            return Some(strain[0]);
        }
        (1..n).find(|&i| stress[i] >= s).map(|i| {
            let (s0, s1) = (stress[i - 1], stress[i]);
            let f = if s1 > s0 { (s - s0) / (s1 - s0) } else { 1.0 };
            strain[i - 1] + f * (strain[i] - strain[i - 1])
        })
    };
    let (e_lo, e_hi) = (at(s_lo)?, at(s_hi)?);
    (e_hi > e_lo).then(|| (s_hi - s_lo) / (e_hi - e_lo))
}

fn platen_y<D: Dim>(w: &LabWorld<D>, i: usize) -> f64 {
    match w.walls[i].shape {
        WallShape::Plane { point, .. } => point.get(D::N - 1),
        WallShape::Segment { a, .. } => a.get(D::N - 1),
    }
}

/// Facets around the 3D cylinder: 48. The facets are tangent to the 250 mm circle (the
/// polygon's inscribed radius is the cylinder's), so the radius is exact at each facet's middle
/// and `1 / cos(pi / 48) - 1` = 0.21 % (0.27 mm at 125 mm) too large at its edges; the polygon's
/// area, the platen's, is `48 tan(pi / 48) / pi` = 1.0014 x the circle's.
pub const CYLINDER_FACETS: u32 = 48;

/// The vessel of the test: its floor (an index into `World::walls`), the loaded area (m^2) and
/// where the loose sample is placed.
pub struct Vessel<D: Dim> {
    /// Index of the floor in `World::walls`.
    pub floor: usize,
    /// Loaded (platen) area, m^2 (2D: width x depth).
    pub area: f64,
    /// Where the loose fill is generated.
    pub container: Container<D>,
}

/// A dimension of the confined compression test: its vessel.
pub trait OedometerDim: SceneDim {
    /// Adds the floor (the plane through the origin, normal "up") and the side walls of `wall`
    /// material for a vessel `width` across filled loose to `loose` (m): 2D, two planes `width`
    /// apart (x in `[0, width]`); 3D, a cylinder of [`CYLINDER_FACETS`] rigid mesh facets
    /// around the z axis, inscribed radius `width / 2`.
    fn vessel(
        w: &mut LabWorld<Self>,
        width: f64,
        depth: f64,
        loose: f64,
        wall: MaterialId,
    ) -> Result<Vessel<Self>>;
}

fn floor_plane<D: Dim>(w: &mut LabWorld<D>, wall: MaterialId) -> Result<usize> {
    let up = unit::<D>(D::N - 1);
    let s = WallShape::plane(up * 0.0, up).run_failed("cylinder wall")?;
    w.add_wall(Wall::new(s, wall)).run_failed("cylinder wall")
}

impl OedometerDim for D2 {
    fn vessel(
        w: &mut LabWorld<D2>,
        width: f64,
        depth: f64,
        loose: f64,
        wall: MaterialId,
    ) -> Result<Vessel<D2>> {
        let floor = floor_plane(w, wall)?;
        for (p, n) in [(DVec2::ZERO, DVec2::X), (DVec2::new(width, 0.0), -DVec2::X)] {
            let s = WallShape::plane(p, n).run_failed("cylinder wall")?;
            w.add_wall(Wall::new(s, wall)).run_failed("cylinder wall")?;
        }
        Ok(Vessel {
            floor,
            area: width * depth,
            container: Container::Box {
                min: DVec2::ZERO,
                max: DVec2::new(width, loose),
            },
        })
    }
}

/// The side of a right prism of `n` facets around the z axis with inscribed radius `r`, from
/// z = 0 to `height` (m): `2 n` triangles.
pub fn cylinder_mesh(r: f64, height: f64, n: u32) -> Result<MeshGeometry> {
    let rv = r / (std::f64::consts::PI / n as f64).cos();
    let mut v = Vec::new();
    for k in 0..n {
        let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        v.push(DVec3::new(rv * a.cos(), rv * a.sin(), 0.0));
        v.push(DVec3::new(rv * a.cos(), rv * a.sin(), height));
    }
    let mut t = Vec::new();
    for k in 0..n {
        let (a0, a1) = (2 * k, 2 * k + 1);
        let (b0, b1) = (2 * ((k + 1) % n), 2 * ((k + 1) % n) + 1);
        t.push([a0, b0, b1]);
        t.push([a0, b1, a1]);
    }
    MeshGeometry::triangles(v, t).impossible("cylinder mesh")
}

impl OedometerDim for D3 {
    fn vessel(
        w: &mut LabWorld<D3>,
        width: f64,
        _depth: f64,
        loose: f64,
        wall: MaterialId,
    ) -> Result<Vessel<D3>> {
        let floor = floor_plane(w, wall)?;
        let r = 0.5 * width;
        let n = CYLINDER_FACETS;
        let mesh = cylinder_mesh(r, loose + 0.1 * width, n)?;
        let m = MeshWall::<D3>::new(Arc::new(mesh), wall)
            .impossible("cylinder wall")?
            .rigid();
        w.add_mesh_wall(m).run_failed("cylinder wall")?;
        Ok(Vessel {
            floor,
            area: n as f64 * r * r * (std::f64::consts::PI / n as f64).tan(),
            container: Container::Cylinder {
                base: DVec3::ZERO,
                radius: r,
                height: loose,
            },
        })
    }
}

/// The inputs of one confined compression test (besides the material and the seed).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct OedometerParams {
    /// Cylinder diameter (2D: width), m.
    pub width: f64,
    /// Specimen height, m.
    pub height: f64,
    /// Peak stress of each cycle, Pa (at least 80 kPa).
    pub peak_stress: f64,
    /// Load-unload cycles.
    pub cycles: usize,
    /// Platen speed, m/s.
    pub speed: f64,
}

impl OedometerParams {
    /// The program's defaults at fidelity `f`: 250 x 80 mm, 80 kPa, three cycles, platen speed
    /// 0.02 m/s quick, 0.01 standard, 0.005 paper.
    pub fn for_fidelity(f: crate::Fidelity) -> Self {
        Self {
            width: 0.25,
            height: 0.08,
            peak_stress: 80e3,
            cycles: 3,
            speed: f.choose(0.02, 0.01, 0.005),
        }
    }

    /// The defaults for `material` at fidelity `f`: [`OedometerParams::for_fidelity`], except
    /// for gravel (3D) at quick: a 150 mm cylinder, 60 mm specimen (about eight 19 mm grains
    /// across and three high; a 125 mm cylinder refuses the loose placement of the largest
    /// grains for some seeds) and a platen speed of 0.04 m/s (inertial number about 3e-3), to
    /// come near the quick budget (the 250 mm cylinder took 183 s for its fill alone).
    pub fn for_material(f: crate::Fidelity, material: &BulkMaterial) -> Self {
        let mut p = Self::for_fidelity(f);
        if material.dim == 3 && f == crate::Fidelity::Quick {
            (p.width, p.height, p.speed) = (0.15, 0.06, 0.04);
        }
        p
    }
}

/// The state of the loading loop: what a checkpoint holds beside the world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Loading {
    fill: FillOutcome,
    /// The time step, s.
    dt: f64,
    /// Platen height at the start of loading, m.
    y_start: f64,
    /// Time loading started, s (the origin of the checkpoint schedule).
    t0: f64,
    rows: Vec<OedometerRow>,
    cycle: usize,
    loading: bool,
    /// Platen and floor force summed over the current sample, N.
    acc: f64,
    acc_floor: f64,
    /// Steps in the current sample.
    k: u64,
    /// Steps of loading so far.
    steps: u64,
    peak_travel: Vec<f64>,
    floor_ratio: Vec<f64>,
}

/// One output sample of the test.
#[derive(Copy, Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OedometerRow {
    /// Simulated time, s.
    pub time: f64,
    /// Platen travel since its start, m (down positive).
    pub travel: f64,
    /// Platen stress, Pa (compression positive).
    pub stress: f64,
    /// Cycle, from 1.
    pub cycle: usize,
    /// Loading (true) or unloading.
    pub loading: bool,
}

/// What one confined compression test measured.
#[derive(Clone, Debug, PartialEq)]
pub struct OedometerOutcome {
    /// Confined modulus, Pa: mean of the cycles after the first (eq. 6).
    pub confined_modulus: f64,
    /// The modulus of each cycle, Pa (NaN where a branch gave none).
    pub per_cycle: Vec<f64>,
    /// Every output sample.
    pub rows: Vec<OedometerRow>,
    /// Strain of each sample (zero where the platen first carried 1 kPa).
    pub strain: Vec<f64>,
    /// Index of the first sample at 1 kPa.
    pub first: usize,
    /// Platen travel at that sample, m.
    pub travel0: f64,
    /// Specimen height then, m.
    pub specimen_height: f64,
    /// Platen travel at each peak, m, from the start.
    pub peak_travel: Vec<f64>,
    /// Floor load over platen load at each peak.
    pub floor_ratio: Vec<f64>,
    /// The fill.
    pub fill: FillOutcome,
    /// Particles in the world.
    pub particles: usize,
    /// Steps, fill included.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Wall time of the test, s.
    pub wall_seconds: f64,
}

/// Runs one confined compression test of `material` with inputs `p` and fill seed `seed`: the
/// library primitive the program and the calibration share, in the material's dimension (corn
/// 2D, gravel 3D: [`OedometerDim::vessel`]). With `exp`, progress is drawn and
/// `--checkpoint-every` / `--resume` honoured (checkpoints while loading hold the world and the
/// loading loop's state, keyed by the common flags, `material` and `p`); without, the test runs
/// silently and neither is done.
pub fn oedometer_test(
    material: &BulkMaterial,
    p: &OedometerParams,
    seed: u64,
    exp: Option<&mut Experiment>,
) -> Result<OedometerOutcome> {
    let clock = std::time::Instant::now();
    if p.peak_stress < MODULUS_STRESSES.1 {
        return Err(ExperimentError::bad_flag(
            "--peak-stress-pa",
            p.peak_stress,
            "must be at least 80 kPa (eq. 6 needs the 80 kPa point)",
        ));
    }
    match material.dim {
        3 => oedometer_in::<D3>(material, p, seed, exp, clock),
        _ => oedometer_in::<D2>(material, p, seed, exp, clock),
    }
}

fn oedometer_in<D: OedometerDim>(
    material: &BulkMaterial,
    p: &OedometerParams,
    seed: u64,
    mut exp: Option<&mut Experiment>,
    clock: std::time::Instant,
) -> Result<OedometerOutcome> {
    let v = p.speed;
    let (wd, ht) = (p.width, p.height);
    let (mut w, mats) = lab_world::<D>(material, 0.2, MAX_OVERLAP)?;
    let vessel = D::vessel(&mut w, wd, material.depth, D::LOOSE_FACTOR * ht, mats.steel)?;
    let (floor, area) = (vessel.floor, vessel.area);
    let up = D::N - 1;
    let down = unit::<D>(up) * -1.0;
    let bulk = fill_bulk_density(material);
    let (inputs, resumed, progress) =
        start_protocol::<D, _, Loading>(exp.as_deref(), &(material, p), 1, "filling")?;
    let fill = match &resumed {
        Some(r) => r.protocol.fill,
        None => fill_local(
            &mut w,
            mats.grain,
            material,
            &vessel.container,
            bulk * area * ht,
            seed,
            D::FILL_MAX_TIME,
        )?,
    };
    if resumed.is_none() && exp.is_some() {
        crate::lab_scene::warn_unsettled_fill("oedometer", &w, &fill, D::FILL_MAX_TIME);
    }
    let dt = match &resumed {
        Some(r) => r.protocol.dt,
        None => w.dt().run_failed("time step")?,
    };
    let platen = w
        .add_wall(Wall::new(
            WallShape::plane(down * -(fill.top + 0.5e-3), down).run_failed("platen")?,
            mats.steel,
        ))
        .run_failed("platen")?;
    let every = (1e-5 / (v * dt)).ceil().max(1.0) as u64;
    // an upper bound of the steps: 30 % strain per leg
    let max_steps = ((0.3 * ht * 2.0 * p.cycles as f64 + fill.top) / (v * dt)).ceil() as u64;
    progress.set_total(max_steps);
    progress.set_message("compressing");
    let mut st = match resumed {
        Some(r) => {
            // the scene as built (materials, walls), the state of the checkpoint
            w.restore(r.world).run_failed("--resume")?;
            r.protocol
        }
        None => {
            w.walls[platen].velocity = down * v;
            Loading {
                fill,
                dt,
                y_start: platen_y(&w, platen),
                t0: w.time(),
                rows: Vec::new(),
                cycle: 0,
                loading: true,
                acc: 0.0,
                acc_floor: 0.0,
                k: 0,
                steps: 0,
                peak_travel: Vec::new(),
                floor_ratio: Vec::new(),
            }
        }
    };
    let every_s = exp.as_deref().and_then(|e| e.common().checkpoint_every);
    let mut checkpoints = CheckpointSchedule::new(every_s, st.t0, w.time());
    let y_start = st.y_start;
    while st.cycle < p.cycles {
        let failed = if st.steps >= max_steps {
            Err(ExperimentError::run_failed(format!(
                "no 80 kPa after {} steps (cycle {}, {})",
                st.steps,
                st.cycle + 1,
                if st.loading { "loading" } else { "unloading" }
            )))
        } else {
            w.step().run_failed("compression")
        };
        if let Err(e) = failed {
            // a failed run keeps the samples recorded so far
            if let Some(exp) = exp.as_deref_mut() {
                let (_, travel0, _, strain) = strain_of(&st.rows, y_start);
                write_stress_strain(exp, &st.rows, travel0, &strain)?;
            }
            return Err(e);
        }
        st.steps += 1;
        st.acc += w.walls[platen].force.get(up);
        st.acc_floor -= w.walls[floor].force.get(up);
        st.k += 1;
        if st.k == every {
            let s = st.acc / st.k as f64 / area;
            st.rows.push(OedometerRow {
                time: w.time(),
                travel: y_start - platen_y(&w, platen),
                stress: s,
                cycle: st.cycle + 1,
                loading: st.loading,
            });
            if st.loading && s >= p.peak_stress {
                st.loading = false;
                st.peak_travel.push(y_start - platen_y(&w, platen));
                st.floor_ratio.push(st.acc_floor / st.acc);
                w.walls[platen].velocity = down * -v;
            } else if !st.loading && s <= UNLOAD_STRESS {
                st.loading = true;
                st.cycle += 1;
                w.walls[platen].velocity = down * v;
            }
            (st.acc, st.acc_floor, st.k) = (0.0, 0.0, 0);
            progress.set_position(st.steps);
        }
        if let (true, Some(exp)) = (checkpoints.due(w.time()), exp.as_deref_mut()) {
            exp.save_checkpoint(&mut w, &inputs, &st)?;
        }
    }
    let Loading {
        rows,
        peak_travel,
        floor_ratio,
        ..
    } = st;
    progress.finish();
    let (first, travel0, h0, strain) = strain_of(&rows, y_start);
    let stress: Vec<f64> = rows.iter().map(|r| r.stress).collect();
    let mut per_cycle = Vec::new();
    for c in 1..=p.cycles {
        let idx: Vec<usize> = (0..rows.len())
            .filter(|&i| rows[i].cycle == c && rows[i].loading && i >= first)
            .collect();
        let e: Vec<f64> = idx.iter().map(|&i| strain[i]).collect();
        let s: Vec<f64> = idx.iter().map(|&i| stress[i]).collect();
        per_cycle.push(
            confined_modulus(&e, &s, MODULUS_STRESSES.0, MODULUS_STRESSES.1).unwrap_or(f64::NAN),
        );
    }
    let stable: Vec<f64> = per_cycle.iter().skip(1).copied().collect();
    let ec = if stable.is_empty() {
        per_cycle[0]
    } else {
        stable.iter().sum::<f64>() / stable.len() as f64
    };
    Ok(OedometerOutcome {
        confined_modulus: ec,
        per_cycle,
        rows,
        strain,
        first,
        travel0,
        specimen_height: h0,
        peak_travel,
        floor_ratio,
        fill,
        particles: w.particles.len(),
        steps: w.steps(),
        dt,
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The strain of each sample of `rows` (platen at `y_start` when loading started, m): zero where the
/// platen first carried [`UNLOAD_STRESS`] (the first sample if none did). Returns that sample's index,
/// its travel (m), the specimen height then (m) and the strains.
fn strain_of(rows: &[OedometerRow], y_start: f64) -> (usize, f64, f64, Vec<f64>) {
    let first = rows
        .iter()
        .position(|r| r.stress >= UNLOAD_STRESS)
        .unwrap_or(0);
    let travel0 = rows.get(first).map_or(0.0, |r| r.travel);
    let h0 = y_start - travel0;
    let strain = rows.iter().map(|r| (r.travel - travel0) / h0).collect();
    (first, travel0, h0, strain)
}

/// `stress_strain.csv`: one row per sample (time, displacement from the zero-strain sample, strain,
/// stress, cycle, loading), written at the end of a run and, with the samples so far, when it fails.
fn write_stress_strain(
    exp: &mut Experiment,
    rows: &[OedometerRow],
    travel0: f64,
    strain: &[f64],
) -> Result<()> {
    let cols: [Vec<f64>; 6] = [
        rows.iter().map(|r| r.time).collect(),
        rows.iter().map(|r| r.travel - travel0).collect(),
        strain.to_vec(),
        rows.iter().map(|r| r.stress).collect(),
        rows.iter().map(|r| r.cycle as f64).collect(),
        rows.iter()
            .map(|r| if r.loading { 1.0 } else { 0.0 })
            .collect(),
    ];
    exp.write_csv_columns(
        "stress_strain.csv",
        &[
            "time_s",
            "displacement_m",
            "strain",
            "stress_pa",
            "cycle",
            "loading",
        ],
        &[&cols[0], &cols[1], &cols[2], &cols[3], &cols[4], &cols[5]],
    )?;
    Ok(())
}

/// Runs the program: the body of `main`.
pub fn run_oedometer(exp: &mut Experiment, cli: &OedometerCli) -> Result<Report> {
    let fid = exp.fidelity();
    let mut material = BulkMaterial::by_name(&cli.material)
        .ok_or_else(|| ExperimentError::bad_flag("--material", &cli.material, "corn or gravel"))?;
    let table_stiffness = material.normal_stiffness;
    let (k, stiffness_source) = match (cli.stiffness_n_per_m, material.name) {
        (Some(k), _) => (k, "--stiffness-n-per-m"),
        (None, "corn") => (
            CORN_CALIBRATED_STIFFNESS,
            "our calibration at standard fidelity (Table 1's 4.5e5 N/m cannot carry 80 kPa here)",
        ),
        (None, _) => (material.normal_stiffness, "the material's"),
    };
    (material.normal_stiffness, material.shear_stiffness) = (k, k);
    let dim = material.dim as u8;
    exp.common().dim_among(dim, &[dim])?;
    let d = OedometerParams::for_material(fid, &material);
    let p = OedometerParams {
        width: cli.width.unwrap_or(d.width),
        height: cli.height.unwrap_or(d.height),
        peak_stress: cli.peak_stress_pa,
        cycles: cli.cycles,
        speed: cli.speed.unwrap_or(d.speed),
    };
    let (v, wd, ht) = (p.speed, p.width, p.height);
    let bulk = fill_bulk_density(&material);
    let seed = exp.seed();
    let o = oedometer_test(&material, &p, seed, Some(exp))?;
    let (rows, strain, first, travel0) = (&o.rows, &o.strain, o.first, o.travel0);
    let stress: Vec<f64> = rows.iter().map(|r| r.stress).collect();
    let (ec, per_cycle, fill, h0) = (o.confined_modulus, &o.per_cycle, o.fill, o.specimen_height);
    write_stress_strain(exp, rows, travel0, strain)?;
    let mut plot = LinePlot::new(
        format!(
            "Confined compression, {}: E_c = {:.3} MPa (cycles 2-3)",
            material.name,
            ec * 1e-6
        ),
        "strain (%)",
        "stress (kPa)",
    );
    for c in 1..=cli.cycles {
        let pts: Vec<(f64, f64)> = (first..rows.len())
            .filter(|&i| rows[i].cycle == c)
            .map(|i| (strain[i] * 100.0, stress[i] * 1e-3))
            .collect();
        plot = plot.series(format!("cycle {c}"), pts);
    }
    exp.write_plot("stress_strain.png", &plot)?;
    let mut r = exp.report(dim);
    r.particles(o.particles).stepping(o.steps, o.dt);
    r.metric("confined_modulus_pa", ec)
        .metric_array("confined_modulus_per_cycle_pa", per_cycle)
        .metric_array(
            "peak_displacement_m",
            &o.peak_travel
                .iter()
                .map(|p| p - travel0)
                .collect::<Vec<_>>(),
        )
        .metric_array("floor_to_platen_load_ratio", &o.floor_ratio)
        .metric("specimen_height_m", h0)
        .metric(
            "inertial_number",
            v / h0
                * grain_width(&material)
                * (material.particle_density / MODULUS_STRESSES.0).sqrt(),
        )
        .metric("speed_up_factor", v / (2e-3 / 60.0))
        .metric("fill_clumps", fill.clumps as f64)
        .metric("fill_mass_kg", fill.mass)
        .metric("fill_time_s", fill.time)
        .metric("fill_settled", fill.settled as u8 as f64)
        .metric_array("stress_pa", &stress)
        .metric_array("strain", strain);
    if material.name == "corn" {
        r.add_reference(
            "confined_modulus_pa",
            1.60e6,
            "Coetzee & Els 2009, Table 1, measured",
        )?;
        r.add_reference(
            "confined_modulus_pa",
            1.52e6,
            "Coetzee & Els 2009, Table 1, DEM (k = 450 kN/m, mu = 0.12)",
        )?;
    }
    r.parameter("material", material.name)
        .parameter("width_m", wd)
        .parameter("height_m", ht)
        .parameter("depth_m", if dim == 2 { material.depth } else { 0.0 })
        .parameter(
            "cylinder_facets",
            if dim == 3 {
                CYLINDER_FACETS as f64
            } else {
                0.0
            },
        )
        .parameter("peak_stress_pa", cli.peak_stress_pa)
        .parameter("unload_stress_pa", UNLOAD_STRESS)
        .parameter("cycles", cli.cycles as f64)
        .parameter("platen_speed_m_per_s", v)
        .parameter("particle_density_kg_per_m3", material.particle_density)
        .parameter("stiffness_n_per_m", material.normal_stiffness)
        .parameter("stiffness_source", stiffness_source)
        .parameter("material_table_stiffness_n_per_m", table_stiffness)
        .parameter("friction", material.friction)
        .parameter("wall_friction_steel", material.steel_friction)
        .parameter("local_damping", material.local_damping)
        .parameter("fill_bulk_density_kg_per_m3", bulk)
        .parameter("safety_factor", 0.2)
        .parameter("max_overlap_fraction", MAX_OVERLAP);
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic loading branch, stress = 1.5 MPa x strain + 20 MPa x strain^2 sampled every 1e-4:
    /// eq. 6 gives the chord slope between 10 and 80 kPa, computed here from the exact inverse
    /// strains e(s) = (-1.5e6 + sqrt(1.5e6^2 + 8e7 s)) / 4e7 (relative 1e-3: linear
    /// interpolation of a curve whose curvature changes the strain at a point by < 1e-9); a
    /// linear branch gives its slope (1e-9); a branch that never reaches 80 kPa gives none.
    #[test]
    fn confined_modulus_is_the_chord_between_10_and_80_kpa() {
        let e: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-4).collect();
        let s: Vec<f64> = e.iter().map(|x| 1.5e6 * x + 2e7 * x * x).collect();
        let inv = |s: f64| (-1.5e6 + (1.5e6f64.powi(2) + 8e7 * s).sqrt()) / 4e7;
        let exact = 70e3 / (inv(80e3) - inv(10e3));
        let got = confined_modulus(&e, &s, 10e3, 80e3).unwrap();
        assert!((got / exact - 1.0).abs() < 1e-3, "{got} vs {exact}");
        let lin: Vec<f64> = e.iter().map(|x| 1.6e6 * x).collect();
        let got = confined_modulus(&e, &lin, 10e3, 80e3).unwrap();
        assert!((got / 1.6e6 - 1.0).abs() < 1e-9, "{got}");
        let short: Vec<f64> = e.iter().map(|x| 1e5 * x).collect();
        assert!(confined_modulus(&e, &short, 10e3, 80e3).is_none());
    }
}
