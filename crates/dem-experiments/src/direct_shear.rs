//! The `direct_shear` program: the shear box of Coetzee & Els 2009, section 3.3, in 2D (corn)
//! and 3D (gravel, `--material gravel`), one protocol generic over the dimension ([`ShearDim`]).
//!
//! 3D: the box is `L x L` in plan (paper 375 x 375 mm; quick 187.5 mm, about ten 19 mm grains
//! across, sheared at 0.03 m/s: [`ShearParams::for_material`]), its side walls bounded mesh rectangles so that the upper frame's act only on the
//! upper half ([`ShearDim::build_box`]); the shear stress is over `L x L`. The paper did not shear
//! its gravel (its box was too small for the rock; it took the angle of repose as the indication
//! of the internal friction angle), so there is no gravel reference.
//!
//! ## Scene
//! A box `L` long (paper: 375 mm) and about `H` high (175 mm) in two halves of `H / 2`, of steel
//! (the material's steel friction against its walls). The lower half (floor and two side walls)
//! is fixed; the upper half (two side walls, and a flange under its trailing side that covers
//! the lower half's material as the box moves) moves along +x at constant speed `v`; a fixed
//! flange on the lower half's leading rim carries the upper half's grains that pass beyond it.
//! The grains (corn clumps, [`crate::lab_scene::fill_corn_local`], of mass `778 kg/m^3 x L x H x depth`) settle
//! under gravity; then a frictionless top platen, a PFC servo wall ([`ServoTarget::Stress`]),
//! consolidates them to the normal stress `sigma` and holds it while the upper half moves.
//! With `--against steel|glass` the lower half is a flat plate of that material at the shear
//! plane (the paper: "replacing the lower part of the shearbox with a steel/glass sheet") and
//! only the upper half is filled.
//!
//! The grains fill and settle with the material's own friction (the programs, Table 1). A library
//! caller may fill at another particle friction and set the material's before the consolidation
//! ([`ShearParams::fill_friction`], PFC's "fill, then set the friction for the test"): filled
//! frictionless, a seed's packing is the same for every friction tested, which a calibration of the
//! friction needs to compare trial values on the same packings (`calibrate_cli.rs`,
//! `synthetic_truth_recovers_the_particle_friction`). A frictionless fill is denser: at mu = 0.2
//! (187.5 mm box, seeds 1..8) it raises the median angle from 25.4 to 29.6 deg.
//!
//! ## Measurement
//! Shear force: the x component of the grains' load on the upper half's walls, sign reversed
//! (the force that drives the upper half), averaged over each output interval; shear stress
//! `tau = F / (L depth)`; strain = displacement / L. Friction angle (the paper's definition):
//! `atan(mean tau between 2.1 % and 4.8 % strain / sigma)` with `sigma` the applied normal
//! stress ([`friction_angle_deg`]).
//!
//! Quasi-static check: inertial number `I = gamma_dot d sqrt(rho_p / sigma)` with the shear rate
//! of a shear band ten grain widths thick, `gamma_dot = v / (10 d)`, `d` = 8 mm (corn width).
//! The lab sheared at about 1 mm/min; the simulation is sped up by `v / (1 mm/min)`, reported.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result, ResultExt};
use crate::experiment::{start_protocol, CheckpointSchedule, Experiment};
use crate::lab::unit;
use crate::lab_scene::{
    fill_bulk_density, fill_local, grain_width, lab_world, set_grain_friction, window_mean,
    CornWorld, FillOutcome, LabWorld, SceneDim,
};
use crate::materials::BulkMaterial;
use crate::output::LinePlot;
use crate::report::Report;
use crate::validate::parse_positive;
use dem::dem_clump::generate::Container;
use dem::dem_walls::bucket::rectangle_mesh;
use dem::dem_walls::MeshWall;
use dem::prelude::*;
use dem::{Servo, ServoTarget, WallRef};
use dem_core::{DVec2, DVec3};
use std::sync::Arc;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "direct_shear";

/// Strain window of the friction angle (Coetzee & Els 2009, section 3.3: 2.1 % to 4.8 %).
pub const STRAIN_WINDOW: (f64, f64) = (0.021, 0.048);

/// What the lower half of the box is.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Against {
    /// The material itself (internal friction angle).
    Material,
    /// A steel plate (material-steel friction angle).
    Steel,
    /// A glass plate (material-glass friction angle).
    Glass,
}

impl Against {
    /// `material`, `steel` or `glass`.
    pub fn as_str(self) -> &'static str {
        match self {
            Against::Material => "material",
            Against::Steel => "steel",
            Against::Glass => "glass",
        }
    }
}

/// The flags of `direct_shear`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "direct_shear",
    version,
    about = "Direct shear box (Coetzee & Els 2009, section 3.3)",
    after_help = "Checkpoints: --checkpoint-every S saves the shear phase every S s of simulated time; --resume FILE continues it with the same bits. The fill and consolidation are not checkpointed (a kill there restarts the run)."
)]
pub struct DirectShearCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Normal stress held by the top platen, Pa (Figure 3: 2 kPa).
    #[arg(long, value_name = "PA", default_value_t = 2000.0, value_parser = parse_positive)]
    pub normal_stress_pa: f64,
    /// What the lower half is.
    #[arg(long, value_enum, default_value_t = Against::Material)]
    pub against: Against,
    /// The bulk material (corn: 2D).
    #[arg(long, default_value = "corn", value_parser = ["corn", "gravel"])]
    pub material: String,
    /// Box length, m [default: 0.1875 quick, 0.375 standard and paper]; the height is 0.467 x.
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub length: Option<f64>,
    /// Shear speed of the upper half, m/s [default: 0.01 quick (gravel 0.03), 0.005 standard,
    /// 0.0025 paper].
    #[arg(long, value_name = "M_PER_S", value_parser = parse_positive)]
    pub speed: Option<f64>,
    /// PFC particle stiffness k_n = k_s, N/m [default: the material's, corn 450 kN/m]: a
    /// grain-grain contact has half of it, a grain-wall contact all of it.
    #[arg(long, value_name = "N_PER_M", value_parser = parse_positive)]
    pub stiffness_n_per_m: Option<f64>,
}

/// Friction angle (deg) from a shear curve: `atan(mean tau over the strain window / sigma)`,
/// strain = `displacement / length`, the window [`STRAIN_WINDOW`]. `None` when no sample lies
/// in the window.
pub fn friction_angle_deg(
    displacement: &[f64],
    tau: &[f64],
    length: f64,
    sigma: f64,
) -> Option<f64> {
    let strain: Vec<f64> = displacement.iter().map(|u| u / length).collect();
    window_mean(&strain, tau, STRAIN_WINDOW.0, STRAIN_WINDOW.1)
        .map(|t| (t / sigma).atan().to_degrees())
}

/// The walls of the box: the upper frame's (moved together) and the plate (against steel or glass).
pub struct BoxWalls {
    /// The walls of the upper half, moved along +x while shearing.
    pub upper: Vec<WallRef>,
    /// The plate at the shear plane (with `--against steel|glass`).
    pub plate: Option<WallRef>,
}

fn seg(w: &mut CornWorld, a: DVec2, b: DVec2, m: MaterialId) -> Result<WallRef> {
    let s = WallShape::segment(a, b).run_failed("box wall")?;
    Ok(WallRef::Plain(
        w.add_wall(Wall::new(s, m)).run_failed("box wall")?,
    ))
}

/// The box's dimensions, m: length `l` (3D: also its width, along y), height of the lower half
/// `h`, top of the side walls `top`, and the extension `ext` of the shear-plane walls beyond each
/// side.
#[derive(Copy, Clone, Debug)]
pub struct BoxGeometry {
    /// Length along the shear (x), m; 3D: the width along y too.
    pub l: f64,
    /// Height of the lower half, m.
    pub h: f64,
    /// Top of the side walls, m.
    pub top: f64,
    /// How far the shear-plane walls reach beyond the box, m.
    pub ext: f64,
}

/// A dimension of the shear box (x along the shear, "up" the last axis).
pub trait ShearDim: SceneDim {
    /// Adds the walls of the box (see the module docs) of `steel`, the plate of `plate` material.
    fn build_box(
        w: &mut LabWorld<Self>,
        g: &BoxGeometry,
        against: Against,
        steel: MaterialId,
        plate: MaterialId,
    ) -> Result<BoxWalls>;
    /// The box's cross-section, m^2: 2D `l x depth`, 3D `l x l`.
    fn area(l: f64, depth: f64) -> f64;
    /// Where the loose fill is placed: over the box's footprint, heights `y0..y0 + loose`.
    fn container(l: f64, y0: f64, loose: f64) -> Container<Self>;
}

impl ShearDim for D2 {
    fn build_box(
        w: &mut CornWorld,
        g: &BoxGeometry,
        against: Against,
        steel: MaterialId,
        plate: MaterialId,
    ) -> Result<BoxWalls> {
        let BoxGeometry { l, h, top, ext } = *g;
        let mut upper = vec![
            seg(w, DVec2::new(0.0, h), DVec2::new(0.0, top), steel)?,
            seg(w, DVec2::new(l, h), DVec2::new(l, top), steel)?,
        ];
        let plate_wall = match against {
            Against::Material => {
                upper.push(seg(w, DVec2::new(-ext, h), DVec2::new(0.0, h), steel)?);
                seg(w, DVec2::new(l, h), DVec2::new(l + ext, h), steel)?;
                seg(w, DVec2::new(0.0, 0.0), DVec2::new(0.0, h), steel)?;
                seg(w, DVec2::new(l, 0.0), DVec2::new(l, h), steel)?;
                seg(w, DVec2::new(-ext, 0.0), DVec2::new(l + ext, 0.0), steel)?;
                None
            }
            _ => Some(seg(w, DVec2::new(-ext, h), DVec2::new(l + ext, h), plate)?),
        };
        Ok(BoxWalls {
            upper,
            plate: plate_wall,
        })
    }
    fn area(l: f64, depth: f64) -> f64 {
        l * depth
    }
    fn container(l: f64, y0: f64, loose: f64) -> Container<D2> {
        Container::Box {
            min: DVec2::new(0.0, y0),
            max: DVec2::new(l, y0 + loose),
        }
    }
}

fn rect(w: &mut LabWorld<D3>, corner: DVec3, u: DVec3, v: DVec3, m: MaterialId) -> Result<WallRef> {
    let g = rectangle_mesh(corner, u, v, 1, 1).impossible("box wall")?;
    let mw = MeshWall::<D3>::new(Arc::new(g), m)
        .impossible("box wall")?
        .rigid();
    Ok(WallRef::Mesh(w.add_mesh_wall(mw).run_failed("box wall")?))
}

impl ShearDim for D3 {
    /// 3D: every side wall a bounded mesh rectangle (two triangles), so the upper frame's walls
    /// reach only the upper half: the upper frame's four sides (`x = 0, l`, `y = 0, l`, from `h`
    /// to `top`) and, against the material, a flange under its trailing side; the lower half's
    /// four sides (from 0 to `h`), a fixed flange on its leading rim and the floor (a plane).
    /// Against steel or glass the plate is the plane `z = h`.
    fn build_box(
        w: &mut LabWorld<D3>,
        g: &BoxGeometry,
        against: Against,
        steel: MaterialId,
        plate: MaterialId,
    ) -> Result<BoxWalls> {
        let BoxGeometry { l, h, top, ext } = *g;
        let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
        let sides = |w: &mut LabWorld<D3>, z0: f64, z1: f64| -> Result<Vec<WallRef>> {
            let hz = z * (z1 - z0);
            Ok(vec![
                rect(w, DVec3::new(0.0, 0.0, z0), y * l, hz, steel)?,
                rect(w, DVec3::new(l, 0.0, z0), y * l, hz, steel)?,
                rect(w, DVec3::new(0.0, 0.0, z0), x * l, hz, steel)?,
                rect(w, DVec3::new(0.0, l, z0), x * l, hz, steel)?,
            ])
        };
        let mut upper = sides(w, h, top)?;
        let plate_wall = match against {
            Against::Material => {
                upper.push(rect(w, DVec3::new(-ext, 0.0, h), x * ext, y * l, steel)?);
                rect(w, DVec3::new(l, 0.0, h), x * ext, y * l, steel)?;
                sides(w, 0.0, h)?;
                let s = WallShape::plane(DVec3::ZERO, z).run_failed("box floor")?;
                w.add_wall(Wall::new(s, steel)).run_failed("box floor")?;
                None
            }
            _ => {
                let s = WallShape::plane(z * h, z).run_failed("plate")?;
                Some(WallRef::Plain(
                    w.add_wall(Wall::new(s, plate)).run_failed("plate")?,
                ))
            }
        };
        Ok(BoxWalls {
            upper,
            plate: plate_wall,
        })
    }
    fn area(l: f64, _depth: f64) -> f64 {
        l * l
    }
    fn container(l: f64, y0: f64, loose: f64) -> Container<D3> {
        Container::Box {
            min: DVec3::new(0.0, 0.0, y0),
            max: DVec3::new(l, l, y0 + loose),
        }
    }
}

/// The load of the grains on wall `r` in the last step, N.
fn wall_force<D: Dim>(w: &LabWorld<D>, r: WallRef) -> D::Vector {
    match r {
        WallRef::Plain(i) => w.walls[i].force,
        WallRef::Mesh(i) => w.mesh_walls()[i].force,
    }
}

fn set_velocity<D: Dim>(w: &mut LabWorld<D>, r: WallRef, v: D::Vector) {
    match r {
        WallRef::Plain(i) => w.walls[i].velocity = v,
        WallRef::Mesh(i) => {
            if let Some(m) = w.mesh_wall_mut(i) {
                m.velocity = v;
            }
        }
    }
}

/// The state of the shear loop: what a checkpoint holds beside the world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Shearing {
    fill: crate::lab_scene::FillOutcome,
    /// The time step, s.
    dt: f64,
    /// Largest relative error of the held normal stress after consolidation.
    held_err: f64,
    /// Platen height and time when shearing started, m and s.
    platen_y0: f64,
    t_shear0: f64,
    /// Shear steps taken.
    step: u64,
    disp: Vec<f64>,
    tau: Vec<f64>,
    normal: Vec<f64>,
    plate_tau: Vec<f64>,
    plate_sigma: Vec<f64>,
    dilation: Vec<f64>,
    /// Sums over the current sample: shear force, normal force, plate shear and normal force, N.
    acc: [f64; 4],
    /// Steps in the current sample.
    k: u64,
}

/// The inputs of one shear test (besides the material and the seed).
#[derive(Copy, Clone, PartialEq)]
pub struct ShearParams {
    /// What the lower half is.
    pub against: Against,
    /// Normal stress held by the servo platen, Pa.
    pub normal_stress: f64,
    /// Box length, m (the height is `175 / 375` of it).
    pub length: f64,
    /// Shear speed of the upper half, m/s.
    pub speed: f64,
    /// The particle friction the sample is filled and settled at, a protocol choice. `None` (the
    /// programs' default): the material's own friction throughout. `Some(f)`: the grains rain and
    /// settle with the grain-grain friction `f`, then the material's friction is set before the
    /// platen consolidates the sample (the PFC practice of filling, then setting the friction for
    /// the test), so that the packing of a seed does not depend on the material's friction: a
    /// calibration of the friction then shears the same packings at every trial value (common
    /// random numbers). The wall frictions are the material's in both cases.
    pub fill_friction: Option<f64>,
}

/// `Debug` as derived, except that `fill_friction` is left out when it is `None`: the checkpoint
/// and calibration-journal keys of the default protocol are those of the earlier sessions.
impl std::fmt::Debug for ShearParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("ShearParams");
        d.field("against", &self.against)
            .field("normal_stress", &self.normal_stress)
            .field("length", &self.length)
            .field("speed", &self.speed);
        if let Some(ff) = self.fill_friction {
            d.field("fill_friction", &ff);
        }
        d.finish()
    }
}

impl ShearParams {
    /// The program's defaults at fidelity `f`: length 0.1875 m quick, 0.375 m standard and paper;
    /// speed 0.01, 0.005, 0.0025 m/s.
    pub fn for_fidelity(f: crate::Fidelity, against: Against, normal_stress: f64) -> Self {
        Self {
            against,
            normal_stress,
            length: f.choose(0.1875, 0.375, 0.375),
            speed: f.choose(0.01, 0.005, 0.0025),
            fill_friction: None,
        }
    }

    /// The defaults for `material`: [`ShearParams::for_fidelity`] (the quick 187.5 mm box holds
    /// about ten 19 mm gravel grains across, two in each half), except for gravel (3D) at quick:
    /// a shear speed of 0.03 m/s (inertial number about 2.6e-3, as the quick gravel oedometer's
    /// 3e-3), to fit the quick budget (seed 1, release, one thread: 62 s of CPU and 38.8 deg at
    /// 0.01 m/s, 55 s and 44.5 deg at 0.03 m/s; the fill, 2.37 s of the 3.1 s simulated, is most of
    /// the cost).
    pub fn for_material(
        f: crate::Fidelity,
        against: Against,
        normal_stress: f64,
        material: &BulkMaterial,
    ) -> Self {
        let mut p = Self::for_fidelity(f, against, normal_stress);
        if material.dim == 3 && f == crate::Fidelity::Quick {
            p.speed = 0.03;
        }
        p
    }
}

/// What one shear test measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ShearOutcome {
    /// Friction angle, deg ([`friction_angle_deg`]).
    pub friction_angle_deg: f64,
    /// Shear displacement of each output sample, m.
    pub displacement: Vec<f64>,
    /// Shear stress of each sample, Pa.
    pub shear_stress: Vec<f64>,
    /// Platen normal stress of each sample, Pa.
    pub normal_stress: Vec<f64>,
    /// Plate shear stress (against steel or glass), Pa; zeros otherwise.
    pub plate_shear_stress: Vec<f64>,
    /// Plate normal stress, Pa; zeros otherwise.
    pub plate_normal_stress: Vec<f64>,
    /// Platen rise since the start of shearing, m.
    pub dilation: Vec<f64>,
    /// Window mean of the platen normal stress, Pa.
    pub held_normal_stress: f64,
    /// Largest relative error of the platen stress over 0.02 s after consolidation.
    pub held_error_consolidated: f64,
    /// Plate friction angle, deg (the plate's shear over normal load in the window), with a plate.
    pub plate_friction_angle_deg: Option<f64>,
    /// The fill.
    pub fill: FillOutcome,
    /// Specimen height at the start of shearing, m.
    pub specimen_height: f64,
    /// Particles in the world.
    pub particles: usize,
    /// Steps, fill included.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Wall time of the test, s.
    pub wall_seconds: f64,
}

/// Runs one shear test of `material` (its density, stiffness, frictions) with inputs `p` and fill
/// seed `seed`: the library primitive the program and the calibration share. With `exp`, progress
/// is drawn and `--checkpoint-every` / `--resume` honoured (checkpoints while shearing hold the world
/// and the shear loop's state, keyed by the common flags, `material` and `p`); without, the test
/// runs silently and neither is done.
pub fn shear_test(
    material: &BulkMaterial,
    p: &ShearParams,
    seed: u64,
    exp: Option<&mut Experiment>,
) -> Result<ShearOutcome> {
    shear_test_with(material, p, seed, exp, &mut |_, _| {})
}

/// A function called after every shear step with the world and the shear step's number (from 1): for
/// tests that inject a fault (a NaN velocity, say) to see what a failed run keeps.
pub type ShearHook<'a> = &'a mut dyn FnMut(&mut CornWorld, u64);

/// [`shear_test`] with `hook` called after every shear step of a 2D (corn) test; a 3D test does not
/// call it. A run that fails while shearing writes, with `exp`, `shear_stress.csv` with the samples so
/// far (listed in the failed run's report).
pub fn shear_test_with(
    material: &BulkMaterial,
    p: &ShearParams,
    seed: u64,
    exp: Option<&mut Experiment>,
    hook: ShearHook,
) -> Result<ShearOutcome> {
    match material.dim {
        3 => shear_test_in::<D3>(material, p, seed, exp, &mut |_, _| {}),
        _ => shear_test_in::<D2>(material, p, seed, exp, hook),
    }
}

fn shear_test_in<D: ShearDim>(
    material: &BulkMaterial,
    p: &ShearParams,
    seed: u64,
    mut exp: Option<&mut Experiment>,
    hook: &mut dyn FnMut(&mut World<D, LinearSpringDashpot>, u64),
) -> Result<ShearOutcome> {
    let clock = std::time::Instant::now();
    let sigma = p.normal_stress;
    let (l, v) = (p.length, p.speed);
    let h_total = l * 175.0 / 375.0;
    let h = 0.5 * h_total;
    let u_max = 0.065 * l;
    let ext = u_max + 2.0 * D::GRAIN_WIDTH;
    let up = D::N - 1;
    let ux = unit::<D>(0);
    let down = unit::<D>(up) * -1.0;
    // the fill's material: the test's, or the test's with the fill friction (`ShearParams`)
    let mut fill_material = material.clone();
    if let Some(f) = p.fill_friction {
        fill_material.friction = f;
    }
    let (mut w, mats) = lab_world::<D>(&fill_material, 0.2, 0.5)?;
    let plate_mat = match p.against {
        Against::Glass => mats.glass,
        _ => mats.steel,
    };
    let (y0, fill_h) = match p.against {
        Against::Material => (0.0, h_total),
        _ => (h, h),
    };
    let loose = D::LOOSE_FACTOR * fill_h;
    let geometry = BoxGeometry {
        l,
        h,
        top: y0 + loose + 0.1 * fill_h,
        ext,
    };
    let walls = D::build_box(&mut w, &geometry, p.against, mats.steel, plate_mat)?;
    let bulk = fill_bulk_density(material);
    let area = D::area(l, material.depth);
    let mass = bulk * area * fill_h;
    let (inputs, resumed, progress) =
        start_protocol::<D, _, Shearing>(exp.as_deref(), &(material, p), 3, "filling")?;
    let fill = match &resumed {
        Some(r) => r.protocol.fill,
        None => fill_local(
            &mut w,
            mats.grain,
            material,
            &D::container(l, y0, loose),
            mass,
            seed,
            D::FILL_MAX_TIME,
        )?,
    };
    if resumed.is_none() && exp.is_some() {
        crate::lab_scene::warn_unsettled_fill("direct_shear", &w, &fill, D::FILL_MAX_TIME);
    }
    if p.fill_friction.is_some() {
        // the test's friction from the consolidation on (a resumed world gets it here too)
        set_grain_friction(&mut w, &mats, material, material.friction)?;
    }
    let dt = match &resumed {
        Some(r) => r.protocol.dt,
        None => w.dt().run_failed("time step")?,
    };
    // platen and servo
    let platen = w
        .add_wall(Wall::new(
            WallShape::plane(down * -(fill.top + 1e-3), down).run_failed("platen")?,
            mats.smooth,
        ))
        .run_failed("platen")?;
    let servo = Servo::new(
        vec![WallRef::Plain(platen)],
        down,
        ServoTarget::Stress {
            stress: sigma,
            area,
        },
        0.05,
    )
    .run_failed("servo")?;
    w.add_servo(servo).run_failed("servo")?;
    let n_shear = (u_max / (v * dt)).ceil() as u64;
    let every = ((1e-4 * l / 0.1875) / (v * dt)).ceil().max(1.0) as u64;
    let mut st = match resumed {
        Some(r) => {
            // the scene as built (walls, servo), the state of the checkpoint
            w.restore(r.world).run_failed("--resume")?;
            r.protocol
        }
        None => {
            progress.set_message("consolidating");
            progress.set_position(1);
            w.run((CONSOLIDATION_S / dt).ceil() as u64)
                .run_failed("consolidation")?;
            let mut held_err: f64 = 0.0;
            let n_check = (0.02 / dt).ceil() as u64;
            for _ in 0..n_check {
                w.step().run_failed("consolidation")?;
                held_err = held_err.max((w.servos()[0].measured / area - sigma).abs() / sigma);
            }
            let platen_y0 = platen_height(&w, platen);
            // shear
            for &r in &walls.upper {
                set_velocity(&mut w, r, ux * v);
            }
            Shearing {
                fill,
                dt,
                held_err,
                platen_y0,
                t_shear0: w.time(),
                step: 0,
                disp: Vec::new(),
                tau: Vec::new(),
                normal: Vec::new(),
                plate_tau: Vec::new(),
                plate_sigma: Vec::new(),
                dilation: Vec::new(),
                acc: [0.0; 4],
                k: 0,
            }
        }
    };
    progress.set_message("shearing");
    progress.set_total(n_shear + 1);
    let every_s = exp.as_deref().and_then(|e| e.common().checkpoint_every);
    let mut checkpoints = CheckpointSchedule::new(every_s, st.t_shear0, w.time());
    let (platen_y0, t_shear0) = (st.platen_y0, st.t_shear0);
    while st.step < n_shear {
        st.step += 1;
        let step = st.step;
        if let Err(e) = w.step().run_failed("shearing") {
            // a failed run keeps the samples recorded so far
            if let Some(exp) = exp.as_deref_mut() {
                let cols = [
                    &st.disp,
                    &st.tau,
                    &st.normal,
                    &st.plate_tau,
                    &st.plate_sigma,
                    &st.dilation,
                ];
                write_shear_csv(exp, l, cols)?;
            }
            return Err(e);
        }
        hook(&mut w, step);
        st.acc[0] -= walls
            .upper
            .iter()
            .map(|&r| wall_force(&w, r).get(0))
            .sum::<f64>();
        st.acc[1] += w.servos()[0].measured;
        if let Some(p) = walls.plate {
            st.acc[2] += wall_force(&w, p).get(0);
            st.acc[3] -= wall_force(&w, p).get(up);
        }
        st.k += 1;
        if st.k == every || step == n_shear {
            let kf = st.k as f64;
            st.disp.push(v * (w.time() - t_shear0));
            st.tau.push(st.acc[0] / kf / area);
            st.normal.push(st.acc[1] / kf / area);
            st.plate_tau.push(st.acc[2] / kf / area);
            st.plate_sigma.push(st.acc[3] / kf / area);
            st.dilation.push(platen_height(&w, platen) - platen_y0);
            (st.acc, st.k) = ([0.0; 4], 0);
            progress.set_position(step + 1);
        }
        if let (true, Some(exp)) = (checkpoints.due(w.time()), exp.as_deref_mut()) {
            exp.save_checkpoint(&mut w, &inputs, &st)?;
        }
    }
    let Shearing {
        held_err,
        disp,
        tau,
        normal,
        plate_tau,
        plate_sigma,
        dilation,
        ..
    } = st;
    progress.finish();
    let angle = friction_angle_deg(&disp, &tau, l, sigma)
        .ok_or_else(|| ExperimentError::run_failed("no sample in the strain window"))?;
    let strain: Vec<f64> = disp.iter().map(|u| u / l).collect();
    let held = window_mean(&strain, &normal, STRAIN_WINDOW.0, STRAIN_WINDOW.1).unwrap_or(f64::NAN);
    let plate_angle = walls.plate.map(|_| {
        let pt =
            window_mean(&strain, &plate_tau, STRAIN_WINDOW.0, STRAIN_WINDOW.1).unwrap_or(f64::NAN);
        let pn = window_mean(&strain, &plate_sigma, STRAIN_WINDOW.0, STRAIN_WINDOW.1)
            .unwrap_or(f64::NAN);
        (pt / pn).atan().to_degrees()
    });
    Ok(ShearOutcome {
        friction_angle_deg: angle,
        displacement: disp,
        shear_stress: tau,
        normal_stress: normal,
        plate_shear_stress: plate_tau,
        plate_normal_stress: plate_sigma,
        dilation,
        held_normal_stress: held,
        held_error_consolidated: held_err,
        plate_friction_angle_deg: plate_angle,
        fill,
        specimen_height: platen_y0 - y0,
        particles: w.particles.len(),
        steps: w.steps(),
        dt,
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

/// Consolidation time under the servo before shearing, s.
pub const CONSOLIDATION_S: f64 = 0.3;

/// `shear_stress.csv` of box length `l` (m) from the samples' displacement, shear stress, normal
/// stress, plate shear and normal stress (Pa) and platen rise (m): at the end of a run, and with the
/// samples so far when it fails.
fn write_shear_csv(exp: &mut Experiment, l: f64, cols: [&Vec<f64>; 6]) -> Result<()> {
    let [disp, tau, normal, plate_tau, plate_sigma, dilation] = cols;
    let strain: Vec<f64> = disp.iter().map(|u| u / l).collect();
    exp.write_csv_columns(
        "shear_stress.csv",
        &[
            "shear_displacement_m",
            "strain",
            "shear_stress_pa",
            "normal_stress_pa",
            "plate_shear_stress_pa",
            "plate_normal_stress_pa",
            "platen_rise_m",
        ],
        &[disp, &strain, tau, normal, plate_tau, plate_sigma, dilation],
    )?;
    Ok(())
}

/// Runs the program: the body of `main`.
pub fn run_direct_shear(exp: &mut Experiment, cli: &DirectShearCli) -> Result<Report> {
    run_direct_shear_with(exp, cli, &mut |_, _| {})
}

/// [`run_direct_shear`] with `hook` called after every shear step ([`shear_test_with`]).
pub fn run_direct_shear_with(
    exp: &mut Experiment,
    cli: &DirectShearCli,
    hook: ShearHook,
) -> Result<Report> {
    let fid = exp.fidelity();
    let mut material = BulkMaterial::by_name(&cli.material)
        .ok_or_else(|| ExperimentError::bad_flag("--material", &cli.material, "corn or gravel"))?;
    if let Some(k) = cli.stiffness_n_per_m {
        (material.normal_stiffness, material.shear_stiffness) = (k, k);
    }
    let dim = material.dim as u8;
    exp.common().dim_among(dim, &[dim])?;
    let sigma = cli.normal_stress_pa;
    let mut p = ShearParams::for_material(fid, cli.against, sigma, &material);
    p.length = cli.length.unwrap_or(p.length);
    p.speed = cli.speed.unwrap_or(p.speed);
    let (l, v) = (p.length, p.speed);
    let h_total = l * 175.0 / 375.0;
    let u_max = 0.065 * l;
    let bulk = fill_bulk_density(&material);
    let seed = exp.seed();
    let o = shear_test_with(&material, &p, seed, Some(exp), hook)?;
    let angle = o.friction_angle_deg;
    let (disp, tau, normal) = (&o.displacement, &o.shear_stress, &o.normal_stress);
    let (plate_tau, plate_sigma, dilation) =
        (&o.plate_shear_stress, &o.plate_normal_stress, &o.dilation);
    let fill = o.fill;
    let disp_mm: Vec<f64> = disp.iter().map(|u| u * 1e3).collect();
    let tau_kpa: Vec<f64> = tau.iter().map(|t| t * 1e-3).collect();
    write_shear_csv(
        exp,
        l,
        [disp, tau, normal, plate_tau, plate_sigma, dilation],
    )?;
    let (a, b) = (STRAIN_WINDOW.0 * l * 1e3, STRAIN_WINDOW.1 * l * 1e3);
    let mean_tau = sigma * angle.to_radians().tan() * 1e-3;
    exp.write_plot(
        "shear_stress.png",
        &LinePlot::new(
            format!(
                "Direct shear, {} against {}, sigma = {:.0} Pa",
                material.name,
                cli.against.as_str(),
                sigma
            ),
            "shear displacement (mm)",
            "shear stress (kPa)",
        )
        .series_xy("DEM", &disp_mm, &tau_kpa)
        .series(
            format!("window mean: {angle:.1} deg"),
            [(a, mean_tau), (b, mean_tau)],
        ),
    )?;
    let mut r = exp.report(dim);
    r.particles(o.particles).stepping(o.steps, o.dt);
    r.metric("friction_angle_deg", angle)
        .metric_array("shear_stress_pa", tau)
        .metric_array("shear_displacement_m", disp)
        .metric("normal_stress_pa", o.held_normal_stress)
        .metric(
            "normal_stress_error_consolidated",
            o.held_error_consolidated,
        )
        .metric(
            "inertial_number",
            v / (10.0 * grain_width(&material))
                * grain_width(&material)
                * (material.particle_density / sigma).sqrt(),
        )
        .metric("speed_up_factor", v / (1e-3 / 60.0))
        .metric("fill_clumps", fill.clumps as f64)
        .metric("fill_mass_kg", fill.mass)
        .metric("fill_time_s", fill.time)
        .metric("fill_settled", fill.settled as u8 as f64)
        .metric("specimen_height_m", o.specimen_height)
        .metric("dilation_m", dilation.last().copied().unwrap_or(0.0));
    if let Some(a) = o.plate_friction_angle_deg {
        r.metric("plate_friction_angle_deg", a);
    }
    let (measured, dem_val, what) = reference_angles(cli.against);
    if material.name == "corn" {
        r.add_reference(
            "friction_angle_deg",
            measured,
            &format!("Coetzee & Els 2009, Table 1, measured {what}"),
        )?;
        r.add_reference(
            "friction_angle_deg",
            dem_val,
            &format!("Coetzee & Els 2009, Table 1, DEM {what}"),
        )?;
    }
    r.parameter("material", material.name)
        .parameter("against", cli.against.as_str())
        .parameter("normal_stress_pa", sigma)
        .parameter("length_m", l)
        .parameter("height_m", h_total)
        .parameter("width_m", if dim == 3 { l } else { 0.0 })
        .parameter("depth_m", if dim == 2 { material.depth } else { 0.0 })
        .parameter("shear_speed_m_per_s", v)
        .parameter("max_displacement_m", u_max)
        .parameter("consolidation_s", CONSOLIDATION_S)
        .parameter("particle_density_kg_per_m3", material.particle_density)
        .parameter("stiffness_n_per_m", material.normal_stiffness)
        .parameter("friction", material.friction)
        .parameter("wall_friction_steel", material.steel_friction)
        .parameter("wall_friction_glass", material.glass_friction)
        .parameter("local_damping", material.local_damping)
        .parameter("fill_bulk_density_kg_per_m3", bulk)
        .parameter("servo_max_speed_m_per_s", 0.05)
        .parameter("platen_friction", 0.0)
        .parameter("safety_factor", 0.2);
    Ok(r)
}

/// Corn's Table 1 angles for a shear test against `against`, deg: (measured, paper DEM, what).
pub fn reference_angles(against: Against) -> (f64, f64, &'static str) {
    match against {
        Against::Material => (23.0, 24.0, "internal friction angle"),
        Against::Steel => (14.9, 14.0, "material-steel friction angle"),
        Against::Glass => (12.0, 12.0, "material-glass friction angle"),
    }
}

fn platen_height<D: Dim>(w: &LabWorld<D>, platen: usize) -> f64 {
    match w.walls[platen].shape {
        WallShape::Plane { point, .. } => point.get(D::N - 1),
        WallShape::Segment { a, .. } => a.get(D::N - 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic curve sampled at strains (i + 1/2) 1e-4: tau rises linearly to 1000 Pa at
    /// 1.5 % strain, then holds 1000 Pa with a +-100 Pa alternation (the window [2.1 %, 4.8 %]
    /// holds i = 210..=479, 135 of each sign: mean exactly 1000 Pa), and jumps to 5000 Pa beyond
    /// 5 %: at sigma = 2000 Pa the angle is atan(0.5) = 26.5651 deg (1e-9), so the samples outside
    /// the window are not counted.
    #[test]
    fn friction_angle_is_the_window_mean() {
        let l = 0.375;
        let mut u = Vec::new();
        let mut t = Vec::new();
        for i in 0..=700 {
            let e = (i as f64 + 0.5) * 1e-4; // strain
            u.push(e * l);
            t.push(if e < 0.015 {
                1000.0 * e / 0.015
            } else if e <= 0.05 {
                1000.0 + if i % 2 == 0 { 100.0 } else { -100.0 }
            } else {
                5000.0
            });
        }
        let a = friction_angle_deg(&u, &t, l, 2000.0).unwrap();
        let exact = 0.5f64.atan().to_degrees();
        assert!((a - exact).abs() < 1e-9, "{a} vs {exact}");
        assert!(friction_angle_deg(&[0.0, 0.001], &[1.0, 1.0], l, 1.0).is_none());
    }
}
