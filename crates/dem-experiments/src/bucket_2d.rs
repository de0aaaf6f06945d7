//! The `bucket_2d` program (Coetzee & Els 2009, section 5, Figures 12-17): a bed of corn between glass
//! panels 200 mm apart, the bucket profile of Figure 12 dragged through it at a constant speed and free to
//! move vertically under an effective weight.
//!
//! **Rig.** The simulation works in the rig's frame: x along the drag (positive in the drag direction),
//! y normal to the bin floor. The bin is a steel floor `y = 0` and two end walls `x = 0` and
//! `x = bed length`; the bed is rained in and settled with the rig level (PFC local damping 0.7, the paper's
//! quasi-static value), then the rig is tilted by `--rig-angle-deg` (gravity turned to
//! `g (-sin a, -cos a)`: the drag goes uphill, so material in the bucket flows to its back with gravity's
//! help, as section 5.2 describes for steeper rigs) and the bed settles again. During the drag the local
//! damping is 0.2 (section 2.3: "in the bucket modelling, a value of 0.2 was used").
//!
//! **Bucket.** [`bucket_profile_2d`]: a 200 mm floor from the lip back to a 30 mm heel chamfer and a 100 mm
//! back plate, a steel mesh wall carried by a rigid body. The body's x velocity is prescribed (the drag
//! speed), its rotation is locked and it is free along y; its mass is `W / g` for the effective weight `W`
//! (`--effective-weight-n`, Figure 15: 138.3 N), which acts vertically, so along the free axis it pulls
//! with `W cos a`. It starts with its floor on the bed's free surface, lip `--start-mm` from the back wall.
//! The out-of-plane depth of every disc and of the bucket is the panels' 200 mm, so masses, forces and the
//! weight are those of the real rig; the particle stiffness is the calibrated one (PFC's
//! per-particle stiffness, as [`crate::lab::Lab`] sets it: a grain-grain contact has k_n / 2; as the silo
//! program keeps it at its 730 mm).
//!
//! **Measured** every `--sample-mm` of drag: the drag force, the material's resistance along the drag
//! (minus the x component of the particles' force on the bucket, averaged over the sample; the drive must add
//! `W sin a` to this on an inclined rig, which is not counted); the bucket's vertical position relative to its
//! start (positive up, normal to the floor); the support (the particles' force on the bucket normal to the
//! floor, which balances `W cos a` while the vertical motion is steady); the payload (mass of grains whose centres lie inside the
//! bucket's floor-lip-back rectangle, in the bucket's frame).
//!
//! **Particle displacement ratio** (Figure 17, section 5.2): at drag distances 100, 500 and 800 mm (scaled by
//! the drag length over 800 mm when it is shorter) the displacements are reset `--pdr-window-mm` (12 mm, the
//! paper's 10-15 mm) before the mark and the ratio of each grain's displacement to the bucket's is taken at
//! the mark: a running drag instead of the paper's pause, which changes nothing at a constant drag speed.
//! Bands: below 0.10, 0.10-0.25, 0.25-0.40, 0.40-0.65, above 0.65 (the limits the paper quotes).
//!
//! **Fidelity.** `paper`: a 1.3 m x 150 mm bed, 800 mm at 10 mm/s (80 s of drag). `standard`: 1.1 m x
//! 120 mm, 800 mm at 50 mm/s. `quick`: 0.75 m x 90 mm, 200 mm at 100 mm/s (300 mm before session 6: 68 s
//! of CPU on one thread, over the quick budget; `--drag-mm 300` gives it). The faster drags are shortcuts of
//! the lower fidelities and are stated in the report's parameters (`drag_speed_m_per_s`,
//! `drag_speed_factor`).
//!
//! Outputs: `drag.csv` (distance, force, vertical, payload, support), `drag_force.png` (Figure 15),
//! `bucket_vertical.png`, `free_surface.png` (Figures 13-14: the grains coloured by their initial layer at
//! four drag distances, the bucket drawn in black), `pdr.png` and `pdr.csv` (Figure 17), `vtk/bucket.pvd`
//! (particles, bin walls and the bucket polyline).

use crate::cli::CommonArgs;
use crate::drag::{check_drag_damping, highest_top, mm_or, tail_mean};
use crate::error::{ExperimentError, Result, ResultExt};
use crate::experiment::{continued_vtk_series, saved_frames, Experiment, SavedFrame};
use crate::heap::surface_profile;
use crate::lab::{Lab, SettleCriteria};
use crate::materials::BulkMaterial;
use crate::output::vtk::{CellTag, PolyMesh};
use crate::output::{CirclePanel, CirclePlot, LinePlot};
use crate::report::Report;
use crate::validate::{parse_finite, parse_positive};
use dem::dem_clump::generate::SampleTarget;
use dem::dem_integrator::{LocalDamping, RigidBody};
use dem::dem_walls::bucket::{bucket_profile_2d, BUCKET_2D_HEIGHT, BUCKET_2D_LENGTH};
use dem::dem_walls::MeshWall;
use dem::prelude::*;
use dem::{AxisConstraint, Body, DisplacementRatio};
use glam::DVec3;
use std::sync::Arc;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "bucket_2d";

/// Gravity, m/s^2.
pub const G: f64 = 9.81;

/// Distance between the glass panels, m (section 5.1): the out-of-plane depth.
pub const PANEL_GAP: f64 = 0.2;

/// The paper's drag length, m, and drag speed, m/s (section 5.1).
pub const PAPER_DRAG: (f64, f64) = (0.8, 0.01);

/// The paper's PDR marks, m of drag (Figure 17).
pub const PDR_MARKS: [f64; 3] = [0.1, 0.5, 0.8];

/// Upper limits of the PDR bands (the last band is everything above 0.65).
pub const PDR_BANDS: [f64; 4] = [0.10, 0.25, 0.40, 0.65];

/// The flags of `bucket_2d`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "bucket_2d",
    version,
    about = "2D bucket filling: corn bed, bucket dragged at constant speed (Coetzee & Els 2009, section 5)",
    after_help = "Checkpoints: --checkpoint-every S saves the drag (the series, pictures, PDR marks, VTK frames) every S s of simulated time; --resume FILE continues it with the same bits. The fill is not checkpointed (a kill there restarts the run), but the first checkpoint comes with the drag's first sample, so a finished fill is kept."
)]
pub struct Bucket2dCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Rig inclination, degrees, 0 <= angle < 25 (the paper: 0, 10 and 20).
    #[arg(long, value_name = "DEG", default_value_t = 0.0, value_parser = parse_finite)]
    pub rig_angle_deg: f64,
    /// Effective bucket weight, N (Figure 15: 138.3).
    #[arg(long, value_name = "N", default_value_t = 138.3, value_parser = parse_positive)]
    pub effective_weight_n: f64,
    /// Drag speed, mm/s [default: 100 quick, 50 standard, 10 paper].
    #[arg(long, value_name = "MM_PER_S", value_parser = parse_positive)]
    pub drag_speed_mm_s: Option<f64>,
    /// Drag length, mm [default: 200 quick, 800 standard and paper].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub drag_mm: Option<f64>,
    /// Bed length (bin floor), mm [default: 750 quick, 1100 standard, 1300 paper].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub bed_length_mm: Option<f64>,
    /// Bed depth aimed at, mm [default: 90 quick, 120 standard, 150 paper].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub bed_depth_mm: Option<f64>,
    /// Starting distance of the bucket's lip from the back wall, mm.
    #[arg(long, value_name = "MM", default_value_t = 250.0, value_parser = parse_positive)]
    pub start_mm: f64,
    /// Drag between samples of the series, mm.
    #[arg(long, value_name = "MM", default_value_t = 5.0, value_parser = parse_positive)]
    pub sample_mm: f64,
    /// Drag over which a particle displacement ratio is taken, mm (the paper: 10-15).
    #[arg(long, value_name = "MM", default_value_t = 12.0, value_parser = parse_positive)]
    pub pdr_window_mm: f64,
    /// PFC local damping during the drag, 0 <= alpha < 1 (the paper: 0.2).
    #[arg(long, value_name = "ALPHA", default_value_t = 0.2, value_parser = parse_finite)]
    pub drag_damping: f64,
}

/// The scene's sizes and protocol, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct BucketSpec {
    /// Rig inclination, rad.
    pub rig_angle: f64,
    /// Effective weight, N.
    pub weight: f64,
    /// Drag speed, m/s.
    pub speed: f64,
    /// Drag length, m.
    pub drag: f64,
    /// Bed length, m.
    pub bed_length: f64,
    /// Bed depth aimed at, m.
    pub bed_depth: f64,
    /// Lip's starting distance from the back wall, m.
    pub start: f64,
    /// Drag between samples, m.
    pub sample: f64,
    /// PDR window, m.
    pub pdr_window: f64,
    /// Local damping during the drag.
    pub drag_damping: f64,
    /// Assumed solid fraction of the settled bed (sizes the sample only).
    pub packing_fraction: f64,
    /// Solid fraction of the loose sample in its rain box.
    pub loose_fraction: f64,
    /// Coloured layers of the pictures.
    pub layers: usize,
}

impl BucketSpec {
    /// The spec of the flags at the run's fidelity; flags wrong on their own exit 2, sizes that cannot
    /// hold the drag exit 1.
    pub fn from_cli(exp: &Experiment, cli: &Bucket2dCli) -> Result<Self> {
        let f = exp.fidelity();
        if !(0.0..25.0).contains(&cli.rig_angle_deg) {
            return Err(ExperimentError::bad_flag(
                "--rig-angle-deg",
                cli.rig_angle_deg,
                "must be in [0, 25) degrees (below corn's angle of repose, or the bed slides)",
            ));
        }
        check_drag_damping(cli.drag_damping)?;
        let mm = |v: Option<f64>, q: f64, s: f64, p: f64| mm_or(f, v, q, s, p);
        let spec = Self {
            rig_angle: cli.rig_angle_deg.to_radians(),
            weight: cli.effective_weight_n,
            speed: mm(cli.drag_speed_mm_s, 0.1, 0.05, 0.01),
            drag: mm(cli.drag_mm, 0.2, 0.8, 0.8),
            bed_length: mm(cli.bed_length_mm, 0.75, 1.1, 1.3),
            bed_depth: mm(cli.bed_depth_mm, 0.09, 0.12, 0.15),
            start: cli.start_mm * 1e-3,
            sample: cli.sample_mm * 1e-3,
            pdr_window: cli.pdr_window_mm * 1e-3,
            drag_damping: cli.drag_damping,
            packing_fraction: 0.82,
            loose_fraction: 0.3,
            layers: 6,
        };
        if spec.start < BUCKET_2D_LENGTH + 0.01 {
            return Err(ExperimentError::impossible(format!(
                "--start-mm {} puts the bucket's heel behind the back wall: it must be at least {} mm",
                cli.start_mm,
                (BUCKET_2D_LENGTH + 0.01) * 1e3
            )));
        }
        let room = spec.bed_length - spec.start - spec.drag;
        if room < 0.05 {
            return Err(ExperimentError::impossible(format!(
                "bed length {} mm leaves {:.0} mm in front of the lip at the end of a {} mm drag from {} mm: \
                 at least 50 mm are needed",
                spec.bed_length * 1e3,
                room * 1e3,
                spec.drag * 1e3,
                spec.start * 1e3
            )));
        }
        Ok(spec)
    }

    /// The PDR marks: the paper's 100, 500 and 800 mm scaled by the drag over 800 mm.
    pub fn pdr_marks(&self) -> Vec<f64> {
        let s = (self.drag / PAPER_DRAG.0).min(1.0);
        PDR_MARKS.iter().map(|m| m * s).collect()
    }
}

/// The band of a particle displacement ratio: 0 below 0.10 ... 4 above 0.65.
pub fn pdr_band(ratio: f64) -> usize {
    PDR_BANDS.iter().take_while(|&&b| ratio >= b).count()
}

/// The drag's time series (one entry per sample).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DragSeries {
    /// Drag distance (the lip's travel along x), m.
    pub distance: Vec<f64>,
    /// Drag force: the material's resistance along the drag, averaged over the sample, N.
    pub force: Vec<f64>,
    /// Bucket position along y relative to its start, m (positive up).
    pub vertical: Vec<f64>,
    /// Payload, kg.
    pub payload: Vec<f64>,
    /// Support: the y component of the particles' force on the bucket, averaged over the sample, N
    /// (balances `W cos a` while the bucket's vertical motion is steady).
    pub support: Vec<f64>,
}

/// The bed's free surface height at x (m): the highest grain top in each 20 mm column, the median over
/// the columns between `x0` and `x1`.
fn surface_height(p: &ParticleSet<D2>, x0: f64, x1: f64) -> f64 {
    let tops: Vec<(f64, f64)> = (0..p.len())
        .filter(|&i| (x0..x1).contains(&p.position[i].x))
        .map(|i| (p.position[i].x - x0, p.position[i].y + p.radius[i]))
        .collect();
    let mut t: Vec<f64> = surface_profile(&tops, 0.02)
        .into_iter()
        .map(|(_, h)| h)
        .collect();
    if t.is_empty() {
        return 0.0;
    }
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// The bucket's outline in the world: the wall's vertices (in its own frame, the carrying body's once
/// attached) through its pose, in path order.
fn bucket_outline(wall: &MeshWall<D2>) -> Vec<DVec2> {
    wall.geometry
        .vertices()
        .iter()
        .map(|&v| wall.point_to_world(v))
        .collect()
}

/// A picture of the grains (colour of particle `i` of clump `body`: `colour(i, body)`) and the bucket.
fn panel(
    lab: &Lab<D2>,
    title: String,
    colour: &dyn Fn(usize, u32) -> usize,
    outline: &[DVec2],
) -> CirclePanel {
    let p = &lab.world.particles;
    let mut circles: Vec<(f64, f64, f64, usize)> = (0..p.len())
        .map(|i| {
            (
                p.position[i].x,
                p.position[i].y,
                p.radius[i],
                colour(i, p.body[i]),
            )
        })
        .collect();
    // the bucket, drawn as a chain of small black dots (colour index 6 is the outline colour)
    for w in outline.windows(2) {
        let n = ((w[1] - w[0]).length() / 0.002).ceil().max(1.0) as usize;
        for k in 0..=n {
            let x = w[0].lerp(w[1], k as f64 / n as f64);
            circles.push((x.x, x.y, 0.0015, 6));
        }
    }
    CirclePanel {
        title,
        circles,
        notes: Vec::new(),
    }
}

/// The fill as measured, and where the bucket starts: what a resumed drag needs of the fill.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct FillSummary {
    settled: bool,
    /// Simulated time at the end of the fill (and tilt), s.
    fill_time: f64,
    /// Bed surface, m.
    surface: f64,
    bed_mass: f64,
    clumps: usize,
    /// Initial layer of each clump (the pictures' colours).
    layer_of_body: Vec<usize>,
    /// The bucket lip's start, m.
    lip0: DVec2,
}

/// What a checkpoint of the drag holds beside the world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct BucketState {
    fill: FillSummary,
    /// Time step, s; the body's position and the time at the start of the drag, m and s.
    dt: f64,
    pos0: DVec2,
    drag_t0: f64,
    /// The next sample's index.
    next_sample: u64,
    series: DragSeries,
    /// Drag distances of the pictures still to take (last first), and those taken.
    pictures_at: Vec<f64>,
    surface_panels: Vec<CirclePanel>,
    /// Rows of `pdr.csv` and the PDR pictures so far, and the marks still to come with their resets.
    pdr_rows: Vec<Vec<f64>>,
    pdr_panels: Vec<CirclePanel>,
    pdr_pending: Vec<(f64, Option<DisplacementRatio<D2>>)>,
    /// Drag distance of the next VTK frame, m, and the frames written (time, particle file, wall file).
    next_frame: f64,
    frames: Vec<SavedFrame>,
}

/// The fill rained in and settled with the rig level, then tilted and settled again; the bucket's start
/// on its surface.
fn fill_and_tilt(
    exp: &Experiment,
    lab: &mut Lab<D2>,
    spec: &BucketSpec,
    material: &BulkMaterial,
) -> Result<FillSummary> {
    let (l, hb) = (spec.bed_length, spec.bed_depth);
    let solid_area = spec.packing_fraction * l * hb;
    let box_height = solid_area / (spec.loose_fraction * l);
    let region = lab.region_above(DVec2::ZERO, DVec2::new(l, hb), 0.005, 0.005 + box_height);
    let target = SampleTarget::Mass(solid_area * PANEL_GAP * material.particle_density);
    let progress = exp.progress(1, "filling the bin");
    let clumps = lab.rain(&region, target, exp.seed())?;
    let fall = (2.0 * (box_height + 0.005) / ((1.0 - material.local_damping) * G)).sqrt();
    let fill = lab.settle(
        &SettleCriteria {
            speed: 0.01,
            min_time: fall,
            max_time: fall + 4.0,
            check_every: 200,
        },
        |_| Ok(()),
    )?;
    let a = spec.rig_angle;
    if a != 0.0 {
        lab.world
            .set_gravity(DVec2::new(-G * a.sin(), -G * a.cos()))
            .run_failed("rig tilt")?;
        lab.settle(
            &SettleCriteria {
                speed: 0.01,
                min_time: 0.2,
                max_time: 2.0,
                check_every: 200,
            },
            |_| Ok(()),
        )?;
    }
    progress.finish();
    let surface = surface_height(&lab.world.particles, 0.0, l);
    let layer_of_body: Vec<usize> = lab
        .world
        .clumps()
        .bodies()
        .iter()
        .map(|b| {
            let f = (b.position.y / surface.max(1e-9)).clamp(0.0, 0.999);
            (f * spec.layers as f64) as usize
        })
        .collect();
    // the bucket's floor 1 mm above the highest grain under its footprint, so it starts touching nothing
    let under = highest_top(
        &lab.world.particles,
        DVec2::new(spec.start - BUCKET_2D_LENGTH, 0.0),
        DVec2::new(spec.start, 0.0),
    );
    Ok(FillSummary {
        settled: fill.settled,
        fill_time: lab.world.time(),
        surface,
        bed_mass: lab.world.clumps().bodies().iter().map(|b| b.mass).sum(),
        clumps,
        layer_of_body,
        lip0: DVec2::new(spec.start, under.max(surface) + 0.001),
    })
}

/// Runs the program: the body of `main`.
pub fn run_bucket_2d(exp: &mut Experiment, cli: &Bucket2dCli) -> Result<Report> {
    exp.common().dim_among(2, &[2])?;
    let spec = BucketSpec::from_cli(exp, cli)?;
    let mut material = BulkMaterial::corn();
    material.depth = PANEL_GAP;
    let mut lab = Lab::<D2>::new(&material, material.particle_density)?;
    let steel = lab.steel;
    let l = spec.bed_length;
    lab.add_plane(DVec2::ZERO, DVec2::Y, steel)?;
    lab.add_plane(DVec2::ZERO, DVec2::X, steel)?;
    lab.add_plane(DVec2::new(l, 0.0), -DVec2::X, steel)?;

    // the key: the flags (less the common ones that do not change the results) and the scene they
    // resolve to, so that a binary whose defaults differ does not resume another scene's checkpoint
    let inputs = {
        let mut key = cli.clone();
        key.common = CommonArgs::default();
        crate::experiment::run_inputs(exp.common(), &(key, &spec, &material))
    };
    let resumed = exp.resume::<D2, _, BucketState>(&inputs)?;
    let a = spec.rig_angle;
    let fill = match &resumed {
        // the scene as built (bin, tilt, bucket, drag damping), the checkpoint's state restored below
        Some(r) => {
            if a != 0.0 {
                lab.world
                    .set_gravity(DVec2::new(-G * a.sin(), -G * a.cos()))
                    .run_failed("rig tilt")?;
            }
            r.protocol.fill.clone()
        }
        None => fill_and_tilt(exp, &mut lab, &spec, &material)?,
    };
    let FillSummary {
        settled: fill_settled,
        fill_time,
        surface,
        bed_mass,
        clumps,
        ref layer_of_body,
        lip0,
    } = fill;
    let layer = |_: usize, body: u32| -> usize {
        layer_of_body.get(body as usize).copied().unwrap_or(0) % 2
    };

    // the bucket on the free surface, carried by a body dragged along x and free along y
    let mesh = MeshWall::<D2>::new(
        Arc::new(bucket_profile_2d().impossible("bucket profile")?),
        steel,
    )
    .impossible("bucket wall")?
    .rigid()
    .with_pose(lip0, 0.0)
    .impossible("bucket pose")?;
    let mesh = lab.world.add_mesh_wall(mesh).run_failed("bucket wall")?;
    let com_offset = DVec2::new(-0.5 * BUCKET_2D_LENGTH, 0.5 * BUCKET_2D_HEIGHT);
    let mass = spec.weight / G;
    // rotation is locked: the inertia only has to be positive (a 200 x 100 mm plate's)
    let inertia = mass * (BUCKET_2D_LENGTH.powi(2) + BUCKET_2D_HEIGHT.powi(2)) / 12.0;
    let state = RigidBody::new(mass, inertia, lip0 + com_offset, 0.0).impossible("bucket body")?;
    let mut body = Body::new(state);
    body.axes[0] = AxisConstraint::Velocity(spec.speed);
    body.rotation_locked = true;
    let b = lab
        .world
        .add_body(body, &[mesh])
        .run_failed("bucket body")?;
    let (inside_lo, inside_hi) = (
        DVec2::new(-BUCKET_2D_LENGTH, 0.0) - com_offset,
        DVec2::new(0.0, BUCKET_2D_HEIGHT) - com_offset,
    );
    let damping = LocalDamping::new(spec.drag_damping).impossible("--drag-damping")?;
    lab.world.set_local_damping(Some(damping));

    // the drag
    let resumed_run = resumed.is_some();
    let mut st = match resumed {
        Some(r) => {
            lab.world.restore(r.world).run_failed("--resume")?;
            r.protocol
        }
        None => {
            let marks = spec.pdr_marks();
            let mut pictures_at: Vec<f64> = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]
                .iter()
                .map(|f| f * spec.drag)
                .collect();
            pictures_at.reverse();
            BucketState {
                fill: fill.clone(),
                dt: lab.world.dt().run_failed("drag time step")?,
                pos0: lab.world.bodies()[b].state.position,
                drag_t0: lab.world.time(),
                next_sample: 0,
                series: DragSeries::default(),
                pictures_at,
                surface_panels: Vec::new(),
                pdr_rows: Vec::new(),
                pdr_panels: Vec::new(),
                pdr_pending: marks.iter().map(|&m| (m, None)).collect(),
                next_frame: 0.0,
                frames: Vec::new(),
            }
        }
    };
    let (dt, pos0, drag_t0) = (st.dt, st.pos0, st.drag_t0);
    let marks = spec.pdr_marks();
    let per = ((spec.sample / spec.speed / dt).round() as u64).max(1);
    let samples = (spec.drag / (per as f64 * dt * spec.speed)).ceil() as u64;
    let mut vtk = continued_vtk_series(exp, "bucket", &st.frames)?;
    let vtk_every = (spec.drag / 40.0).max(spec.sample);
    // a fresh run's first checkpoint comes with the drag's first sample: the fill is kept once done
    let mut checkpoints =
        exp.checkpoint_schedule_after_fill(drag_t0, resumed_run.then(|| lab.world.time()));
    let progress = exp.progress(samples, "dragging the bucket");
    let first = st.next_sample;
    for k in first..=samples {
        st.next_sample = k + 1;
        let (mut fx, mut fy) = (0.0, 0.0);
        if k > 0 {
            for _ in 0..per {
                lab.world.step().run_failed("drag step")?;
                fx -= lab.world.bodies()[b].contact_force.x;
                fy += lab.world.bodies()[b].contact_force.y;
                // the PDR resets fall between samples: take them at the step they are due
                let d = lab.world.bodies()[b].state.position.x - pos0.x;
                for (mark, reset) in st.pdr_pending.iter_mut() {
                    if reset.is_none() && d >= *mark - spec.pdr_window {
                        let at = lab.world.bodies()[b].state.position;
                        *reset = Some(DisplacementRatio::reset(&lab.world, at));
                    }
                }
            }
            progress.set_position(k);
        }
        let body = &lab.world.bodies()[b];
        let d = body.state.position.x - pos0.x;
        st.series.distance.push(d);
        st.series.force.push(fx / per as f64);
        st.series.support.push(fy / per as f64);
        st.series.vertical.push(body.state.position.y - pos0.y);
        st.series
            .payload
            .push(lab.world.mass_in_body_box(b, inside_lo, inside_hi));
        let outline = bucket_outline(&lab.world.mesh_walls()[mesh]);
        let last = k == samples;
        if st.pictures_at.last().is_some_and(|&p| d >= p - 1e-9)
            || (last && !st.pictures_at.is_empty())
        {
            st.pictures_at.pop();
            st.surface_panels.push(panel(
                &lab,
                format!("drag {:.0} mm", d * 1e3),
                &layer,
                &outline,
            ));
        }
        let at = body.state.position;
        let mut done = Vec::new();
        for (j, (mark, reset)) in st.pdr_pending.iter().enumerate() {
            if let Some(r) = reset {
                if d >= *mark - 1e-9 || last {
                    let ratios = r.ratios(&lab.world, at);
                    let ids = &lab.world.particles.id;
                    let mut band = vec![0usize; lab.world.particles.len()];
                    let mut by_id: Vec<(ParticleId, usize)> =
                        ids.iter().copied().zip(0..).collect();
                    by_id.sort_unstable_by_key(|e| e.0);
                    for (id, q) in &ratios {
                        if let Ok(pos) = by_id.binary_search_by_key(id, |e| e.0) {
                            let i = by_id[pos].1;
                            band[i] = pdr_band(*q);
                            let x = lab.world.particles.position[i];
                            st.pdr_rows.push(vec![*mark, id.0 as f64, x.x, x.y, *q]);
                        }
                    }
                    let counts: Vec<usize> = (0..=PDR_BANDS.len())
                        .map(|c| band.iter().filter(|&&x| x == c).count())
                        .collect();
                    let mut pnl = panel(
                        &lab,
                        format!("PDR at {:.0} mm", d * 1e3),
                        &|i, _| band[i],
                        &outline,
                    );
                    pnl.notes = vec![format!(
                        "bands <0.10 / 0.10-0.25 / 0.25-0.40 / 0.40-0.65 / >0.65: {counts:?} discs"
                    )];
                    st.pdr_panels.push(pnl);
                    done.push(j);
                }
            }
        }
        for j in done.into_iter().rev() {
            st.pdr_pending.remove(j);
        }
        if d >= st.next_frame || last {
            let mut pm = PolyMesh::new();
            let verts: Vec<DVec3> = outline.iter().map(|v| DVec3::new(v.x, v.y, 0.0)).collect();
            let segs: Vec<[u32; 2]> = (0..verts.len() as u32 - 1).map(|s| [s, s + 1]).collect();
            let force = lab.world.bodies()[b].contact_force;
            pm.add_segments(
                CellTag::wall(
                    lab.world.walls.len() + mesh,
                    DVec3::new(force.x, force.y, 0.0),
                ),
                &verts,
                &segs,
            )?;
            vtk.write_frame_with_mesh(
                lab.world.time(),
                &lab.world.particles,
                &lab.world.walls,
                &pm,
            )?;
            st.next_frame += vtk_every;
        }
        if checkpoints.due(lab.world.time()) {
            st.frames = saved_frames(&vtk);
            exp.save_checkpoint(&mut lab.world, &inputs, &st)?;
        }
    }
    progress.finish();
    let BucketState {
        series,
        surface_panels,
        pdr_rows,
        pdr_panels,
        ..
    } = st;
    exp.record_file("vtk/bucket.pvd");
    exp.record_file("vtk/bucket_walls.pvd");

    // outputs
    exp.write_csv_columns(
        "drag.csv",
        &[
            "drag_distance_m",
            "drag_force_n",
            "bucket_vertical_m",
            "payload_kg",
        ],
        &[
            &series.distance,
            &series.force,
            &series.vertical,
            &series.payload,
        ],
    )?;
    exp.write_csv(
        "pdr.csv",
        &["mark_m", "id", "x_m", "y_m", "ratio"],
        pdr_rows,
    )?;
    let mm: Vec<f64> = series.distance.iter().map(|d| d * 1e3).collect();
    exp.write_plot(
        "drag_force.png",
        &LinePlot::new(
            format!(
                "Drag force, rig {:.0} deg, W = {:.1} N, {:.0} mm/s",
                cli.rig_angle_deg,
                spec.weight,
                spec.speed * 1e3
            ),
            "drag distance (mm)",
            "drag force (N)",
        )
        .series_xy("DEM", &mm, &series.force),
    )?;
    let vert_mm: Vec<f64> = series.vertical.iter().map(|v| v * 1e3).collect();
    exp.write_plot(
        "bucket_vertical.png",
        &LinePlot::new(
            "Bucket vertical position",
            "drag distance (mm)",
            "vertical position (mm)",
        )
        .series_xy("DEM", &mm, &vert_mm),
    )?;
    CirclePlot {
        panels: surface_panels,
        panel_size: (700, 420),
    }
    .write_png(exp.path("free_surface.png"))?;
    exp.record_file("free_surface.png");
    CirclePlot {
        panels: pdr_panels,
        panel_size: (700, 420),
    }
    .write_png(exp.path("pdr.png"))?;
    exp.record_file("pdr.png");

    let final_force = tail_mean(&series.force);
    let mut r = exp.report(2);
    r.particles(lab.world.particles.len())
        .stepping(lab.world.steps(), dt);
    r.parameter("rig_angle_deg", cli.rig_angle_deg)
        .parameter("effective_weight_n", spec.weight)
        .parameter("drag_speed_m_per_s", spec.speed)
        .parameter("drag_speed_factor", spec.speed / PAPER_DRAG.1)
        .parameter("drag_length_m", spec.drag)
        .parameter("bed_length_m", spec.bed_length)
        .parameter("bed_depth_target_m", spec.bed_depth)
        .parameter("start_m", spec.start)
        .parameter("depth_m", PANEL_GAP)
        .parameter("sample_m", spec.sample)
        .parameter("pdr_window_m", spec.pdr_window)
        .parameter_serialized("pdr_marks_m", &marks)?
        .parameter("fill_damping", material.local_damping)
        .parameter("drag_damping", spec.drag_damping)
        .parameter("particle_density_kg_per_m3", material.particle_density)
        .parameter("normal_stiffness_n_per_m", material.normal_stiffness)
        .parameter("shear_stiffness_n_per_m", material.shear_stiffness)
        .parameter("friction", material.friction)
        .parameter("steel_friction", material.steel_friction)
        .parameter(
            "drag_force_definition",
            "minus the x component of the particles' force on the bucket (excludes W sin(angle))",
        )
        .parameter(
            "bucket",
            "Figure 12 profile: 200 mm floor, 30 mm heel chamfer, 100 mm back; steel",
        )
        .parameter(
            "panel_friction",
            "none (2D: the glass panels are not modelled)",
        );
    r.metric_array("drag_distance_m", &series.distance)
        .metric_array("drag_force_n", &series.force)
        .metric_array("bucket_vertical_m", &series.vertical)
        .metric_array("payload_kg", &series.payload)
        .metric("drag_force_final_n", final_force)
        .metric("support_force_final_n", tail_mean(&series.support))
        .metric("weight_along_free_axis_n", spec.weight * a.cos())
        .metric(
            "bucket_vertical_final_m",
            *series.vertical.last().unwrap_or(&0.0),
        )
        .metric("payload_final_kg", *series.payload.last().unwrap_or(&0.0))
        .metric("bed_surface_m", surface)
        .metric("bed_mass_kg", bed_mass)
        .metric("clumps", clumps as f64)
        .metric("fill_time_s", fill_time)
        .metric("fill_settled", if fill_settled { 1.0 } else { 0.0 })
        .metric("drag_time_s", lab.world.time() - drag_t0);
    Ok(r)
}
