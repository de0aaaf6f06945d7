//! The scene of the `silo_2d` program (Coetzee & Els 2009, section 4): a flat-bottomed rectangular silo of
//! glass, 310 mm wide, 730 mm deep out of plane (the discs' depth for mass), filled with 2D corn clumps to
//! 500 mm, discharged through a central opening.
//!
//! Frame: x horizontal, y up; the silo floor is y = 0, its walls x = +-width/2, the opening centred on x = 0.
//!
//! Walls, in this order ([`WALL_LEFT`] ... [`WALL_CATCH`]), all rigid, glass (corn-glass friction of Table 1):
//! the two side walls (segments), the two floor segments either side of the opening, the gate (a segment
//! across the opening during the fill, removed at t = 0 by moving it far below the scene) and a catch floor
//! far below the opening. Discharged grains are removed from the world ([`World::remove_where`]) once their
//! centre of mass is [`REMOVE_BELOW`] below the floor, so they cost nothing; the catch floor is a safety net
//! that no grain reaches (it takes no load in a run that removes).
//!
//! The two measurements of the mass in the silo (section 4.2): the *mass method* adds the mass of the clumps
//! whose centre of mass is above the floor (y > 0); the *load method* adds the vertical load of the grains on
//! the silo's walls (side walls, floor, gate; not the catch floor) and divides by g, as the load cell did. The
//! load is averaged over each sampling interval (a load cell's low-pass), and is the only force read.

use crate::error::{ExperimentError, Result, ResultExt};
use crate::materials::BulkMaterial;
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{
    generate, Container, Sample, SampleSettings, SampleTarget, ShapeDistribution,
};
use dem::dem_clump::ClumpDim;
use dem::dem_contact::{DashpotSpec, LinearSpringDashpot};
use dem::dem_integrator::{LocalDamping, TimeStep};
use dem::dem_walls::{Wall, WallShape};
use dem::{World, WorldConfig};
use dem_core::{DVec2, Dim, Material, MaterialId, MaterialTable, PairProperties, D2};
use dem_io::vtk::PolyMesh;

pub use crate::silo_2d_program::{run_silo_2d, Silo2dCli, NAME};

/// Index of the left side wall in `World::walls`.
pub const WALL_LEFT: usize = 0;
/// Index of the right side wall.
pub const WALL_RIGHT: usize = 1;
/// Index of the floor segment left of the opening.
pub const WALL_FLOOR_LEFT: usize = 2;
/// Index of the floor segment right of the opening.
pub const WALL_FLOOR_RIGHT: usize = 3;
/// Index of the gate (across the opening during the fill).
pub const WALL_GATE: usize = 4;
/// Index of the catch floor.
pub const WALL_CATCH: usize = 5;
/// The walls of the silo itself, whose vertical load is the load method's.
pub const SILO_WALLS: [usize; 5] = [
    WALL_LEFT,
    WALL_RIGHT,
    WALL_FLOOR_LEFT,
    WALL_FLOOR_RIGHT,
    WALL_GATE,
];

/// Gravity, m/s^2 (the world's default).
pub const G: f64 = 9.81;

/// Discharged clumps are removed once their centre of mass is this far below the floor, m (50 mm:
/// four corn lengths, below any contact with the grains still in the opening).
pub const REMOVE_BELOW: f64 = 0.05;

/// The measured bulk density of corn, kg/m^3 (Coetzee & Els 2009, Table 1), the target of the fill's
/// density ratio step.
pub const CORN_BULK_DENSITY: f64 = 778.0;

/// The silo's geometry and the material's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SiloSpec {
    /// Inside width, m (paper 0.31).
    pub width: f64,
    /// Fill height aimed at, m (paper 0.5).
    pub fill_height: f64,
    /// Out-of-plane depth for mass, m (paper 0.73).
    pub depth: f64,
    /// The material (corn, Table 1).
    pub material: BulkMaterial,
    /// PFC local damping during the fill (quasi-static preparation).
    pub fill_damping: f64,
    /// PFC local damping during the discharge.
    pub discharge_damping: f64,
    /// Solid (area) fraction used only to size the sample: clumps of total mass `fraction x width x
    /// fill_height x depth x particle density` are generated. Above the settled packing's (about 0.80),
    /// so the silo overfills and the top is levelled at `fill_height` (the grains above it removed).
    pub packing_fraction: f64,
    /// Solid fraction of the loose sample in its rain box (sets the box's height).
    pub loose_fraction: f64,
    /// Number of coloured horizontal layers.
    pub layers: usize,
    /// Bulk density the fill is brought to, kg/m^3, by the paper's density calibration (section 3.2):
    /// after the fill settles, the particle density is multiplied by target over measured bulk density
    /// ([`World::scale_density`]) and the fill settles again. `None` keeps `material.particle_density`.
    pub bulk_density_target: Option<f64>,
    /// Time step as a fraction of the stable limit, in (0, 1] (the world's `safety_factor`;
    /// default [`TimeStep::DEFAULT_SAFETY`], 0.1: about 16 steps per contact). Larger is a
    /// shortcut (fewer steps per contact), stated in the report.
    pub time_step_safety: f64,
    /// Seed of the sample.
    pub seed: u64,
}

impl SiloSpec {
    /// The paper's silo (310 mm wide, fill 500 mm, depth 730 mm) with corn; fill damping 0.7 (PFC's
    /// default, the paper's quasi-static value), discharge damping 0.1 (the paper's silo value, section
    /// 2.3), sizing fraction 0.86, loose
    /// fraction 0.3, six layers, the fill brought to Table 1's bulk density 778 kg/m^3 (the particle
    /// density that gives it in our 2D packing, found as the paper found its 855 kg/m^3).
    pub fn paper(seed: u64) -> Self {
        Self {
            width: 0.31,
            fill_height: 0.5,
            depth: 0.73,
            material: BulkMaterial::corn(),
            fill_damping: 0.7,
            discharge_damping: 0.1,
            packing_fraction: 0.86,
            loose_fraction: 0.3,
            layers: 6,
            bulk_density_target: Some(CORN_BULK_DENSITY),
            time_step_safety: TimeStep::DEFAULT_SAFETY,
            seed,
        }
    }

    /// Height of the catch floor below the silo floor, m: 1.5 x the height of a 25 deg heap holding the
    /// whole fill, plus 50 mm, so the heap never reaches the opening.
    pub fn catch_depth(&self) -> f64 {
        1.5 * (self.width * self.fill_height * 25f64.to_radians().tan()).sqrt() + 0.05
    }
}

/// The world of a silo: corn clumps and glass under the linear law without a dashpot.
pub type SiloWorld<D> = World<D, LinearSpringDashpot>;

/// The part of a silo that depends on the dimension: the 2D silo of this module (`D2`) or the 3D slab of
/// [`crate::silo_slab`] (`D3`). The fill ([`fill_silo`]), the discharge and the program's checkpoints are
/// written once over it.
pub trait SiloDim: ClumpDim {
    /// Particle stiffness of the grains and the glass (normal, shear), N/m.
    fn stiffness(spec: &SiloSpec) -> (f64, f64);
    /// The world's configuration (gravity along -y, the 2D depth) with local damping `damping`.
    fn config(spec: &SiloSpec, damping: LocalDamping) -> WorldConfig<Self>;
    /// Adds the closed silo's walls (of material `glass`) to a world without walls.
    fn add_walls(world: &mut SiloWorld<Self>, spec: &SiloSpec, glass: MaterialId) -> Result<()>;
    /// The loose sample the fill rains from (the grains' own density: Table 1's), and the height its
    /// grains fall from, m (the settling's minimum time).
    fn sample(spec: &SiloSpec) -> Result<(Sample<Self>, f64)>;
    /// Opens the gate of a silo: walls cut back or added for an opening `opening` m wide (checked by
    /// [`open_gate`]) and the discharge damping set.
    fn open(silo: &mut FilledSilo<Self>, opening: f64) -> Result<()>;
    /// Load method, instantaneous (kg of the world's grains): their downward load on the silo's walls in
    /// the last step over g.
    fn load_mass(world: &SiloWorld<Self>) -> f64;
    /// Factor from the world's masses to the reported ones: 1 in 2D (the discs' depth is the silo's),
    /// 0.73 m / depth for the slab.
    fn mass_scale(spec: &SiloSpec) -> f64;
    /// The mesh walls' triangles for a VTK frame (none in 2D).
    fn frame_meshes(world: &SiloWorld<Self>) -> Result<PolyMesh>;
}

/// A filled silo, ready to discharge.
pub struct FilledSilo<D: Dim = D2> {
    /// The world (corn clumps at rest on the closed floor).
    pub world: SiloWorld<D>,
    /// The spec it was built from.
    pub spec: SiloSpec,
    /// Layer of each particle by its global id (`layer_by_id[id]`), 0 at the bottom (ids stay as grains
    /// are removed; clump indices do not).
    pub layer_by_id: Vec<usize>,
    /// Particle density of the grains after the fill's density step, kg/m^3.
    pub particle_density: f64,
    /// Bulk density of the fill before the density step, kg/m^3 (= `bulk_density` without one).
    pub bulk_density_first: f64,
    /// Mass in the silo after the fill, kg (the world's: not scaled by [`SiloDim::mass_scale`]).
    pub mass: f64,
    /// Measured fill height, m: the mean over ten columns of the highest grain top.
    pub height: f64,
    /// Bulk density of the fill, kg/m^3: mass / (width x height x depth).
    pub bulk_density: f64,
    /// Simulated time of the fill, s.
    pub fill_time: f64,
    /// Whether the fill met the settling criterion (all speeds below 10 mm/s) before its time limit.
    pub settled: bool,
    /// Material ids: corn, glass.
    pub materials: (MaterialId, MaterialId),
}

fn seg(a: (f64, f64), b: (f64, f64)) -> Result<WallShape<D2>> {
    WallShape::segment(DVec2::new(a.0, a.1), DVec2::new(b.0, b.1)).run_failed("silo wall")
}

/// Where the gate goes when it is removed: far below the catch floor, out of reach.
pub(crate) const GATE_PARKED_Y: f64 = -50.0;

/// The 2D silo filled ([`fill_silo`] in 2D).
pub fn fill_silo_by_rain(spec: &SiloSpec) -> Result<FilledSilo<D2>> {
    fill_silo(spec)
}

/// Builds the silo and fills it, the paper's way as far as the world allows: a loose corn sample is
/// generated over the whole width in a box above the silo ([`SiloDim::sample`]), added with
/// [`World::add_sample`], rained in under gravity with the fill damping and settled with
/// [`World::run_until_settled`] (speeds below 10 mm/s, at least the fall time, at most fall time + 4 s).
///
/// With `spec.bulk_density_target`, the density step of [`SiloSpec::bulk_density_target`] follows.
///
/// The sample is sized to overfill (see [`SiloSpec::packing_fraction`]); after it settles, the clumps whose
/// centre of mass is above `fill_height` are removed (the paper levelled the top by hand). Difference from
/// the paper, stated in the report: the paper rained from a 200 mm hopper door; here the rain covers the
/// whole width (the layers are horizontal, coloured by height after the fill, as the paper's levelled
/// layers). The measured fill height is reported.
pub fn fill_silo<D: SiloDim>(spec: &SiloSpec) -> Result<FilledSilo<D>> {
    let (mut world, (corn, glass)) = empty_silo::<D>(spec)?;
    let (sample, top) = D::sample(spec)?;
    world.add_sample(&sample, corn).run_failed("add sample")?;

    // fall time of the top of the box at the damped acceleration (1 - alpha) g
    let fall = (2.0 * top / ((1.0 - spec.fill_damping) * G)).sqrt();
    let settled = world
        .run_until_settled(0.01, fall, fall + 4.0)
        .run_failed("silo fill")?;

    // levelled, as the paper's top surface was by hand: the clumps whose centre of mass is above the
    // fill height go
    let levelled = world.remove_where(|x| D::to_3d(x).y > spec.fill_height);
    let (mut mass, mut height) = silo_mass_and_height(&world, spec.width);
    let bulk_density_first = mass / (spec.width * height * spec.depth);
    let mut particle_density = spec.material.particle_density;
    let mut settled = settled;
    if let Some(target) = spec.bulk_density_target {
        // the paper's density step: scale by target / measured
        let factor = target / bulk_density_first;
        world.scale_density(factor).run_failed("density step")?;
        particle_density *= factor;
    }
    if levelled.clumps > 0 || spec.bulk_density_target.is_some() {
        // settle again (the heavier grains press the pack a little further), measure
        settled &= world
            .run_until_settled(0.01, 0.1, 2.0)
            .run_failed("silo fill, levelled")?;
        (mass, height) = silo_mass_and_height(&world, spec.width);
    }
    let fill_time = world.time();
    let bulk_density = mass / (spec.width * height * spec.depth);
    let dy = height / spec.layers as f64;
    let p = &world.particles;
    let mut layer_by_id = vec![0; p.next_id().0 as usize];
    for i in 0..p.len() {
        let b = &world.clumps().bodies()[p.body[i] as usize];
        layer_by_id[p.id[i].0 as usize] =
            ((D::to_3d(b.position).y / dy).floor().max(0.0) as usize).min(spec.layers - 1);
    }
    Ok(FilledSilo {
        world,
        spec: spec.clone(),
        layer_by_id,
        particle_density,
        bulk_density_first,
        mass,
        height,
        bulk_density,
        fill_time,
        settled,
        materials: (corn, glass),
    })
}

/// The 2D fill box: half the width, its bottom, its height and the top of the silo walls, m.
fn fill_box(spec: &SiloSpec) -> (f64, f64, f64, f64) {
    let half = 0.5 * spec.width;
    let solid_area = spec.packing_fraction * spec.width * spec.fill_height;
    let box_height = solid_area / (spec.loose_fraction * spec.width);
    let bottom = 0.02;
    (half, bottom, box_height, bottom + box_height + 0.05)
}

/// The silo of `spec` before the fill: materials (corn, glass; the stiffness of [`SiloDim::stiffness`]),
/// contact law, configuration (with the fill damping) and the closed silo's walls, no grains.
/// [`fill_silo`] fills it; a resumed run restores a checkpoint's state into it.
pub fn empty_silo<D: SiloDim>(spec: &SiloSpec) -> Result<(SiloWorld<D>, (MaterialId, MaterialId))> {
    let m = &spec.material;
    let (kn, ks) = D::stiffness(spec);
    let mut mats = MaterialTable::new();
    let corn = mats
        .add(
            Material::new("corn", m.particle_density)
                .and_then(|x| x.with_stiffness(kn, ks))
                .and_then(|x| x.with_friction(m.friction))
                .run_failed("corn material")?,
        )
        .run_failed("corn material")?;
    let glass = mats
        .add(
            Material::new("glass", 2500.0)
                .and_then(|x| x.with_stiffness(kn, ks))
                .and_then(|x| x.with_friction(m.glass_friction))
                .run_failed("glass material")?,
        )
        .run_failed("glass material")?;
    mats.set_pair(
        corn,
        glass,
        PairProperties::new(m.glass_friction, 1.0, 0.0).run_failed("corn-glass pair")?,
    )
    .run_failed("corn-glass pair")?;
    let law = LinearSpringDashpot::new()
        .with_dashpot(DashpotSpec::None)
        .run_failed("contact law")?;
    let damping = LocalDamping::new(spec.fill_damping).run_failed("fill damping")?;
    let mut world = World::new(law, mats, D::config(spec, damping)).run_failed("world")?;
    D::add_walls(&mut world, spec, glass)?;
    Ok((world, (corn, glass)))
}

impl SiloDim for D2 {
    /// Table 1's particle stiffness (per disc of the silo's depth).
    fn stiffness(spec: &SiloSpec) -> (f64, f64) {
        (
            spec.material.normal_stiffness,
            spec.material.shear_stiffness,
        )
    }

    fn config(spec: &SiloSpec, damping: LocalDamping) -> WorldConfig<D2> {
        WorldConfig::<D2> {
            depth: spec.depth,
            local_damping: Some(damping),
            safety_factor: spec.time_step_safety,
            ..WorldConfig::default()
        }
    }

    /// The walls of the module docs, in the order of [`WALL_LEFT`] ... [`WALL_CATCH`].
    fn add_walls(world: &mut SiloWorld<D2>, spec: &SiloSpec, glass: MaterialId) -> Result<()> {
        let (half, _, _, top) = fill_box(spec);
        let rigid = |s: WallShape<D2>| Wall::new(s, glass).rigid();
        let gate_half = 0.25 * spec.width;
        for shape in [
            seg((-half, 0.0), (-half, top))?,
            seg((half, 0.0), (half, top))?,
            seg((-half, 0.0), (-gate_half, 0.0))?,
            seg((gate_half, 0.0), (half, 0.0))?,
            seg((-gate_half, 0.0), (gate_half, 0.0))?,
            WallShape::plane(DVec2::new(0.0, -spec.catch_depth()), DVec2::Y)
                .run_failed("catch floor")?,
        ] {
            world.add_wall(rigid(shape)).run_failed("silo wall")?;
        }
        Ok(())
    }

    /// 2D corn over the whole width, in a box whose area holds it at the loose fraction; it falls from
    /// the top of the silo walls.
    fn sample(spec: &SiloSpec) -> Result<(Sample<D2>, f64)> {
        let m = &spec.material;
        let shapes = ShapeDistribution::single(builtin::corn(), builtin::corn_size());
        let mut settings = SampleSettings::new(m.particle_density);
        settings.depth = spec.depth;
        settings.seed = spec.seed;
        settings.max_attempts = crate::lab::LOOSE_MAX_ATTEMPTS;
        let (half, bottom, box_height, top) = fill_box(spec);
        let container = Container::<D2>::Box {
            min: DVec2::new(-half, bottom),
            max: DVec2::new(half, bottom + box_height),
        };
        let solid_area = spec.packing_fraction * spec.width * spec.fill_height;
        let target = SampleTarget::Mass(solid_area * spec.depth * m.particle_density);
        let sample =
            generate(&shapes, &container, target, &settings).impossible("silo fill sample")?;
        Ok((sample, top))
    }

    /// The floor segments are cut back to leave a central opening, the gate is moved far out of reach
    /// (removed), and the local damping is set to the discharge value. The neighbour and wall-candidate
    /// lists are rebuilt before the next step.
    fn open(silo: &mut FilledSilo<D2>, opening: f64) -> Result<()> {
        let half = 0.5 * silo.spec.width;
        let w = &mut silo.world.walls;
        w[WALL_FLOOR_LEFT].shape = seg((-half, 0.0), (-0.5 * opening, 0.0))?;
        w[WALL_FLOOR_RIGHT].shape = seg((0.5 * opening, 0.0), (half, 0.0))?;
        w[WALL_GATE].shape = seg((-half, GATE_PARKED_Y), (half, GATE_PARKED_Y))?;
        let damping =
            LocalDamping::new(silo.spec.discharge_damping).run_failed("discharge damping")?;
        // set_local_damping marks the world unprepared: the next step rebuilds the wall candidate lists
        silo.world.set_local_damping(Some(damping));
        Ok(())
    }

    /// The load on [`SILO_WALLS`] (not the catch floor).
    fn load_mass(world: &SiloWorld<D2>) -> f64 {
        -SILO_WALLS
            .iter()
            .map(|&k| world.walls[k].force.y)
            .sum::<f64>()
            / G
    }

    fn mass_scale(_: &SiloSpec) -> f64 {
        1.0
    }

    fn frame_meshes(_: &SiloWorld<D2>) -> Result<PolyMesh> {
        Ok(PolyMesh::new())
    }
}

/// Mass method: the mass of the clumps whose centre of mass is above the floor (kg), and the fill height
/// (the mean over ten columns across the width of the highest grain top, m).
pub fn silo_mass_and_height<D: Dim>(world: &SiloWorld<D>, width: f64) -> (f64, f64) {
    let mass = silo_mass(world);
    let p = &world.particles;
    let mut tops = [0.0f64; 10];
    for i in 0..p.len() {
        let x = D::to_3d(p.position[i]);
        let c = x.x / width + 0.5;
        if (0.0..1.0).contains(&c) && x.y > 0.0 {
            let c = (c * 10.0) as usize;
            tops[c] = tops[c].max(x.y + p.radius[i]);
        }
    }
    (mass, tops.iter().sum::<f64>() / 10.0)
}

/// Mass method (kg of the world's grains): the clumps whose centre of mass is above the floor (y > 0).
pub fn silo_mass<D: Dim>(world: &SiloWorld<D>) -> f64 {
    world
        .clumps()
        .bodies()
        .iter()
        .filter(|b| D::to_3d(b.position).y > 0.0)
        .map(|b| b.mass)
        .sum()
}

/// Load method, instantaneous (kg): [`SiloDim::load_mass`].
pub fn silo_load_mass<D: SiloDim>(world: &SiloWorld<D>) -> f64 {
    D::load_mass(world)
}

/// Opens the silo for an opening `opening` m wide, which must be smaller than the silo's width
/// ([`SiloDim::open`]).
pub fn open_gate<D: SiloDim>(silo: &mut FilledSilo<D>, opening: f64) -> Result<()> {
    if !(opening > 0.0 && opening < silo.spec.width) {
        return Err(ExperimentError::impossible(format!(
            "--opening-mm {} must be smaller than the silo width {} mm",
            opening * 1e3,
            silo.spec.width * 1e3
        )));
    }
    D::open(silo, opening)
}
