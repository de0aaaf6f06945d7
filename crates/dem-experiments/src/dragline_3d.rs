//! The `dragline_3d` program (Coetzee & Els 2009, section 6, Figures 22-25): the simplified 1:18
//! dragline bucket as a dynamic rigid body, pulled by two drag ropes at constant rope speed through a
//! shaped bed of gravel, from a flat start.
//!
//! **Frame.** x along the drag (the bucket's mouth faces +x and is pulled towards +x), y across the bed,
//! z up; the bed's floor is `z = 0`, its back wall `x = 0`.
//!
//! **Gravel** (section 6.1, Table 3): the four clump shapes and the sieve-size distribution of
//! [`builtin::gravel_distribution`], [`BulkMaterial::gravel`] (particle density 1518 kg/m^3, friction
//! 0.53, particle stiffness 1.75e5 N/m, the exponent chosen in `materials.rs`). The lower fidelities
//! scale every sieve size by `--grain-scale` (fewer, larger grains: a shortcut, in the parameters).
//!
//! **Drag bed** (Figure 22(c); its dimensions are unreadable in our copy, so these are ours): a steel
//! box `--bed-width-mm` wide (default 450 mm: the 300 mm bucket plus 75 mm each side; 400 mm at quick)
//! and `--bed-length-mm` long (default: 50 mm behind the bucket's heel, the 300 mm bucket, the drag, and
//! 200 mm ahead of the lip at the end), filled to the level `--bed-depth-mm`. The paper shaped its bed to
//! the bucket's parabolic trajectory to save 25 % of the particles; ours is shaped the same way with a
//! raised floor ([`DraglineSpec::floor_at`]): under the bucket's starting position the floor is at half
//! the bed depth (the bucket starts on the surface and digs in gradually), then a ramp one bucket length
//! long goes down to the full depth (a static steel mesh of two plates). This is the default at standard
//! and paper (`--flat-bed` removes it); quick's bed is flat by default (`--shaped-bed` to shape it):
//! quick's raised start would leave 60 mm of gravel under the bucket, less than its largest (75 mm)
//! grains, one layer on steel that the lip cannot cut into (measured below). The
//! bed is rained in from a loose sample above the box (solid fraction 0.1, the most the random
//! generator places for these clumps) with PFC local damping 0.7 and settled (until no grain moves faster
//! than 50 mm/s, at most the fall time + 0.5 s); then it is levelled (clumps whose centre of mass lies
//! above the level are removed, 10 % more material than the level needs having been rained) and the
//! bucket's seat is carved (clumps with a member reaching above the level less `--seat-depth-mm`,
//! default 0, inside the bucket's footprint; ahead of it, under the lip and teeth, those reaching above
//! the level less the seat less the lip's drop), and it settles again (at most 0.3 s). The bed's bulk
//! density is measured ahead of the bucket's start.
//!
//! **Bucket** ([`dragline_bucket_3d_digging`]: [`dragline_bucket_3d`]'s 300 mm long and wide, 175 mm
//! high body with an open mouth and top, plus a 40 mm cutting lip ahead of the floor inclined
//! `--lip-attack-deg` (default 15) below it and four triangular teeth 30 mm long in the lip's plane,
//! 560 triangles; `--no-teeth` drops the teeth, `--no-lip` gives the flat-floored 516-triangle bucket)
//! on a dynamic [`Body`]. Its mass and inertia are those of its plates (the lip included, the teeth
//! left out) as 4 mm steel (`--plate-mm`, 7850 kg/m^3: 8.15 kg with the lip, 7.77 kg without,
//! [`plate_mass_properties`]; a 1:18 model of a bucket of about 45 t, which scales by 18^3 to 7.7 kg)
//! or the mass `--bucket-mass-kg` with the same distribution. The paper does not give them. It starts
//! flat (pitch 0) with its lip just in the surface: its floor 1 mm above the highest grain under it
//! and the teeth's tips 1 mm above the highest grain under them (their notch carved, see above), so
//! the floor sits on the level and the teeth 18 mm below it. Two ropes (tension only, stiffness `--rope-stiffness-n-per-m`, 2e4 N/m each, damped
//! at 0.7 of critical for the pair on the bucket's mass) are attached at the front of the two side
//! plates, `--hitch-height-mm` above the floor (default 87.5 mm, mid-height of the plates; the paper
//! gives no height; the hitch is in front of the centre of mass, at x = -173 mm, but above its
//! 53 mm height), where the drag chains of a real bucket attach, and run 5 m along +x to a fairlead
//! `--fairlead-height-mm` above the bucket's floor at the start (default 0: at the bed's surface, so the
//! ropes pull 1 deg down along the bed, as a dragline's drag ropes run down from the bucket to the
//! fairlead at the machine's base; the hitch height gives the former horizontal ropes). The ropes
//! start at their rest length (no tension; until session 5 the rest length was 5 m, not the
//! sloping rope's 5.0008 m, a 30 N pull at the start), and a winch reels both in: its rope speed
//! rises linearly from 0 to the rope speed over `--winch-ramp-s` (default 0.2 s, about two periods
//! of the bucket's 11 Hz oscillation on the two ropes, `2 pi / sqrt(2 k / m)` = 0.09 s, so the start
//! is quasi-static: 10 to 50 mm of rope at the fidelities' speeds; 0 gives the former full speed from
//! the first step, whose dashpots pulled 430 N at once), then constant. All six
//! degrees of freedom are free: the paper says the motion is predominantly 2D (little roll and yaw);
//! here the two ropes and the bed hold roll and yaw, and their largest values are reported. The bucket
//! touches only the grains (no bucket-wall contact), so `min_floor_clearance_m` reports how close it
//! came to the bed's floor.
//!
//! **Measured** every `--sample-mm` of rope at full speed (the same time interval through the
//! ramp), until the lip has travelled the drag distance `--drag-mm` (the winch stops at the first
//! sample past it; a bucket held back stops after [`ROPE_CAP`] times that of rope, with
//! `drag_distance_reached` 0): `drag_distance_m` (the lip's travel along x, the bucket's displacement:
//! the paper's 1 m is "three bucket lengths"; `rope_in_m` is the rope reeled in, which runs ahead of it
//! by the ropes' stretch and the pitching: 1 m of rope moved the paper run's lip 0.90 m),
//! `pitch_deg` (the angle of the bucket's forward axis above the horizontal: positive nose (lip) up,
//! negative when it digs in), `drag_force_n` (the sum of both rope tensions, averaged over the sample),
//! `payload_kg` (clumps whose centre of mass is inside the bucket's 300 x 300 x 175 mm box, in its
//! frame), the lip's height over its start, roll and yaw. The momentum balance of the body over the
//! drag (rope, contact and weight impulse against its momentum change, as mean forces) is reported,
//! and so are `end_wall_force_final_n` (the grains' push on the bed's end wall over the last sample:
//! the paper run's 1106 N at 1 m says its bulldozed heap was pressed against it) and
//! `start_peak_force_n` (the largest step's total tension while the lip has moved less
//! than 20 mm: the start's jerk) and `tipping_rope_force_n` ([`tipping_rope_force`]: the pull above
//! which the ropes' moment about the teeth's tips exceeds the empty bucket's weight's).
//!
//! **Fidelity.** `paper`: grains at their sieve sizes, a 200 mm deep bed, 1 m of drag at 100 mm/s (our
//! choice: the paper's rope speed is not in our copy). `standard`: grains x1.25, 150 mm bed, 1 m at
//! 250 mm/s. `quick`: grains x2 (19-75 mm), 120 mm flat bed, 400 mm wide, 350 mm at 500 mm/s. The drag
//! damping is 0.2 (section 2.3, bucket modelling) at every fidelity. Standard ran in session 7 (about
//! 30 min of CPU) and paper in sessions 11-13 (about 4 h of CPU); the README has both.
//!
//! **What the quick runs gave** (release, 2026-12-16, 2 cores shared with other jobs: CPU time is the
//! measure; the README has the table). The flat-floored bucket on the shaped bed rides up (pitch +2.8
//! deg at 0.3 m, no payload; earlier: 60 mm hitch +3.9, 175 mm a nose-dive). With the 15-degree lip and
//! teeth on the flat quick bed with 300 mm of rope (seed 1) it digs: pitch -4 deg by 0.02 m, -7.6 at 0.2 m, -10.3 at
//! 0.28 m (the experiment: -6.5 at 0.3 m), the lip 57 mm down, drag force rising to 320-360 N by
//! 0.25-0.28 m, payload 0.67 kg at the end of the drag (capacity 8.3 kg): the bucket is filling, not full.
//! With seed 2 the same bucket rides up (+10.1 deg at 0.3 m). Without teeth it digs to -5.5 deg and comes up again (+1.4 at 0.3 m); without the lip it rides up
//! (+6.0). On quick's shaped bed (60 mm of gravel under the start) even the toothed lip rides up
//! (+9.4 deg); with grains x1.25 instead of x2 on that bed it digs (-4.5 deg at 0.2 m, 237 s CPU). The
//! 500 mm/s shortcut (earlier, flat-floored bucket): 100 mm/s gives a mean drag force of 20.9 N instead
//! of 32.7 N and a pitch at 0.3 m of 2.8 deg instead of 3.0 deg. The drag reaches 0.28 m, not 0.3 m, of
//! lip travel for 0.3 m of rope (the ropes' stretch and the pitching), so `pitch_at_0_3m_deg` is null:
//! quick's default drag is now 350 mm (of rope until session 13, of lip travel since: about 440 mm of
//! rope with seed 1, the bucket tipping forward to -60 deg). On that (longer, so differently filled) default bed seeds 1
//! and 3 dig (-3.7 and -7.6 deg at 0.2 m) and then tip over forward about the teeth once the drag force
//! reaches 300-400 N (-42 and -69 deg by 0.29 and 0.26 m; payload 0.06 and 1.14 kg): the ropes pull
//! 105 mm above the teeth's tips. A 40 mm hitch rides up with seeds 1 and 2 (+8, +13 deg at 0.3 m) and
//! digs with seed 3 (-17 deg). With only drag ropes (no hoist and dump ropes) the coarse quick bed leaves
//! the bucket between riding up and tipping over; the hitch height decides.
//!
//! Session 5 (the ropes at rest length, the 0.2 s winch ramp; the README's table): the ramp takes
//! the start's peak from 400 N to 40-130 N; seeds 1-3 then all dig (-8 to -18 deg at 0.2 m) and tip
//! over by 0.27-0.29 m once the drag force passes 300 N, against a tipping force of 182 N. A 20 mm
//! hitch (506 N) rides up with two seeds, twice the mass (364 N) delays the tip-over or rides up, a
//! high fairlead changes nothing, and at 100 mm/s the peak force is half and the bucket still tips
//! over (seeds 1-3, at 175-229 N: the static tipping force). Grains x1.5 (seed 1) neither dig
//! deep nor tip over.
//!
//! Outputs: `dragline.csv`, `pitch.png` (Figure 23), `drag_force.png` (Figure 24), `payload.png`
//! (Figure 25), `vtk/dragline.pvd` (particles) and `vtk/dragline_walls.pvd` (bed walls, raised floor and
//! bucket).
//!
//! **Checkpoints.** `--checkpoint-every S` writes a program checkpoint
//! ([`Experiment::save_checkpoint`]) every S seconds of drag: the world (grains, contacts, the bucket's
//! body with its ropes and their winch state) and the drag's protocol state (the series so far, the
//! momentum sums, the extremes of roll, yaw and clearance, the start's peak force, the VTK frames
//! written, and the fill's measurements). `--resume FILE` rebuilds the scene (walls, raised floor,
//! bucket, ropes, drag damping) without filling, restores the state and continues: the report's
//! metrics and `dragline.csv` are the same bits as the uninterrupted run's
//! (`dragline_3d_cli::resumed_drag_gives_the_same_bits`). The fill is not checkpointed (a kill
//! there starts again), but a fresh run's first checkpoint comes with the drag's first sample, so a
//! finished fill is kept.

use crate::cli::CommonArgs;
use crate::drag::{check_drag_damping, highest_top, mm_or, value_at};
use crate::error::{ExperimentError, Result, ResultExt};
use crate::experiment::{continued_vtk_series, saved_frames, Experiment, SavedFrame};
use crate::lab::{Lab, SettleCriteria};
use crate::materials::BulkMaterial;
use crate::output::vtk::{CellTag, PolyMesh};
use crate::output::LinePlot;
use crate::report::Report;
use crate::validate::{parse_finite, parse_positive};
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{SampleTarget, ShapeDistribution, SizeDistribution};
use dem::dem_integrator::LocalDamping;
use dem::dem_walls::bucket::{
    dragline_bucket_3d, dragline_bucket_3d_digging, push_grid, DraglineLip, BUCKET_3D_HEIGHT,
    BUCKET_3D_LENGTH, BUCKET_3D_LIP_LENGTH, BUCKET_3D_WIDTH,
};
use dem::dem_walls::{MeshGeometry, MeshWall};
use dem::prelude::*;
use dem::{Body, Rope};
use glam::{DQuat, DVec3};
use std::sync::Arc;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "dragline_3d";

/// Gravity, m/s^2.
pub const G: f64 = 9.81;

/// Density of the bucket's steel plates, kg/m^3.
pub const STEEL_DENSITY: f64 = 7850.0;

/// Length of each drag rope from the hitch to its anchor at the start, m.
pub const ROPE_LENGTH: f64 = 5.0;

/// Damping ratio of the two ropes on the bucket's mass.
pub const ROPE_DAMPING_RATIO: f64 = 0.7;

/// Gap between the back wall and the bucket's heel at the start, m.
pub const HEEL_GAP: f64 = 0.05;

/// Room ahead of the lip at the end of the drag, m (the default bed length keeps it).
pub const ROOM_AHEAD: f64 = 0.2;

/// The raised floor under the start: its depth below the level as a fraction of the bed depth.
pub const START_DEPTH_FRACTION: f64 = 0.5;

/// The flags of `dragline_3d`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "dragline_3d",
    version,
    about = "3D dragline bucket: a dynamic bucket pulled by two ropes through gravel (Coetzee & Els 2009, section 6)",
    after_help = "Checkpoints: --checkpoint-every S saves the drag (the series, momentum sums, extremes, the bucket with its ropes and winch, VTK frames) every S s of simulated time; --resume FILE continues it with the same bits. The fill is not checkpointed (a kill there restarts the run), but the first checkpoint comes with the drag's first sample, so a finished fill is kept."
)]
pub struct Dragline3dCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Rope (winch) speed, mm/s [default: 500 quick, 250 standard, 100 paper].
    #[arg(long, value_name = "MM_PER_S", value_parser = parse_positive)]
    pub rope_speed_mm_s: Option<f64>,
    /// Drag distance: the lip's travel at which the winch stops, mm [default: 350 quick, 1000 standard
    /// and paper]; a drag that has not got there after 1.5 times this of rope stops there.
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub drag_mm: Option<f64>,
    /// Bed length, mm [default: 50 + 300 (bucket) + drag + 200].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub bed_length_mm: Option<f64>,
    /// Bed width, mm [default: 400 quick, 450 standard and paper].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub bed_width_mm: Option<f64>,
    /// Bed depth (the level of the top), mm [default: 120 quick, 150 standard, 200 paper].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub bed_depth_mm: Option<f64>,
    /// Factor on every sieve size of the gravel [default: 2 quick, 1.25 standard, 1 paper].
    #[arg(long, value_name = "FACTOR", value_parser = parse_positive)]
    pub grain_scale: Option<f64>,
    /// Bucket mass, kg [default: its plates as --plate-mm steel].
    #[arg(long, value_name = "KG", value_parser = parse_positive)]
    pub bucket_mass_kg: Option<f64>,
    /// Thickness of the bucket's steel plates, mm (sets the default mass and the inertia's shape).
    #[arg(long, value_name = "MM", default_value_t = 4.0, value_parser = parse_positive)]
    pub plate_mm: f64,
    /// Height of the rope hitches above the bucket's floor, mm (0 < h <= 175; default: mid-height of
    /// the side plates).
    #[arg(long, value_name = "MM", default_value_t = 87.5, value_parser = parse_positive)]
    pub hitch_height_mm: f64,
    /// Attack angle of the bucket's lip below its floor, degrees in [0, 60] (the lip is 40 mm long).
    #[arg(long, value_name = "DEG", default_value_t = 15.0, value_parser = parse_finite)]
    pub lip_attack_deg: f64,
    /// No lip and no teeth: the flat-floored bucket `dragline_bucket_3d`.
    #[arg(long)]
    pub no_lip: bool,
    /// A lip without teeth.
    #[arg(long)]
    pub no_teeth: bool,
    /// Height of the fairlead (the ropes' anchors, 5 m ahead) above the bucket's floor at the start,
    /// mm (0: at the bed's surface, the ropes pull slightly down; the hitch height: horizontal ropes).
    #[arg(long, value_name = "MM", default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub fairlead_height_mm: f64,
    /// Time over which the winch's rope speed rises linearly from 0 to the rope speed, s (0: full
    /// speed at once, a jerk through the ropes' dashpots).
    #[arg(long, value_name = "S", default_value_t = 0.2, value_parser = crate::validate::parse_non_negative)]
    pub winch_ramp_s: f64,
    /// Axial stiffness of each rope, N/m.
    #[arg(long, value_name = "N_PER_M", default_value_t = 2e4, value_parser = parse_positive)]
    pub rope_stiffness_n_per_m: f64,
    /// Rope reeled in between samples of the series, mm.
    #[arg(long, value_name = "MM", default_value_t = 5.0, value_parser = parse_positive)]
    pub sample_mm: f64,
    /// PFC local damping during the drag, 0 <= alpha < 1 (the paper: 0.2).
    #[arg(long, value_name = "ALPHA", default_value_t = 0.2, value_parser = parse_finite)]
    pub drag_damping: f64,
    /// A flat bed floor instead of the shaped one (raised under the start) [default: flat at quick,
    /// shaped at standard and paper].
    #[arg(long, conflicts_with = "shaped_bed")]
    pub flat_bed: bool,
    /// The shaped bed floor (raised under the start) even at quick.
    #[arg(long)]
    pub shaped_bed: bool,
    /// Depth of the bucket's floor below the bed's level at the start, mm (its seat is carved out of
    /// the bed: 0 sets it on the levelled surface).
    #[arg(long, value_name = "MM", default_value_t = 0.0, value_parser = crate::validate::parse_non_negative)]
    pub seat_depth_mm: f64,
}

/// The scene's sizes and protocol, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct DraglineSpec {
    /// Rope speed, m/s.
    pub speed: f64,
    /// Drag distance: the lip's travel along x at which the drag stops, m.
    pub drag: f64,
    /// Bed length, width and depth, m.
    pub bed: DVec3,
    /// Factor on the sieve sizes.
    pub grain_scale: f64,
    /// Bucket mass, kg.
    pub bucket_mass: f64,
    /// Plate thickness, m.
    pub plate: f64,
    /// Hitch height above the bucket floor, m.
    pub hitch: f64,
    /// The lip and teeth (`None`: the flat-floored bucket).
    pub lip: Option<DraglineLip>,
    /// Height of the ropes' anchors above the bucket's floor at the start, m.
    pub fairlead: f64,
    /// Rope stiffness, N/m (each).
    pub rope_stiffness: f64,
    /// Winch ramp time (rope speed rising linearly from 0), s.
    pub winch_ramp: f64,
    /// Rope reeled in between samples, m.
    pub sample: f64,
    /// Local damping during the drag.
    pub drag_damping: f64,
    /// Shaped (raised start) floor.
    pub shaped: bool,
    /// Depth of the bucket's floor below the level at the start, m.
    pub seat: f64,
    /// Assumed solid fraction of the settled bed (sizes the sample only).
    pub packing_fraction: f64,
    /// Solid fraction of the loose sample in its rain box.
    pub loose_fraction: f64,
}

impl DraglineSpec {
    /// The spec of the flags at the run's fidelity; flags wrong on their own exit 2, sizes that cannot
    /// hold the drag exit 1.
    pub fn from_cli(exp: &Experiment, cli: &Dragline3dCli) -> Result<Self> {
        let f = exp.fidelity();
        check_drag_damping(cli.drag_damping)?;
        if cli.hitch_height_mm > BUCKET_3D_HEIGHT * 1e3 {
            return Err(ExperimentError::bad_flag(
                "--hitch-height-mm",
                cli.hitch_height_mm,
                "must be at most the bucket's 175 mm side height",
            ));
        }
        if !(0.0..=60.0).contains(&cli.lip_attack_deg) {
            return Err(ExperimentError::bad_flag(
                "--lip-attack-deg",
                cli.lip_attack_deg,
                "must be in [0, 60]",
            ));
        }
        let lip = (!cli.no_lip).then_some(DraglineLip {
            attack_deg: cli.lip_attack_deg,
            length: BUCKET_3D_LIP_LENGTH,
            teeth: !cli.no_teeth,
        });
        let mm = |v: Option<f64>, q: f64, s: f64, p: f64| mm_or(f, v, q, s, p);
        let drag = mm(cli.drag_mm, 0.35, 1.0, 1.0);
        let need = HEEL_GAP + BUCKET_3D_LENGTH + drag;
        let length = cli.bed_length_mm.map_or(need + ROOM_AHEAD, |x| x * 1e-3);
        let width = mm(cli.bed_width_mm, 0.4, 0.45, 0.45);
        let depth = mm(cli.bed_depth_mm, 0.12, 0.15, 0.2);
        let plate = cli.plate_mm * 1e-3;
        let spec = Self {
            speed: mm(cli.rope_speed_mm_s, 0.5, 0.25, 0.1),
            drag,
            bed: DVec3::new(length, width, depth),
            grain_scale: cli.grain_scale.unwrap_or(f.choose(2.0, 1.25, 1.0)),
            bucket_mass: cli
                .bucket_mass_kg
                .unwrap_or_else(|| plate_area(lip.as_ref()) * plate * STEEL_DENSITY),
            plate,
            hitch: cli.hitch_height_mm * 1e-3,
            lip,
            fairlead: cli.fairlead_height_mm * 1e-3,
            rope_stiffness: cli.rope_stiffness_n_per_m,
            winch_ramp: cli.winch_ramp_s,
            sample: cli.sample_mm * 1e-3,
            drag_damping: cli.drag_damping,
            // quick's raised start would leave 60 mm of bed, less than its largest (75 mm) grains
            shaped: cli.shaped_bed || (!cli.flat_bed && f.choose(false, true, true)),
            seat: cli.seat_depth_mm * 1e-3,
            packing_fraction: 0.6,
            loose_fraction: 0.1,
        };
        let reach = spec.lip.map_or(0.0, |l| l.reach());
        if length < need + reach + 0.05 {
            return Err(ExperimentError::impossible(format!(
                "bed length {} mm leaves {:.0} mm in front of the lip's teeth at the end of a {} mm \
                 drag: at least 50 mm are needed",
                length * 1e3,
                (length - need - reach) * 1e3,
                drag * 1e3
            )));
        }
        if spec.seat > 0.5 * depth * START_DEPTH_FRACTION {
            return Err(ExperimentError::impossible(format!(
                "--seat-depth-mm {} is more than half the {:.0} mm of bed under the bucket's start",
                cli.seat_depth_mm,
                depth * START_DEPTH_FRACTION * 1e3
            )));
        }
        if width < BUCKET_3D_WIDTH + 0.04 {
            return Err(ExperimentError::impossible(format!(
                "bed width {} mm: the 300 mm bucket needs at least 340 mm (20 mm each side)",
                width * 1e3
            )));
        }
        Ok(spec)
    }

    /// The lip's x at the start, m.
    pub fn lip_start(&self) -> f64 {
        HEEL_GAP + BUCKET_3D_LENGTH
    }

    /// Height of the floor at x, m: the raised start (half the depth below the level up to the lip's
    /// start), a ramp one bucket length long, then 0 (a flat bed: 0 everywhere).
    pub fn floor_at(&self, x: f64) -> f64 {
        if !self.shaped {
            return 0.0;
        }
        let top = self.bed.z * (1.0 - START_DEPTH_FRACTION);
        let (a, b) = (self.lip_start(), self.lip_start() + BUCKET_3D_LENGTH);
        if x <= a {
            top
        } else if x >= b {
            0.0
        } else {
            top * (b - x) / (b - a)
        }
    }

    /// Volume of the bed below the level, m^3.
    pub fn bed_volume(&self) -> f64 {
        let (l, w, h) = (self.bed.x, self.bed.y, self.bed.z);
        let raised = if self.shaped {
            let top = h * (1.0 - START_DEPTH_FRACTION);
            top * (self.lip_start() + 0.5 * BUCKET_3D_LENGTH)
        } else {
            0.0
        };
        (l * h - raised) * w
    }

    /// The gravel shapes with their sieve sizes times the grain scale.
    pub fn shapes(&self) -> Result<ShapeDistribution<D3>> {
        let err = |e: dem::dem_clump::ClumpError| ExperimentError::impossible(e.to_string());
        let sizes: Vec<f64> = builtin::GRAVEL_SIEVES
            .iter()
            .map(|s| s * self.grain_scale)
            .collect();
        let size = SizeDistribution::sieve(sizes, builtin::GRAVEL_PASSING.to_vec()).map_err(err)?;
        ShapeDistribution::new(
            [
                builtin::gravel_elongated(),
                builtin::gravel_pyramid(),
                builtin::gravel_flat(),
                builtin::gravel_sphere(),
            ]
            .into_iter()
            .zip(builtin::GRAVEL_FRACTIONS)
            .map(|(t, f)| (t, f, size.clone()))
            .collect(),
        )
        .map_err(err)
    }
}

/// The bucket's plates (floor, two sides, back, and the lip if any) in its lip frame:
/// `(corner, u, v)`, each the parallelogram `corner + s u + t v`. The teeth are left out of the
/// mass (4 x 0.45e-3 m^2, 0.7 % of the plates' area).
fn plates(lip: Option<&DraglineLip>) -> Vec<(DVec3, DVec3, DVec3)> {
    let (l, w, h) = (BUCKET_3D_LENGTH, BUCKET_3D_WIDTH, BUCKET_3D_HEIGHT);
    let rear_left = DVec3::new(-l, -0.5 * w, 0.0);
    let (x, y, z) = (DVec3::X * l, DVec3::Y * w, DVec3::Z * h);
    let mut p = vec![
        (rear_left, x, y),
        (rear_left, x, z),
        (rear_left + y, x, z),
        (rear_left, y, z),
    ];
    if let Some(lip) = lip {
        p.push((
            DVec3::new(0.0, -0.5 * w, 0.0),
            lip.direction() * lip.length,
            y,
        ));
    }
    p
}

/// Area of the bucket's plates, m^2 (0.2475: floor 0.09, sides 2 x 0.0525, back 0.0525; a lip
/// adds its 0.012).
pub fn plate_area(lip: Option<&DraglineLip>) -> f64 {
    plates(lip)
        .iter()
        .map(|(_, u, v)| u.cross(*v).length())
        .sum()
}

/// Centre of mass (m, lip frame) and inertia tensor about it (kg m^2, lip frame axes) of the
/// bucket's plates as thin uniform plates of total mass `mass`: the midpoint rule on a 60 x 60 grid
/// of each plate (relative error of the moments about 1e-4, the grid's `h^2 / 12` per plate; the
/// plate thickness's own `t^2 / 12` terms, 1e-4 relative for 4 mm, are left out).
pub fn plate_mass_properties(mass: f64, lip: Option<&DraglineLip>) -> (DVec3, [[f64; 3]; 3]) {
    let n = 60;
    let area = plate_area(lip);
    let mut points = Vec::with_capacity(5 * n * n);
    for (c, u, v) in plates(lip) {
        let dm = mass * u.cross(v).length() / area / (n * n) as f64;
        for i in 0..n {
            for j in 0..n {
                let s = (i as f64 + 0.5) / n as f64;
                let t = (j as f64 + 0.5) / n as f64;
                points.push((c + u * s + v * t, dm));
            }
        }
    }
    let com = points.iter().map(|(x, m)| *x * *m).sum::<DVec3>() / mass;
    let mut t = [[0.0; 3]; 3];
    for (x, m) in &points {
        let r = (*x - com).to_array();
        let r2 = r.iter().map(|a| a * a).sum::<f64>();
        for a in 0..3 {
            for b in 0..3 {
                let d = if a == b { r2 } else { 0.0 };
                t[a][b] += m * (d - r[a] * r[b]);
            }
        }
    }
    // exact symmetry (the sums above are symmetric up to rounding)
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        let s = 0.5 * (t[a][b] + t[b][a]);
        t[a][b] = s;
        t[b][a] = s;
    }
    (com, t)
}

/// The drag's series (one entry per sample).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DraglineSeries {
    /// Time since the drag started, s.
    pub time: Vec<f64>,
    /// Drag distance (the lip's travel along x), m.
    pub distance: Vec<f64>,
    /// Pitch, degrees, positive nose up.
    pub pitch: Vec<f64>,
    /// Roll, degrees (the side axis's angle above the horizontal, positive left side up).
    pub roll: Vec<f64>,
    /// Yaw, degrees (positive towards +y).
    pub yaw: Vec<f64>,
    /// Sum of the two rope tensions averaged over the sample, N.
    pub force: Vec<f64>,
    /// Payload, kg.
    pub payload: Vec<f64>,
    /// Lip height over its start, m (negative: the bucket has dug in).
    pub lip_height: Vec<f64>,
}

/// Pitch, roll and yaw (degrees) of a body whose given frame is world-aligned at the start.
fn attitude(b: &Body<D3>) -> (f64, f64, f64) {
    let q = b.state.orientation * b.principal_axes.inverse();
    let fwd = q * DVec3::X;
    let side = q * DVec3::Y;
    (
        fwd.z.clamp(-1.0, 1.0).asin().to_degrees(),
        side.z.clamp(-1.0, 1.0).asin().to_degrees(),
        fwd.y.atan2(fwd.x).to_degrees(),
    )
}

/// The ropes' resultant force on the body at its current state, N.
fn rope_force(b: &Body<D3>) -> DVec3 {
    b.ropes
        .iter()
        .map(|r| {
            let d = r.anchor - b.world_point(r.body_point);
            d.normalize_or_zero() * r.tension
        })
        .sum()
}

/// The total horizontal rope pull (N) at which the ropes' moment about the lowest point of the
/// lip (the teeth's tips; the floor's front edge without a lip) equals the empty bucket's weight's,
/// the bucket flat and resting on that point alone: `W (x_tip - x_com) / (z_hitch - z_tip)`, lip
/// frame (`com`, m). Above it a bucket held only at its tips tips over forward (nose down) unless
/// the grains under its floor or inside it hold it back; 182 N for the default bucket (8.15 kg,
/// hitch 87.5 mm, tips 68 mm ahead of and 18 mm below the lip's root, centre of mass 173 mm behind
/// it).
pub fn tipping_rope_force(spec: &DraglineSpec, com: DVec3) -> f64 {
    let (reach, drop) = spec.lip.map_or((0.0, 0.0), |l| (l.reach(), l.drop()));
    spec.bucket_mass * G * (reach - com.x) / (spec.hitch + drop)
}

/// The two static plates of the raised floor (top and ramp), normals up.
fn ramp_mesh(spec: &DraglineSpec) -> Result<MeshGeometry> {
    let (a, b) = (spec.lip_start(), spec.lip_start() + BUCKET_3D_LENGTH);
    let top = spec.floor_at(0.0);
    let w = spec.bed.y;
    let (mut vs, mut ts) = (Vec::new(), Vec::new());
    let y = DVec3::Y * w;
    push_grid(
        &mut vs,
        &mut ts,
        DVec3::new(0.0, -0.5 * w, top),
        DVec3::X * a,
        y,
        4,
        4,
    );
    push_grid(
        &mut vs,
        &mut ts,
        DVec3::new(a, -0.5 * w, top),
        DVec3::new(b - a, 0.0, -top),
        y,
        4,
        4,
    );
    MeshGeometry::triangles(vs, ts).impossible("raised floor mesh")
}

/// The triangles of a mesh wall in the world, for VTK.
fn add_mesh(pm: &mut PolyMesh, index: usize, wall: &MeshWall<D3>) -> Result<()> {
    let verts: Vec<DVec3> = wall
        .geometry
        .vertices()
        .iter()
        .map(|&v| wall.point_to_world(v))
        .collect();
    pm.add_triangles(
        CellTag::wall(index, wall.force),
        &verts,
        wall.geometry.elements(),
    )?;
    Ok(())
}

/// The fill as measured, and where the bucket starts: what a resumed drag needs of the fill.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct FillSummary {
    /// Steps of the rain and first settling (the levelled bed's world starts again at step 0).
    fill_steps: u64,
    /// Simulated time of the rain and both settlings, s.
    fill_time: f64,
    /// Both settlings met their criterion.
    settled: bool,
    /// Mass of the levelled bed, kg, and its clumps.
    bed_mass: f64,
    clumps: usize,
    /// Clumps rained and removed from the bucket's seat.
    rained: usize,
    carved: usize,
    /// Bulk density ahead of the bucket's start, kg/m^3.
    bulk_density: f64,
    /// The lip's start, m.
    lip0: DVec3,
}

/// What a checkpoint of the drag holds beside the world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct DraglineState {
    fill: FillSummary,
    /// Time step, s; simulated time and step count at the start of the drag.
    dt: f64,
    drag_t0: f64,
    drag_s0: u64,
    /// The lip's position (m) and the body's velocity (m/s) at the start of the drag.
    lip_start: DVec3,
    v0: DVec3,
    /// The next sample's index.
    next_sample: u64,
    series: DraglineSeries,
    /// Sums of the ropes', contacts' and resultant forces over the steps so far (the first with
    /// weight 1/2), N, and the last step's forces, N (Verlet's momentum balance, closed at the end).
    impulse: [DVec3; 3],
    last: [DVec3; 3],
    /// Largest roll and yaw magnitudes, deg; smallest clearance of the bucket over the bed's floor, m.
    max_roll: f64,
    max_yaw: f64,
    min_clearance: f64,
    /// Largest step's total rope tension while the lip has travelled less than
    /// [`START_TRAVEL`], N.
    start_peak: f64,
    /// Drag distance of the next VTK frame, m, and the frames written.
    next_frame: f64,
    frames: Vec<SavedFrame>,
}

/// Index of the bed's end wall (the plane at x = bed length, ahead of the bucket) among the walls.
const END_WALL: usize = 2;

/// The lip's travel (m) within which the start's peak rope force is taken.
pub const START_TRAVEL: f64 = 0.02;

/// The most rope a drag reels in, as a multiple of its drag distance: a bucket whose lip has not
/// travelled the drag distance by then (held back, or turned over) stops there, and the report says so.
pub const ROPE_CAP: f64 = 1.5;

/// Whether the drag stops after sample `k` (0 is the start), the lip having travelled `travel` (m) of
/// the drag distance `drag` (m), with at most `cap` samples: `Some(true)` when the lip got there,
/// `Some(false)` at the rope cap, `None` to go on.
pub fn drag_stop(k: u64, travel: f64, drag: f64, cap: u64) -> Option<bool> {
    if k == 0 {
        None
    } else if travel >= drag {
        Some(true)
    } else if k >= cap {
        Some(false)
    } else {
        None
    }
}

/// The winch's rope speed (m/s) at time `t` (s) after the start of the drag: rising linearly from 0
/// to `speed` over `ramp` seconds, then constant (`ramp = 0`: full speed at once).
pub fn winch_speed_at(speed: f64, ramp: f64, t: f64) -> f64 {
    if ramp > 0.0 && t < ramp {
        speed * (t / ramp).max(0.0)
    } else {
        speed
    }
}

/// Rope reeled in (m) by time `t` (s) after the start of the drag at [`winch_speed_at`]'s speed.
pub fn reeled_at(speed: f64, ramp: f64, t: f64) -> f64 {
    if ramp > 0.0 && t < ramp {
        0.5 * speed * t.max(0.0).powi(2) / ramp
    } else {
        speed * (t - 0.5 * ramp)
    }
}

/// Sets the winch of each rope of body `b` to reel in at `speed` (m/s) from world time `t` (s) on,
/// keeping the rest length `l0(t) = rest_length + winch_speed t` continuous at `t`.
fn set_winch(lab: &mut Lab<D3>, b: usize, speed: f64, t: f64) -> Result<()> {
    let body = lab
        .world
        .body_mut(b)
        .ok_or_else(|| ExperimentError::run_failed("the bucket body is missing"))?;
    for r in &mut body.ropes {
        let w = -speed;
        if w != r.winch_speed {
            r.rest_length += (r.winch_speed - w) * t;
            r.winch_speed = w;
        }
    }
    Ok(())
}

/// The drag bed rained, settled, levelled, the bucket's seat carved and settled again; the
/// levelled bed's lab (a new world) and what was measured.
fn fill_bed(
    exp: &Experiment,
    mut lab: Lab<D3>,
    spec: &DraglineSpec,
    material: &BulkMaterial,
) -> Result<(Lab<D3>, FillSummary)> {
    let (l, w, h) = (spec.bed.x, spec.bed.y, spec.bed.z);
    // the fill: a loose sample above the box (10 % more than the level needs), rained and settled
    let solid = 1.1 * spec.packing_fraction * spec.bed_volume();
    let box_height = solid / (spec.loose_fraction * l * w);
    let above = spec.floor_at(0.0) + 0.005;
    let region = lab.region_above(
        DVec3::new(0.0, -0.5 * w, 0.0),
        DVec3::new(l, 0.5 * w, 0.0),
        above,
        above + box_height,
    );
    let target = SampleTarget::Mass(solid * material.particle_density);
    let progress = exp.progress(3, "filling the drag bed");
    let shapes = spec.shapes()?;
    let rained = lab.rain_shapes(&shapes, &region, target, exp.seed())?;
    let fall = (2.0 * (box_height + above) / ((1.0 - material.local_damping) * G)).sqrt();
    let fill = lab.settle(
        &SettleCriteria {
            speed: 0.05,
            min_time: fall,
            max_time: fall + 0.5,
            check_every: 200,
        },
        |_| Ok(()),
    )?;
    progress.set_position(1);
    let (fill_steps, fill_time) = (lab.world.steps(), lab.world.time());
    // level and carve the bucket's seat: remove the clumps whose centre of mass is above the level
    // and those with a member reaching above the level inside the bucket's footprint (the bucket is
    // set down flat on the levelled bed), then settle again
    let (bl, bw) = (BUCKET_3D_LENGTH, BUCKET_3D_WIDTH);
    let x_lip = spec.lip_start();
    // the lip's notch: ahead of the floor, the lip (and teeth) reach down to `drop` below it
    let (reach, drop) = spec.lip.map_or((0.0, 0.0), |l| (l.reach(), l.drop()));
    let mut carve = vec![false; lab.world.clumps().len()];
    {
        let p = &lab.world.particles;
        for i in 0..p.len() {
            let (x, r) = (p.position[i], p.radius[i]);
            let across = x.y.abs() <= 0.5 * bw + r;
            let under = (x_lip - bl - r..=x_lip + r).contains(&x.x) && across;
            let ahead = reach > 0.0 && (x_lip..=x_lip + reach + r).contains(&x.x) && across;
            let top = x.z + r;
            let cut = (under && top > h - spec.seat) || (ahead && top > h - spec.seat - drop);
            if cut && (p.body[i] as usize) < carve.len() {
                carve[p.body[i] as usize] = true;
            }
        }
    }
    let carved = carve.iter().filter(|&&c| c).count();
    let mut lab = lab.keep_clumps(|k, b| b.position.z <= h && !carve[k])?;
    let level = lab.settle(
        &SettleCriteria {
            speed: 0.05,
            min_time: 0.05,
            max_time: 0.3,
            check_every: 200,
        },
        |_| Ok(()),
    )?;
    progress.set_position(2);
    // the bed's bulk density: the mass ahead of the bucket's start over the volume there below the
    // level (the raised floor's part left out), by slices 1 mm long
    let slices = ((l - x_lip) / 1e-3).ceil().max(1.0) as usize;
    let dx = (l - x_lip) / slices as f64;
    let ahead_volume: f64 = (0..slices)
        .map(|i| (h - spec.floor_at(x_lip + (i as f64 + 0.5) * dx)) * dx * w)
        .sum();
    let bulk_density =
        lab.mass_in_box(DVec3::new(x_lip, -0.5 * w, 0.0), DVec3::new(l, 0.5 * w, h)) / ahead_volume;
    // the bucket on the surface: its floor 1 mm above the highest grain under it, the lip's lowest
    // point 1 mm above the highest grain ahead of the floor
    let under = highest_top(
        &lab.world.particles,
        DVec3::new(x_lip - bl, -0.5 * bw, 0.0),
        DVec3::new(x_lip, 0.5 * bw, 0.0),
    );
    let under_lip = if reach > 0.0 {
        highest_top(
            &lab.world.particles,
            DVec3::new(x_lip, -0.5 * bw, 0.0),
            DVec3::new(x_lip + reach, 0.5 * bw, 0.0),
        ) + drop
    } else {
        0.0
    };
    progress.finish();
    let summary = FillSummary {
        fill_steps,
        fill_time: fill_time + level.time,
        settled: fill.settled && level.settled,
        bed_mass: lab.clump_mass(),
        clumps: lab.world.clumps().len(),
        rained,
        carved,
        bulk_density,
        lip0: DVec3::new(x_lip, 0.0, under.max(under_lip) + 0.001),
    };
    Ok((lab, summary))
}

/// Runs the program: the body of `main`.
pub fn run_dragline_3d(exp: &mut Experiment, cli: &Dragline3dCli) -> Result<Report> {
    exp.common().dim_among(3, &[3])?;
    let spec = DraglineSpec::from_cli(exp, cli)?;
    let material = BulkMaterial::gravel();
    let mut lab = Lab::<D3>::new(&material, material.particle_density)?;
    let steel = lab.steel;
    let (l, w, h) = (spec.bed.x, spec.bed.y, spec.bed.z);
    lab.add_plane(DVec3::ZERO, DVec3::Z, steel)?;
    lab.add_plane(DVec3::ZERO, DVec3::X, steel)?;
    lab.add_plane(DVec3::new(l, 0.0, 0.0), -DVec3::X, steel)?;
    lab.add_plane(DVec3::new(0.0, -0.5 * w, 0.0), DVec3::Y, steel)?;
    lab.add_plane(DVec3::new(0.0, 0.5 * w, 0.0), -DVec3::Y, steel)?;
    if spec.shaped {
        let ramp = MeshWall::<D3>::new(Arc::new(ramp_mesh(&spec)?), steel)
            .impossible("raised floor")?
            .rigid();
        lab.world.add_mesh_wall(ramp).run_failed("raised floor")?;
    }

    // the key: the flags (less the common ones that do not change the results) and the scene they
    // resolve to, so that a binary whose defaults differ does not resume another scene's checkpoint
    let inputs = {
        let mut key = cli.clone();
        key.common = CommonArgs::default();
        crate::experiment::run_inputs(exp.common(), &(key, &spec, &material))
    };
    let resumed = exp.resume::<D3, _, DraglineState>(&inputs)?;
    // a resumed drag rebuilds the scene (walls, raised floor, bucket, ropes, drag damping) without the
    // fill; the checkpoint's world state is restored below
    let (mut lab, fill) = match &resumed {
        Some(r) => (lab, r.protocol.fill.clone()),
        None => fill_bed(exp, lab, &spec, &material)?,
    };
    let (bl, bw, bh) = (BUCKET_3D_LENGTH, BUCKET_3D_WIDTH, BUCKET_3D_HEIGHT);
    let lip0 = fill.lip0;

    // the bucket on the surface, carried by a free body pulled by two ropes
    let geometry = Arc::new(
        match spec.lip {
            Some(lip) => dragline_bucket_3d_digging(lip),
            None => dragline_bucket_3d(),
        }
        .impossible("bucket mesh")?,
    );
    let mesh = MeshWall::<D3>::new(geometry, steel)
        .impossible("bucket wall")?
        .rigid()
        .with_pose(lip0, DQuat::IDENTITY)
        .impossible("bucket pose")?;
    let mesh = lab.world.add_mesh_wall(mesh).run_failed("bucket wall")?;
    let (com, tensor) = plate_mass_properties(spec.bucket_mass, spec.lip.as_ref());
    let mut body =
        Body::<D3>::from_inertia_tensor(spec.bucket_mass, tensor, lip0 + com, DQuat::IDENTITY)
            .impossible("bucket body")?;
    // critical damping of the pair of ropes on the bucket's mass: 2 sqrt(2 k m), shared by the two
    let c = ROPE_DAMPING_RATIO * (2.0 * spec.rope_stiffness * spec.bucket_mass).sqrt();
    for side in [-0.5, 0.5] {
        let hitch = DVec3::new(0.0, side * bw, spec.hitch);
        // slack-free at rest length (the fairlead's drop makes it a little longer than
        // ROPE_LENGTH): no tension until the winch (set step by step in the drag, `set_winch`)
        // reels in
        let anchor = lip0 + DVec3::new(ROPE_LENGTH, side * bw, spec.fairlead);
        let rope = Rope::<D3>::new(
            hitch - com,
            anchor,
            spec.rope_stiffness,
            (anchor - (lip0 + hitch)).length(),
        )
        .and_then(|r| r.with_damping(c))
        .impossible("drag rope")?;
        body.ropes.push(rope);
    }
    let b = lab
        .world
        .add_body(body, &[mesh])
        .run_failed("bucket body")?;
    let (inside_lo, inside_hi) = (
        DVec3::new(-bl, -0.5 * bw, 0.0) - com,
        DVec3::new(0.0, 0.5 * bw, bh) - com,
    );
    let lip_point = -com;
    let damping = LocalDamping::new(spec.drag_damping).impossible("--drag-damping")?;
    lab.world.set_local_damping(Some(damping));
    let weight = DVec3::new(0.0, 0.0, -spec.bucket_mass * G);
    let total_force = |bd: &Body<D3>| bd.contact_force + rope_force(bd) + weight;

    // the drag
    let resumed_run = resumed.is_some();
    let mut st = match resumed {
        Some(r) => {
            lab.world.restore(r.world).run_failed("--resume")?;
            r.protocol
        }
        None => {
            let dt = lab.world.dt().run_failed("drag time step")?;
            let bd = &lab.world.bodies()[b];
            // Verlet's velocity update over the drag: m dv = dt (F_0 / 2 + F_1 + ... + F_N / 2)
            let first = [rope_force(bd), bd.contact_force, total_force(bd)];
            DraglineState {
                fill: fill.clone(),
                dt,
                drag_t0: lab.world.time(),
                drag_s0: lab.world.steps(),
                lip_start: bd.world_point(lip_point),
                v0: bd.state.velocity,
                next_sample: 0,
                series: DraglineSeries::default(),
                impulse: first.map(|f| 0.5 * f),
                last: [DVec3::ZERO; 3],
                max_roll: 0.0,
                max_yaw: 0.0,
                min_clearance: f64::INFINITY,
                start_peak: 0.0,
                next_frame: 0.0,
                frames: Vec::new(),
            }
        }
    };
    let (dt, drag_t0, lip_start) = (st.dt, st.drag_t0, st.lip_start);
    // a sample every `sample` of rope at full speed; the ramp takes half its time longer
    let per = ((spec.sample / spec.speed / dt).round() as u64).max(1);
    // samples for the drag distance's length of rope (the progress bar's length) and for the rope cap
    let samples_for =
        |rope: f64| ((rope / spec.speed + 0.5 * spec.winch_ramp) / (per as f64 * dt)).ceil() as u64;
    let (samples, cap) = (samples_for(spec.drag), samples_for(ROPE_CAP * spec.drag));
    let mut vtk = continued_vtk_series(exp, "dragline", &st.frames)?;
    let vtk_every = (spec.drag / 40.0).max(spec.sample);
    // a fresh run's first checkpoint comes with the drag's first sample: the fill is kept once done
    let mut checkpoints =
        exp.checkpoint_schedule_after_fill(drag_t0, resumed_run.then(|| lab.world.time()));
    let floor_clearance = |lab: &Lab<D3>| -> f64 {
        let wall = &lab.world.mesh_walls()[mesh];
        wall.geometry
            .vertices()
            .iter()
            .map(|&v| {
                let x = wall.point_to_world(v);
                x.z - spec.floor_at(x.x)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let progress = exp.progress(samples, "dragging the bucket");
    let mut end_push = None;
    // a sample past the drag distance or at the rope cap is the last (a checkpoint written there
    // resumes to the end at once)
    while st.next_sample == 0
        || st
            .series
            .distance
            .last()
            .is_some_and(|&d| drag_stop(st.next_sample - 1, d, spec.drag, cap).is_none())
    {
        let k = st.next_sample;
        st.next_sample = k + 1;
        let mut tension = 0.0;
        if k > 0 {
            let mut push = 0.0;
            for _ in 0..per {
                let t = lab.world.time();
                let u = winch_speed_at(spec.speed, spec.winch_ramp, t + 0.5 * dt - drag_t0);
                set_winch(&mut lab, b, u, t)?;
                lab.world.step().run_failed("drag step")?;
                let bd = &lab.world.bodies()[b];
                let step_tension = bd.ropes.iter().map(|r| r.tension).sum::<f64>();
                tension += step_tension;
                if bd.world_point(lip_point).x - lip_start.x < START_TRAVEL {
                    st.start_peak = st.start_peak.max(step_tension);
                }
                st.last = [rope_force(bd), bd.contact_force, total_force(bd)];
                for (i, f) in st.impulse.iter_mut().zip(st.last) {
                    *i += f;
                }
                push += lab.world.walls[END_WALL].force.x;
            }
            end_push = Some(push / per as f64);
            progress.set_position(k.min(samples));
        } else {
            tension = lab.world.bodies()[b]
                .ropes
                .iter()
                .map(|r| r.tension)
                .sum::<f64>();
        }
        let bd = &lab.world.bodies()[b];
        let (pitch, roll, yaw) = attitude(bd);
        if !pitch.is_finite() || !bd.state.position.is_finite() {
            return Err(ExperimentError::run_failed(format!(
                "the bucket's state became non-finite at {:.3} s of drag",
                lab.world.time() - drag_t0
            )));
        }
        st.max_roll = st.max_roll.max(roll.abs());
        st.max_yaw = st.max_yaw.max(yaw.abs());
        let lip = bd.world_point(lip_point);
        let series = &mut st.series;
        series.time.push(lab.world.time() - drag_t0);
        series.distance.push(lip.x - lip_start.x);
        series.pitch.push(pitch);
        series.roll.push(roll);
        series.yaw.push(yaw);
        series
            .force
            .push(tension / if k > 0 { per as f64 } else { 1.0 });
        series
            .payload
            .push(lab.world.mass_in_body_box(b, inside_lo, inside_hi));
        series.lip_height.push(lip.z - lip_start.z);
        st.min_clearance = st.min_clearance.min(floor_clearance(&lab));
        let d = lip.x - lip_start.x;
        let last = drag_stop(k, d, spec.drag, cap).is_some();
        if d >= st.next_frame || last {
            let mut pm = PolyMesh::new();
            let n_plain = lab.world.walls.len();
            for (j, m) in lab.world.mesh_walls().iter().enumerate() {
                add_mesh(&mut pm, n_plain + j, m)?;
            }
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
    let DraglineState {
        fill,
        drag_s0,
        v0,
        series,
        mut impulse,
        last,
        max_roll,
        max_yaw,
        min_clearance,
        start_peak,
        ..
    } = st;
    // close the trapezoid: the last step's force counts half
    for (i, f) in impulse.iter_mut().zip(last) {
        *i -= 0.5 * f;
    }
    // the grains' push on the bed's end wall over the last sample (the last step's if the run
    // resumed past it), N, + outward: a bulldozed heap pressed against it loads the bucket too
    let end_wall_force = end_push.unwrap_or(lab.world.walls[END_WALL].force.x);
    let drag_steps = lab.world.steps() - drag_s0;
    let duration = drag_steps as f64 * dt;
    let v1 = lab.world.bodies()[b].state.velocity;
    let m = spec.bucket_mass;
    // mean forces over the drag, N: the impulses over its duration
    let per_t = dt / duration.max(f64::MIN_POSITIVE);
    let [rope_mean, contact_mean, total_mean] = impulse.map(|i| i * per_t);
    let momentum_rate = m * (v1 - v0) / duration.max(f64::MIN_POSITIVE);
    let FillSummary {
        fill_steps,
        fill_time,
        settled: fill_settled,
        bed_mass,
        clumps,
        rained,
        carved,
        bulk_density,
        ..
    } = fill;
    exp.record_file("vtk/dragline.pvd");
    exp.record_file("vtk/dragline_walls.pvd");
    // rope reeled in at each sample, m, and why the drag stopped
    let rope_in: Vec<f64> = series
        .time
        .iter()
        .map(|&t| reeled_at(spec.speed, spec.winch_ramp, t))
        .collect();
    let travel = series.distance.last().copied().unwrap_or(0.0);
    let reached = travel >= spec.drag;
    if !reached {
        eprintln!(
            "{NAME}: the lip travelled {travel:.3} m of the {:.3} m drag distance when the rope cap ({ROPE_CAP} x) \
             was reeled in: the metrics at 1 m are read only if it got there",
            spec.drag
        );
    }

    // outputs
    exp.write_csv_columns(
        "dragline.csv",
        &[
            "time_s",
            "drag_distance_m",
            "pitch_deg",
            "roll_deg",
            "yaw_deg",
            "drag_force_n",
            "payload_kg",
            "lip_height_m",
            "rope_in_m",
        ],
        &[
            &series.time,
            &series.distance,
            &series.pitch,
            &series.roll,
            &series.yaw,
            &series.force,
            &series.payload,
            &series.lip_height,
            &rope_in,
        ],
    )?;
    let dist = &series.distance;
    let speed_note = format!("{:.0} mm/s", spec.speed * 1e3);
    exp.write_plot(
        "pitch.png",
        &LinePlot::new(
            format!("Figure 23: bucket pitch (positive nose up), rope {speed_note}"),
            "drag distance (m)",
            "pitch (deg)",
        )
        .series_xy("DEM (this)", dist, &series.pitch)
        // the quoted values, drawn as short marks (a line plot draws no single point)
        .series_xy("experiment at 0.3 m (text)", &[0.28, 0.32], &[-6.5, -6.5])
        .series_xy("paper DEM at 0.3 m (text)", &[0.28, 0.32], &[-10.0, -10.0]),
    )?;
    exp.write_plot(
        "drag_force.png",
        &LinePlot::new(
            format!("Figure 24: total drag force (two ropes), rope {speed_note}"),
            "drag distance (m)",
            "drag force (N)",
        )
        .series_xy("DEM (this)", dist, &series.force)
        .series_xy(
            "experiment: about linear to 500 N at 1 m (text)",
            &[0.0, 1.0],
            &[0.0, 500.0],
        )
        .series_xy(
            "paper DEM at 1 m: about 3 x 500 N (text)",
            &[0.96, 1.0],
            &[1500.0, 1500.0],
        ),
    )?;
    let capacity = bl * bw * bh * bulk_density;
    exp.write_plot(
        "payload.png",
        &LinePlot::new(
            format!("Figure 25: mass inside the bucket, rope {speed_note}"),
            "drag distance (m)",
            "payload (kg)",
        )
        .series_xy("DEM (this)", dist, &series.payload)
        .series_xy(
            "struck capacity x bed bulk density",
            &[0.0, dist.last().copied().unwrap_or(0.0).max(1.0)],
            &[capacity, capacity],
        ),
    )?;

    let pitch_03 = value_at(dist, &series.pitch, 0.3);
    let force_1 = value_at(dist, &series.force, 1.0);
    let payload_1 = value_at(dist, &series.payload, 1.0);
    let mut r = exp.report(3);
    r.particles(lab.world.particles.len())
        .stepping(fill_steps + lab.world.steps(), dt);
    r.parameter("rope_speed_m_per_s", spec.speed)
        .parameter(
            "rope_speed_note",
            "the paper's rope speed is not in our copy; paper fidelity uses 0.1 m/s (our choice), \
             quick 0.5 and standard 0.25 m/s are shortcuts",
        )
        .parameter("drag_length_m", spec.drag)
        .parameter(
            "drag_distance_note",
            "drag_distance_m is the lip's travel along x (the bucket's displacement: the paper's 1 m \
             is three bucket lengths); the winch stops at the first sample where it reaches \
             drag_length_m, or after rope_cap times drag_length_m of rope",
        )
        .parameter("rope_cap", ROPE_CAP)
        .parameter("bed_length_m", l)
        .parameter("bed_width_m", w)
        .parameter("bed_depth_m", h)
        .parameter("bed_shaped", spec.shaped)
        .parameter("bed_start_depth_m", h - spec.floor_at(0.0))
        .parameter(
            "bed_ramp_m",
            [spec.lip_start(), spec.lip_start() + bl].to_vec(),
        )
        .parameter("grain_scale", spec.grain_scale)
        .parameter(
            "grain_scale_note",
            "every sieve size of the gravel distribution times this factor (1 at paper fidelity)",
        )
        .parameter("bucket_mass_kg", spec.bucket_mass)
        .parameter("plate_thickness_m", spec.plate)
        .parameter_serialized("bucket_com_lip_frame_m", &com.to_array())?
        .parameter_serialized("bucket_inertia_tensor_kg_m2", &tensor)?
        .parameter("hitch_height_m", spec.hitch)
        .parameter("seat_depth_m", spec.seat)
        .parameter("lip", spec.lip.is_some())
        .parameter("lip_attack_deg", spec.lip.map_or(0.0, |l| l.attack_deg))
        .parameter("lip_length_m", spec.lip.map_or(0.0, |l| l.length))
        .parameter("teeth", spec.lip.is_some_and(|l| l.teeth))
        .parameter("fairlead_height_m", spec.fairlead)
        .parameter(
            "rope_angle_below_horizontal_deg",
            ((spec.hitch - spec.fairlead) / ROPE_LENGTH)
                .atan()
                .to_degrees(),
        )
        .parameter("winch_ramp_s", spec.winch_ramp)
        .parameter(
            "winch_ramp_rope_m",
            reeled_at(spec.speed, spec.winch_ramp, spec.winch_ramp),
        )
        .parameter(
            "winch_ramp_note",
            "the rope speed rises linearly from 0 to the rope speed over winch_ramp_s (0: a step); \
             start_peak_force_n is the largest step's total tension while the lip has moved < 20 mm",
        )
        .parameter("rope_length_m", ROPE_LENGTH)
        .parameter("rope_stiffness_n_per_m", spec.rope_stiffness)
        .parameter("rope_damping_n_s_per_m", c)
        .parameter("sample_m", spec.sample)
        .parameter("fill_damping", material.local_damping)
        .parameter("drag_damping", spec.drag_damping)
        .parameter("particle_density_kg_per_m3", material.particle_density)
        .parameter("normal_stiffness_n_per_m", material.normal_stiffness)
        .parameter("shear_stiffness_n_per_m", material.shear_stiffness)
        .parameter("friction", material.friction)
        .parameter("steel_friction", material.steel_friction)
        .parameter(
            "degrees_of_freedom",
            "all six free (roll and yaw held by the two ropes and the bed, not locked)",
        )
        .parameter(
            "pitch_sign",
            "angle of the bucket's forward axis above the horizontal: positive nose (lip) up",
        );
    r.metric_array("drag_distance_m", dist)
        .metric_array("pitch_deg", &series.pitch)
        .metric_array("drag_force_n", &series.force)
        .metric_array("payload_kg", &series.payload)
        .metric_array("lip_height_m", &series.lip_height)
        .metric_opt("pitch_at_0_3m_deg", pitch_03)
        .metric_opt("drag_force_at_1m_n", force_1)
        .metric_opt("payload_at_1m_kg", payload_1)
        .metric("drag_distance_final_m", travel)
        .metric("drag_distance_reached", if reached { 1.0 } else { 0.0 })
        .metric("end_wall_force_final_n", end_wall_force)
        .metric_array("rope_in_m", &rope_in)
        .metric("rope_in_final_m", rope_in.last().copied().unwrap_or(0.0))
        .metric(
            "drag_force_final_n",
            series.force.last().copied().unwrap_or(0.0),
        )
        .metric(
            "payload_final_kg",
            series.payload.last().copied().unwrap_or(0.0),
        )
        .metric(
            "pitch_final_deg",
            series.pitch.last().copied().unwrap_or(0.0),
        )
        .metric(
            "pitch_max_deg",
            series
                .pitch
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max),
        )
        .metric(
            "pitch_min_deg",
            series.pitch.iter().copied().fold(f64::INFINITY, f64::min),
        )
        .metric("roll_max_abs_deg", max_roll)
        .metric("yaw_max_abs_deg", max_yaw)
        .metric("bucket_capacity_kg", capacity)
        .metric("min_floor_clearance_m", min_clearance)
        .metric("bucket_weight_n", m * G)
        .metric("tipping_rope_force_n", tipping_rope_force(&spec, com))
        .metric("mean_rope_force_x_n", rope_mean.x)
        .metric("mean_rope_force_z_n", rope_mean.z)
        .metric("mean_contact_force_x_n", contact_mean.x)
        .metric("mean_contact_force_z_n", contact_mean.z)
        .metric("mean_resultant_force_x_n", total_mean.x)
        .metric("mean_resultant_force_z_n", total_mean.z)
        .metric("momentum_rate_x_n", momentum_rate.x)
        .metric("momentum_rate_z_n", momentum_rate.z)
        .metric("bed_mass_kg", bed_mass)
        .metric("bed_bulk_density_kg_per_m3", bulk_density)
        .metric("clumps", clumps as f64)
        .metric("clumps_rained", rained as f64)
        .metric("clumps_carved", carved as f64)
        .metric("fill_time_s", fill_time)
        .metric("fill_settled", if fill_settled { 1.0 } else { 0.0 })
        .metric("start_peak_force_n", start_peak)
        .metric("drag_time_s", duration);
    // a reference only where the drag reached its distance (the metric is null otherwise)
    let refs: [(&str, Option<f64>, f64, &str); 5] = [
        (
            "pitch_at_0_3m_deg",
            pitch_03,
            -6.5,
            "Coetzee & Els 2009, section 6.4 (Figure 23), experiment: -6.5 deg at 0.3 m",
        ),
        (
            "pitch_at_0_3m_deg",
            pitch_03,
            -10.0,
            "Coetzee & Els 2009, section 6.4 (Figure 23), paper DEM: -10 deg after one bucket length",
        ),
        (
            "drag_force_at_1m_n",
            force_1,
            500.0,
            "Coetzee & Els 2009, section 6.4 (Figure 24), experiment: about 500 N at 1 m, rising almost \
             linearly",
        ),
        (
            "drag_force_at_1m_n",
            force_1,
            1500.0,
            "Coetzee & Els 2009, section 6.4 (Figure 24), paper DEM: almost three times the measured 500 N",
        ),
        (
            "payload_at_1m_kg",
            payload_1,
            capacity,
            "Coetzee & Els 2009, section 6.4 (Figure 25): the bucket is full within three bucket lengths \
             (1 m); full = the 300 x 300 x 175 mm struck volume x this bed's measured bulk density",
        ),
    ];
    for (metric, measured, value, source) in refs {
        if measured.is_some() {
            r.add_reference(metric, value, source)?;
        }
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plates' mass properties against the closed form of thin uniform rectangles: each plate's
    /// own moments `m (a^2 + b^2) / 12` about its centre (a, b its extents normal to the axis), moved
    /// to the common centre of mass by the parallel-axis theorem; the midpoint rule's error is
    /// `h^2 / 12` relative per plate (h = 1/60): 1e-3 relative is a bound with margin.
    #[test]
    fn plate_mass_properties_match_thin_plate_formulas() {
        let (l, w, h) = (BUCKET_3D_LENGTH, BUCKET_3D_WIDTH, BUCKET_3D_HEIGHT);
        assert!((plate_area(None) - (l * w + 2.0 * l * h + w * h)).abs() < 1e-15);
        let lip = DraglineLip::default();
        assert!((plate_area(Some(&lip)) - plate_area(None) - 0.04 * w).abs() < 1e-15);
        // (extents x, y, z; centre) of floor, left, right, back
        let plates = [
            ([l, w, 0.0], DVec3::new(-0.5 * l, 0.0, 0.0)),
            ([l, 0.0, h], DVec3::new(-0.5 * l, -0.5 * w, 0.5 * h)),
            ([l, 0.0, h], DVec3::new(-0.5 * l, 0.5 * w, 0.5 * h)),
            ([0.0, w, h], DVec3::new(-l, 0.0, 0.5 * h)),
        ];
        let mass = 7.77;
        let sigma = mass / plate_area(None);
        let m: Vec<f64> = plates
            .iter()
            .map(|(e, _)| sigma * (e[0] * e[1] + e[0] * e[2] + e[1] * e[2]))
            .collect();
        let com = plates
            .iter()
            .zip(&m)
            .map(|((_, c), mi)| *c * *mi)
            .sum::<DVec3>()
            / mass;
        let mut inertia = [0.0; 3];
        let mut ixz = 0.0;
        for ((e, c), mi) in plates.iter().zip(&m) {
            let d = (*c - com).to_array();
            for (k, ik) in inertia.iter_mut().enumerate() {
                let own: f64 = (0..3).filter(|&j| j != k).map(|j| e[j] * e[j]).sum();
                let shift: f64 = (0..3).filter(|&j| j != k).map(|j| d[j] * d[j]).sum();
                *ik += mi * (own / 12.0 + shift);
            }
            ixz -= mi * d[0] * d[2];
        }
        let (c, t) = plate_mass_properties(mass, None);
        assert!((c - com).length() < 1e-12, "{c} vs {com}");
        for k in 0..3 {
            let rel = (t[k][k] - inertia[k]) / inertia[k];
            assert!(rel.abs() < 1e-3, "I[{k}] {} vs {}", t[k][k], inertia[k]);
        }
        assert!(
            (t[0][2] - ixz).abs() < 1e-3 * inertia[1],
            "{} vs {ixz}",
            t[0][2]
        );
        // the bucket is symmetric across y: no xy, yz products
        assert!(t[0][1].abs() < 1e-12 && t[1][2].abs() < 1e-12);
        // the default mass: 4 mm of steel
        assert!((plate_area(None) * 0.004 * STEEL_DENSITY - 7.7715).abs() < 1e-4);
        // the lip moves the centre of mass forward and down: the mass-weighted mean of the bucket's
        // and the lip's (centre at 20 mm along the lip) centres
        let (cl, _) = plate_mass_properties(mass, Some(&lip));
        let ml = mass * 0.04 * w / plate_area(Some(&lip));
        let expect = (c * (mass - ml) + lip.direction() * 0.02 * ml) / mass;
        assert!((cl - expect).length() < 1e-12, "{cl} vs {expect}");
    }

    /// The stop rule: never at the start, at the first sample whose travel reaches the drag distance,
    /// else at the rope cap's sample.
    #[test]
    fn the_drag_stops_at_the_distance_or_the_cap() {
        assert_eq!(drag_stop(0, 2.0, 1.0, 10), None);
        assert_eq!(drag_stop(3, 0.99, 1.0, 10), None);
        assert_eq!(drag_stop(3, 1.0, 1.0, 10), Some(true));
        assert_eq!(drag_stop(10, 1.2, 1.0, 10), Some(true));
        assert_eq!(drag_stop(10, 0.5, 1.0, 10), Some(false));
        assert_eq!(drag_stop(11, 0.5, 1.0, 10), Some(false));
    }

    #[test]
    fn shaped_floor_and_volume() {
        let spec = DraglineSpec {
            speed: 0.1,
            drag: 1.0,
            bed: DVec3::new(1.55, 0.45, 0.2),
            grain_scale: 1.0,
            bucket_mass: 7.77,
            plate: 0.004,
            hitch: 0.0875,
            lip: None,
            fairlead: 0.0875,
            rope_stiffness: 2e4,
            winch_ramp: 0.2,
            sample: 0.005,
            drag_damping: 0.2,
            shaped: true,
            seat: 0.0,
            packing_fraction: 0.6,
            loose_fraction: 0.1,
        };
        assert_eq!(spec.floor_at(0.0), 0.1);
        assert_eq!(spec.floor_at(0.35), 0.1);
        assert!((spec.floor_at(0.5) - 0.05).abs() < 1e-12);
        assert_eq!(spec.floor_at(0.65), 0.0);
        // the raised part: 0.1 m high over 0.35 m, a ramp of 0.3 m (half of it), across 0.45 m
        let full = 1.55 * 0.45 * 0.2;
        let raised = 0.1 * (0.35 + 0.15) * 0.45;
        assert!((spec.bed_volume() - (full - raised)).abs() < 1e-12);
    }
}
