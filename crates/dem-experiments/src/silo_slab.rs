//! `silo_2d --dim 3`: a 3D slab of the paper's silo, to see how much of the 2D model's error its 2D
//! idealisation causes (the extension of section 4).
//!
//! Frame: x across the silo, y up, z through the slab (front glass at z = 0, back glass at z = depth);
//! the floor is y = 0 with a slot `opening` wide across the whole depth, centred on x = 0.
//!
//! What we chose, stated in the report:
//! - the grain: the 2D corn clump made 3D, two overlapping spheres of the 2D discs' radii and centre
//!   distance (4 mm and 2.5 mm at 5.5 mm, scaled together by the same uniform size distribution);
//! - the stiffness: the 2D particle stiffness (per disc of the 730 mm depth) scaled so a grain overlaps
//!   the same under the same pressure: `k3 = k2 x 2 r / 0.73 m` with `r` = 4 mm, about 4.9 kN/m; the
//!   time step is then about the 2D one;
//! - walls: glass planes on both sides and front and back (corn-glass friction); the floor is a plane
//!   (the gate) during the fill, replaced at t = 0 by two rectangles of triangles (mesh walls) either side
//!   of the slot;
//! - the fill: rained over the whole slab, levelled at the fill height (clumps above removed), brought to
//!   Table 1's bulk density 778 kg/m^3 by the density ratio step, as the 2D fill;
//! - masses and flow rates are scaled to the experiment's 730 mm depth by `0.73 / depth` (the slab is a
//!   slice of the long slot: front and back walls included, their friction is the 3D effect measured).
//!
//! Not checkpointed (`--checkpoint-every` and `--resume` are refused with `--dim 3`).

use crate::error::{Result, ResultExt};
use crate::materials::BulkMaterial;
use crate::silo_2d::{CORN_BULK_DENSITY, G, REMOVE_BELOW};
use crate::silo_flow::{centred_moving_average, window_flow_rate};
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{
    generate, Container, SampleSettings, SampleTarget, ShapeDistribution,
};
use dem::dem_clump::ClumpTemplate;
use dem::dem_contact::{DashpotSpec, LinearSpringDashpot};
use dem::dem_integrator::LocalDamping;
use dem::dem_walls::{MeshGeometry, MeshWall, Wall, WallShape};
use dem::{World, WorldConfig};
use dem_core::{DVec3, Material, MaterialTable, PairProperties, D3};
use std::sync::Arc;

/// The experiment's out-of-plane depth, m: masses and flow rates are scaled to it.
pub const PAPER_DEPTH: f64 = 0.73;

/// The slab's geometry and settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SlabSpec {
    /// Inside width, m (paper 0.31).
    pub width: f64,
    /// Fill height aimed at, m.
    pub fill_height: f64,
    /// Slab depth between the front and back glass, m.
    pub depth: f64,
    /// The 2D material (corn); its stiffness is scaled (module docs).
    pub material: BulkMaterial,
    /// Local damping during the fill and the discharge.
    pub fill_damping: f64,
    /// Local damping during the discharge.
    pub discharge_damping: f64,
    /// Solid fraction used to size the sample (above the settled one, so the top is levelled).
    pub sizing_fraction: f64,
    /// Solid fraction of the loose sample in its rain box.
    pub loose_fraction: f64,
    /// Bulk density the fill is brought to, kg/m^3 (`None`: Table 1's particle density).
    pub bulk_density_target: Option<f64>,
    /// Seed of the sample.
    pub seed: u64,
}

impl SlabSpec {
    /// The paper's silo width, the given fill height and slab depth, corn, fill damping 0.7, discharge
    /// damping 0.1 (the paper's silo value), sizing fraction 0.66 (the settled 3D packing is about 0.6),
    /// loose fraction 0.15 (random placement in a thin box jams above about 0.2), the density step to 778 kg/m^3.
    pub fn new(fill_height: f64, depth: f64, seed: u64) -> Self {
        Self {
            width: 0.31,
            fill_height,
            depth,
            material: BulkMaterial::corn(),
            fill_damping: 0.7,
            discharge_damping: 0.1,
            sizing_fraction: 0.66,
            loose_fraction: 0.15,
            bulk_density_target: Some(CORN_BULK_DENSITY),
            seed,
        }
    }

    /// The 3D particle stiffness (normal, shear), N/m (module docs).
    pub fn stiffness(&self) -> (f64, f64) {
        let s = 2.0 * 0.5 * builtin::CORN_WIDTH / PAPER_DEPTH;
        (
            self.material.normal_stiffness * s,
            self.material.shear_stiffness * s,
        )
    }
}

/// The 3D corn grain: two overlapping spheres of the 2D clump's radii at its centre distance.
pub fn corn_3d() -> Result<ClumpTemplate<D3>> {
    let c2 = builtin::corn();
    let (p, r) = (c2.offsets(), c2.radii());
    ClumpTemplate::new(
        "corn 3D",
        p.iter().map(|x| DVec3::new(x.x, x.y, 0.0)).collect(),
        r.to_vec(),
    )
    .impossible("3D corn template")
}

/// A filled slab.
pub struct FilledSlab {
    /// The world (gate closed).
    pub world: World<D3, LinearSpringDashpot>,
    /// The spec.
    pub spec: SlabSpec,
    /// Mass in the slab after the fill, kg (the slab's own, not scaled).
    pub mass: f64,
    /// Fill height, m (mean over ten columns of the highest grain top).
    pub height: f64,
    /// Bulk density of the fill, kg/m^3.
    pub bulk_density: f64,
    /// Bulk density before the density step, kg/m^3.
    pub bulk_density_first: f64,
    /// Particle density after the density step, kg/m^3.
    pub particle_density: f64,
    /// Whether the fill settled (speeds below 10 mm/s) in its time limits.
    pub settled: bool,
    /// Clumps after the fill.
    pub clumps: usize,
}

/// Index of the gate (the floor plane of the fill) in `World::walls`; walls 0-3 are left, right,
/// front, back.
pub const SLAB_GATE: usize = 4;

/// Mass method (kg, the slab's): clumps whose centre of mass is above the floor.
pub fn slab_mass(world: &World<D3, LinearSpringDashpot>) -> f64 {
    world
        .clumps()
        .bodies()
        .iter()
        .filter(|b| b.position.y > 0.0)
        .map(|b| b.mass)
        .sum()
}

/// Load method, instantaneous (kg, the slab's): the downward load of the grains on every wall
/// (planes and floor meshes) over g.
pub fn slab_load_mass(world: &World<D3, LinearSpringDashpot>) -> f64 {
    let planes: f64 = world.walls.iter().map(|w| w.force.y).sum();
    let meshes: f64 = world.mesh_walls().iter().map(|w| w.force.y).sum();
    -(planes + meshes) / G
}

fn mass_and_height(world: &World<D3, LinearSpringDashpot>, width: f64) -> (f64, f64) {
    let p = &world.particles;
    let mut tops = [0.0f64; 10];
    for i in 0..p.len() {
        let x = p.position[i].x / width + 0.5;
        if (0.0..1.0).contains(&x) && p.position[i].y > 0.0 {
            let c = (x * 10.0) as usize;
            tops[c] = tops[c].max(p.position[i].y + p.radius[i]);
        }
    }
    (slab_mass(world), tops.iter().sum::<f64>() / 10.0)
}

/// Builds the slab and fills it (module docs).
pub fn fill_slab(spec: &SlabSpec) -> Result<FilledSlab> {
    let m = &spec.material;
    let (kn, ks) = spec.stiffness();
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
    let cfg = WorldConfig::<D3> {
        gravity: DVec3::new(0.0, -G, 0.0),
        local_damping: Some(LocalDamping::new(spec.fill_damping).run_failed("fill damping")?),
        ..WorldConfig::default()
    };
    let mut world = World::new(law, mats, cfg).run_failed("world")?;
    let half = 0.5 * spec.width;
    for (point, normal) in [
        (DVec3::new(-half, 0.0, 0.0), DVec3::X),
        (DVec3::new(half, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Z),
        (DVec3::new(0.0, 0.0, spec.depth), -DVec3::Z),
        (DVec3::ZERO, DVec3::Y),
    ] {
        let shape = WallShape::plane(point, normal).run_failed("slab wall")?;
        world
            .add_wall(Wall::new(shape, glass).rigid())
            .run_failed("slab wall")?;
    }
    let template = corn_3d()?;
    let shapes = ShapeDistribution::single(template, builtin::corn_size());
    let mut settings = SampleSettings::new(m.particle_density);
    settings.seed = spec.seed;
    let solid = spec.sizing_fraction * spec.width * spec.fill_height * spec.depth;
    let box_height = solid / (spec.loose_fraction * spec.width * spec.depth);
    let bottom = 0.02;
    let container = Container::<D3>::Box {
        min: DVec3::new(-half, bottom, 0.0),
        max: DVec3::new(half, bottom + box_height, spec.depth),
    };
    let target = SampleTarget::Mass(solid * m.particle_density);
    let sample = generate(&shapes, &container, target, &settings).impossible("slab fill sample")?;
    world.add_sample(&sample, corn).run_failed("add sample")?;
    let top = bottom + box_height;
    let fall = (2.0 * top / ((1.0 - spec.fill_damping) * G)).sqrt();
    let mut settled = world
        .run_until_settled(0.01, fall, fall + 4.0)
        .run_failed("slab fill")?;
    let levelled = world.remove_where(|x| x.y > spec.fill_height);
    let (mut mass, mut height) = mass_and_height(&world, spec.width);
    let bulk_density_first = mass / (spec.width * height * spec.depth);
    let mut particle_density = m.particle_density;
    if let Some(target) = spec.bulk_density_target {
        let factor = target / bulk_density_first;
        world.scale_density(factor).run_failed("density step")?;
        particle_density *= factor;
    }
    if levelled.clumps > 0 || spec.bulk_density_target.is_some() {
        settled &= world
            .run_until_settled(0.01, 0.1, 2.0)
            .run_failed("slab fill, levelled")?;
        (mass, height) = mass_and_height(&world, spec.width);
    }
    let clumps = world.clumps().len();
    Ok(FilledSlab {
        world,
        spec: spec.clone(),
        mass,
        height,
        bulk_density: mass / (spec.width * height * spec.depth),
        bulk_density_first,
        particle_density,
        settled,
        clumps,
    })
}

/// A rectangle `x0..x1` by `0..depth` in the plane y = 0, as two triangles.
fn floor_piece(x0: f64, x1: f64, depth: f64) -> Result<Arc<MeshGeometry>> {
    let v = vec![
        DVec3::new(x0, 0.0, 0.0),
        DVec3::new(x1, 0.0, 0.0),
        DVec3::new(x1, 0.0, depth),
        DVec3::new(x0, 0.0, depth),
    ];
    Ok(Arc::new(
        MeshGeometry::triangles(v, vec![[0, 1, 2], [0, 2, 3]]).run_failed("slab floor")?,
    ))
}

/// The series of one slab discharge, scaled to the 730 mm depth.
#[derive(Clone, Debug, Default)]
pub struct SlabDischarge {
    /// Time since the gate opened, s.
    pub time: Vec<f64>,
    /// Mass method, kg at 730 mm depth.
    pub mass: Vec<f64>,
    /// Load method (sampling-interval means), kg at 730 mm depth.
    pub load: Vec<f64>,
    /// Load method, centred moving average, kg at 730 mm depth.
    pub load_smoothed: Vec<f64>,
    /// Removed so far, kg at 730 mm depth.
    pub removed: Vec<f64>,
    /// Flow rates, kg/s at 730 mm depth: mass method, smoothed load method.
    pub flow_rate: Option<f64>,
    /// See `flow_rate`.
    pub flow_rate_load: Option<f64>,
    /// Steps and time step, s.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
}

/// Opens the slot (`opening`, m) and discharges, sampling every `interval` s, until the scaled mass is
/// at or below `window.1` kg, or 2 % of the fill remains, or `max_time`; the flow rates are the window
/// slopes (`window` in kg at 730 mm depth). `each(t)` runs after each sample.
#[allow(clippy::too_many_arguments)]
pub fn discharge_slab(
    slab: &mut FilledSlab,
    opening: f64,
    window: (f64, f64),
    interval: f64,
    load_window: f64,
    max_time: f64,
    mut each: impl FnMut(f64),
) -> Result<SlabDischarge> {
    let half = 0.5 * slab.spec.width;
    let s = PAPER_DEPTH / slab.spec.depth;
    let w = &mut slab.world;
    w.walls[SLAB_GATE].shape =
        WallShape::plane(DVec3::new(0.0, -50.0, 0.0), DVec3::Y).run_failed("gate")?;
    let glass = w.walls[SLAB_GATE].material;
    for (x0, x1) in [(-half, -0.5 * opening), (0.5 * opening, half)] {
        let mesh = MeshWall::new(floor_piece(x0, x1, slab.spec.depth)?, glass)
            .run_failed("slab floor")?
            .rigid();
        w.add_mesh_wall(mesh).run_failed("slab floor")?;
    }
    w.set_local_damping(Some(
        LocalDamping::new(slab.spec.discharge_damping).run_failed("discharge damping")?,
    ));
    let dt = w.dt().run_failed("discharge time step")?;
    w.set_dt(dt).run_failed("discharge time step")?;
    let per = ((interval / dt).round() as u64).max(1);
    let t0 = w.time();
    let mut d = SlabDischarge {
        time: vec![0.0],
        mass: vec![slab_mass(w) * s],
        load: vec![slab_load_mass(w) * s],
        removed: vec![0.0],
        dt,
        ..Default::default()
    };
    let fill = slab.mass * s;
    loop {
        let mut load = 0.0;
        for _ in 0..per {
            w.step().run_failed("slab discharge step")?;
            load += slab_load_mass(w);
        }
        d.steps += per;
        let t = w.time() - t0;
        let m = slab_mass(w) * s;
        let out = w.remove_where(|x| x.y < -REMOVE_BELOW);
        let removed = d.removed.last().copied().unwrap_or(0.0) + out.mass * s;
        d.time.push(t);
        d.mass.push(m);
        d.load.push(load / per as f64 * s);
        d.removed.push(removed);
        each(t);
        if m <= window.1 || m < 0.02 * fill || t >= max_time {
            break;
        }
    }
    let half_n = (0.5 * load_window / interval).round() as usize;
    d.load_smoothed = centred_moving_average(&d.load, half_n);
    d.flow_rate = window_flow_rate(&d.time, &d.mass, window.0, window.1);
    d.flow_rate_load = window_flow_rate(&d.time, &d.load_smoothed, window.0, window.1);
    Ok(d)
}
