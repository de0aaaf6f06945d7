//! Shared laboratory primitives of the calibration programs (Coetzee & Els 2009, section 3):
//! a scene of the paper's bulk material, a container of plane walls, the fill (a loose
//! non-overlapping sample generated above or inside a container and rained in under gravity with
//! PFC local damping), the settle loop, and the mass found inside a region.
//!
//! `--material corn|gravel` ([`LabMaterial`]) selects the dimension: corn runs in 2D with the
//! corn clump ([`builtin::corn`], sizes [`builtin::corn_size`], discs of the material's depth),
//! gravel in 3D with the four gravel shapes ([`builtin::gravel_distribution`]). Code written
//! against [`LabDim`] runs both:
//!
//! ```no_run
//! use dem_experiments::lab::{Lab, LabDim, SettleCriteria};
//! use dem_experiments::materials::BulkMaterial;
//! use dem::dem_clump::generate::{Container, SampleTarget};
//! use dem::dem_core::VecOps;
//!
//! fn fill<D: LabDim>(m: &BulkMaterial, side: f64) -> dem_experiments::Result<f64> {
//!     let mut lab = Lab::<D>::new(m, m.particle_density)?;
//!     let lo = D::Vector::ZERO;
//!     let hi = D::Vector::ZERO + D::vector(side, side, side);
//!     let steel = lab.steel;
//!     lab.add_box_walls(lo, hi, steel)?;
//!     let region = lab.region_above(lo, hi, 0.0, 2.0 * side);
//!     lab.rain(&region, SampleTarget::Count(200), 1)?;
//!     lab.settle(&SettleCriteria::default(), |_| Ok(()))?;
//!     Ok(lab.mass_in_box(lo, hi))
//! }
//! ```
//!
//! Contact model (PFC, as the paper): linear springs k_n = k_s of the material (per particle,
//! two in series per contact), Coulomb friction, no viscous damping (restitution 1), PFC local
//! damping of the material (0.7). Walls are steel and glass plates with the particle stiffness
//! and the material-wall frictions of [`BulkMaterial`].

use crate::error::{ExperimentError, Result, ResultExt};
use crate::materials::BulkMaterial;
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{
    generate, Container, Sample, SampleSettings, SampleTarget, ShapeDistribution,
};
use dem::dem_clump::{ClumpDim, MassProperties};
use dem::prelude::*;
use dem_core::{Rotation, NO_BODY};

/// The material of a laboratory program, `--material corn|gravel`: corn in 2D, gravel in 3D.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LabMaterial {
    /// Corn, 2D, Table 1.
    Corn,
    /// Gravel, 3D, Table 3.
    Gravel,
}

impl LabMaterial {
    /// The paper's material ([`BulkMaterial::corn`] or [`BulkMaterial::gravel`]).
    pub fn bulk(self) -> BulkMaterial {
        match self {
            Self::Corn => BulkMaterial::corn(),
            Self::Gravel => BulkMaterial::gravel(),
        }
    }

    /// 2 for corn, 3 for gravel.
    pub fn dim(self) -> u8 {
        match self {
            Self::Corn => 2,
            Self::Gravel => 3,
        }
    }

    /// `corn` or `gravel`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Corn => "corn",
            Self::Gravel => "gravel",
        }
    }
}

/// A dimension with the paper's grains: D2 corn, D3 gravel.
pub trait LabDim: ClumpDim {
    /// The shape and size distribution of the grains.
    fn shapes() -> Result<ShapeDistribution<Self>>;
    /// A length scale of one grain, m: corn 12 mm (its length), gravel 19 mm (the middle sieve).
    fn grain_size() -> f64;
}

/// Taller loose regions tried, as multiples of the given one's height, when the random placement
/// jams before the last grain ([`place_loose`]).
pub const LOOSE_RETRY: [f64; 2] = [1.25, 1.5];

/// Draws per grain of the loose placements of the programs (the generator's default is 1000): the
/// largest gravel grains find no free place in 1000 draws in a loose sample of some thousand grains;
/// more draws change nothing where 1000 were enough (the same random sequence up to the first
/// success).
pub const LOOSE_MAX_ATTEMPTS: usize = 100_000;

/// A loose sample of `target` in `container`; if the random placement jams (a large gravel grain
/// finds no free place in `set.max_attempts` draws: the 250 mm oedometer at paper, seed 1, placed
/// 277 of 278; the paper drag bed of `dragline_3d` 10078 of 10079), the same draw again in a region
/// 1.25 and then 1.5 x as tall, upwards (grains placed above a vessel's walls fall into it). A
/// placement that fits the first time is unchanged.
pub fn place_loose<D: ClumpDim>(
    shapes: &ShapeDistribution<D>,
    container: &Container<D>,
    target: SampleTarget,
    set: &SampleSettings,
) -> Result<Sample<D>> {
    let mut r = generate(shapes, container, target, set);
    for f in LOOSE_RETRY {
        if !matches!(r, Err(dem::dem_clump::ClumpError::ContainerTooSmall { .. })) {
            break;
        }
        let taller = match *container {
            Container::Box { min, max } => {
                let up = D::up();
                let h = (max - min).dot(up);
                Container::Box {
                    min,
                    max: max + up * ((f - 1.0) * h),
                }
            }
            Container::Cylinder {
                base,
                radius,
                height,
            } => Container::Cylinder {
                base,
                radius,
                height: f * height,
            },
        };
        r = generate(shapes, &taller, target, set);
    }
    r.impossible("placing the loose sample")
}

fn clump_err(e: dem::dem_clump::ClumpError) -> ExperimentError {
    ExperimentError::impossible(e.to_string())
}

fn sim_err(e: SimulationError) -> ExperimentError {
    ExperimentError::run_failed(e.to_string())
}

impl LabDim for D2 {
    fn shapes() -> Result<ShapeDistribution<D2>> {
        Ok(ShapeDistribution::single(
            builtin::corn(),
            builtin::corn_size(),
        ))
    }
    fn grain_size() -> f64 {
        builtin::CORN_LENGTH
    }
}

impl LabDim for D3 {
    fn shapes() -> Result<ShapeDistribution<D3>> {
        builtin::gravel_distribution().map_err(clump_err)
    }
    fn grain_size() -> f64 {
        builtin::GRAVEL_SIEVES[2]
    }
}

/// When a fill counts as settled (see [`Lab::settle`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SettleCriteria {
    /// No clump or free particle faster than this, m/s. Default 5 mm/s.
    pub speed: f64,
    /// Step at least this long, s (the time to fall). Default 0.3 s.
    pub min_time: f64,
    /// Give up after this long, s (the outcome then says not settled). Default 5 s.
    pub max_time: f64,
    /// Steps between checks (and calls of the hook). Default 200.
    pub check_every: u64,
}

impl Default for SettleCriteria {
    fn default() -> Self {
        Self {
            speed: 5e-3,
            min_time: 0.3,
            max_time: 5.0,
            check_every: 200,
        }
    }
}

/// Where a settling started: the world's simulated time (s) and step count then.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SettleStart {
    /// Simulated time at the start, s.
    pub time: f64,
    /// Steps at the start.
    pub steps: u64,
}

/// What [`Lab::settle`] reached.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SettleOutcome {
    /// The speed criterion was met.
    pub settled: bool,
    /// Simulated time spent, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Largest clump or free-particle speed at the end, m/s.
    pub max_speed: f64,
}

/// A laboratory scene: a world of the paper's material with steel and glass wall materials,
/// and the mass properties of every clump added (to rebuild it at another density).
pub struct Lab<D: LabDim> {
    /// The simulation.
    pub world: World<D, LinearSpringDashpot>,
    /// The grains' material.
    pub particle: MaterialId,
    /// Steel walls: particle-wall friction `material.steel_friction`.
    pub steel: MaterialId,
    /// Glass walls: particle-wall friction `material.glass_friction`.
    pub glass: MaterialId,
    /// The bulk material (its density is the paper's; the scene's is [`Lab::particle_density`]).
    pub material: BulkMaterial,
    density: f64,
    props: Vec<MassProperties<D>>,
}

impl<D: LabDim> Lab<D> {
    /// An empty scene of `material` with particle density `particle_density` (kg/m^3): gravity
    /// -9.81 m/s^2 along "up", the material's local damping (PFC's, on every grain: see
    /// [`Lab::damp_contacts_only`]) and (2D) depth.
    pub fn new(material: &BulkMaterial, particle_density: f64) -> Result<Self> {
        let e = |e: dem_core::CoreError| ExperimentError::impossible(e.to_string());
        let mut mats = MaterialTable::new();
        let grain = Material::new(material.name, particle_density)
            .and_then(|m| m.with_stiffness(material.normal_stiffness, material.shear_stiffness))
            .and_then(|m| m.with_friction(material.friction))
            .map_err(e)?;
        let wall = |name: &str, mu: f64| {
            Material::new(name, 7800.0)
                .and_then(|m| m.with_stiffness(material.normal_stiffness, material.shear_stiffness))
                .and_then(|m| m.with_friction(mu))
        };
        let particle = mats.add(grain).map_err(e)?;
        let steel = mats
            .add(wall("steel", material.steel_friction).map_err(e)?)
            .map_err(e)?;
        let glass = mats
            .add(wall("glass", material.glass_friction).map_err(e)?)
            .map_err(e)?;
        // the table's default pair friction is the smaller one: set the measured wall frictions
        for (w, mu) in [
            (steel, material.steel_friction),
            (glass, material.glass_friction),
        ] {
            let pair = PairProperties::new(mu, 1.0, 0.0).map_err(e)?;
            mats.set_pair(particle, w, pair).map_err(e)?;
        }
        let cfg = WorldConfig::<D> {
            local_damping: Some(
                LocalDamping::new(material.local_damping)
                    .map_err(|x| ExperimentError::impossible(x.to_string()))?,
            ),
            depth: material.depth,
            ..WorldConfig::default()
        };
        let world = World::new(LinearSpringDashpot::new(), mats, cfg).map_err(sim_err)?;
        Ok(Self {
            world,
            particle,
            steel,
            glass,
            material: material.clone(),
            density: particle_density,
            props: Vec::new(),
        })
    }

    /// From now on local damping acts on grains in contact only ([`LocalDamping::contacts_only`],
    /// the same coefficient): grains in free flight fall at g. PFC's local damping of 0.7 on every
    /// grain brakes a falling grain to 0.3 g; the gravel funnel pour (`angle_of_repose --method
    /// funnel`, session 9) and the 3D gravel fill of `bulk_density` use this, so that their grains
    /// fall at g (the quick gravel fill: 18.6 s of CPU instead of 43.5, on a loaded machine). The
    /// shear box and the oedometer fill through [`crate::lab_scene`], not this lab, and keep
    /// PFC's damping. A scene rebuilt from this one ([`Lab::with_density`],
    /// [`Lab::keep_clumps`]) keeps it.
    pub fn damp_contacts_only(&mut self) {
        if let Some(d) = self.world.config().local_damping {
            self.world.set_local_damping(Some(d.contacts_only()));
        }
    }

    /// The grains' solid density in this scene, kg/m^3.
    pub fn particle_density(&self) -> f64 {
        self.density
    }

    /// A rigid plane wall of `wall` material through `point` with inward normal `normal`.
    pub fn add_plane(
        &mut self,
        point: D::Vector,
        normal: D::Vector,
        wall: MaterialId,
    ) -> Result<()> {
        let shape = WallShape::plane(point, normal)
            .map_err(|e| ExperimentError::impossible(e.to_string()))?;
        self.world
            .add_wall(Wall::new(shape, wall).rigid())
            .map_err(sim_err)?;
        Ok(())
    }

    /// An open-topped box container `lo <= x <= hi` of plane walls: the floor (normal "up") and
    /// one side per horizontal axis end (2 in 2D, 4 in 3D). The planes are unbounded, so grains
    /// poured from above the footprint stay inside; the top `hi`'s vertical component is the rim.
    pub fn add_box_walls(&mut self, lo: D::Vector, hi: D::Vector, wall: MaterialId) -> Result<()> {
        let up = D::N - 1;
        for k in 0..D::N {
            let e = unit::<D>(k);
            self.add_plane(lo, e, wall)?;
            if k != up {
                self.add_plane(hi, e * -1.0, wall)?;
            }
        }
        Ok(())
    }

    /// The box region over the footprint of `lo..hi` (horizontal axes, shrunk by one grain's
    /// half-size so grains do not start touching the walls) between heights `from` and `to` above
    /// `lo`'s vertical component: where a rain of grains is generated.
    pub fn region_above(&self, lo: D::Vector, hi: D::Vector, from: f64, to: f64) -> Container<D> {
        let up = D::N - 1;
        let mut a = [0.0; 3];
        let mut b = [0.0; 3];
        for k in 0..D::N {
            if k == up {
                a[k] = lo.get(k) + from;
                b[k] = lo.get(k) + to;
            } else {
                a[k] = lo.get(k);
                b[k] = hi.get(k);
            }
        }
        Container::Box {
            min: D::Vector::from_components(&a[..D::N]).expect("D::N components"),
            max: D::Vector::from_components(&b[..D::N]).expect("D::N components"),
        }
    }

    /// Generates a loose, non-overlapping sample of the material's grains in `region` (seeded
    /// by `seed`, particle density [`Lab::particle_density`], the world's depth) and adds it at
    /// rest. The generator does not see grains already in the world: `region` must be clear of
    /// them. Returns the number of clumps added.
    pub fn rain(
        &mut self,
        region: &Container<D>,
        target: SampleTarget,
        seed: u64,
    ) -> Result<usize> {
        self.rain_shapes(&D::shapes()?, region, target, seed)
    }

    /// As [`Lab::rain`], with the grains of `shapes` instead of the material's own distribution
    /// (e.g. the same shapes with scaled sizes).
    pub fn rain_shapes(
        &mut self,
        shapes: &ShapeDistribution<D>,
        region: &Container<D>,
        target: SampleTarget,
        seed: u64,
    ) -> Result<usize> {
        let mut set = SampleSettings::new(self.density);
        set.depth = self.material.depth;
        set.seed = seed;
        // a jam is retried taller ([`place_loose`])
        set.max_attempts = LOOSE_MAX_ATTEMPTS;
        let sample = place_loose(shapes, region, target, &set)?;
        self.world
            .add_sample(&sample, self.particle)
            .map_err(sim_err)?;
        self.props
            .extend(sample.clumps.iter().map(|c| c.properties.clone()));
        Ok(sample.clumps.len())
    }

    /// Steps until no clump or free particle moves faster than `c.speed` (after at least
    /// `c.min_time`), or `c.max_time` has passed, checking every `c.check_every` steps; `hook`
    /// runs after each chunk (progress bars, checkpoints) and may stop the run with an error.
    pub fn settle<F>(&mut self, c: &SettleCriteria, hook: F) -> Result<SettleOutcome>
    where
        F: FnMut(&mut World<D, LinearSpringDashpot>) -> Result<()>,
    {
        let start = SettleStart {
            time: self.world.time(),
            steps: self.world.steps(),
        };
        self.settle_from(c, start, false, hook)
    }

    /// [`Lab::settle`] of a settling that started at `start`; with `resumed`, the world holds the state
    /// a hook saw (a checkpoint taken in the hook), so the loop continues with that chunk's check, as
    /// the uninterrupted settle did after its hook, before it steps again.
    pub fn settle_from<F>(
        &mut self,
        c: &SettleCriteria,
        start: SettleStart,
        resumed: bool,
        hook: F,
    ) -> Result<SettleOutcome>
    where
        F: FnMut(&mut World<D, LinearSpringDashpot>) -> Result<()>,
    {
        self.settle_by(c, start, resumed, max_speed, hook)
    }

    /// [`Lab::settle`] counting only the clumps and free particles whose centre lies within
    /// `radius` (m) of the vertical axis through the origin: a heap settles while a grain that
    /// rolled off across the floor (a sphere on a plane rolls on: nothing damps a steady roll)
    /// still moves.
    pub fn settle_near_axis<F>(
        &mut self,
        c: &SettleCriteria,
        radius: f64,
        hook: F,
    ) -> Result<SettleOutcome>
    where
        F: FnMut(&mut World<D, LinearSpringDashpot>) -> Result<()>,
    {
        let start = SettleStart {
            time: self.world.time(),
            steps: self.world.steps(),
        };
        self.settle_from_near_axis(c, start, false, radius, hook)
    }

    /// [`Lab::settle_near_axis`] of a settling that started at `start` (see [`Lab::settle_from`]).
    pub fn settle_from_near_axis<F>(
        &mut self,
        c: &SettleCriteria,
        start: SettleStart,
        resumed: bool,
        radius: f64,
        hook: F,
    ) -> Result<SettleOutcome>
    where
        F: FnMut(&mut World<D, LinearSpringDashpot>) -> Result<()>,
    {
        self.settle_by(c, start, resumed, |w| max_speed_near_axis(w, radius), hook)
    }

    fn settle_by<F, S>(
        &mut self,
        c: &SettleCriteria,
        start: SettleStart,
        resumed: bool,
        speed: S,
        mut hook: F,
    ) -> Result<SettleOutcome>
    where
        F: FnMut(&mut World<D, LinearSpringDashpot>) -> Result<()>,
        S: Fn(&World<D, LinearSpringDashpot>) -> f64,
    {
        let (t0, s0) = (start.time, start.steps);
        let mut settled = false;
        let mut vmax;
        let mut skip_run = resumed;
        loop {
            if !skip_run {
                self.world.run(c.check_every.max(1)).map_err(sim_err)?;
                hook(&mut self.world)?;
            }
            skip_run = false;
            vmax = speed(&self.world);
            let t = self.world.time() - t0;
            if vmax <= c.speed && t >= c.min_time {
                settled = true;
                break;
            }
            if t >= c.max_time {
                break;
            }
        }
        Ok(SettleOutcome {
            settled,
            time: self.world.time() - t0,
            steps: self.world.steps() - s0,
            max_speed: vmax,
        })
    }

    /// Mass inside the box `lo..hi`, kg: see [`mass_in_box`].
    pub fn mass_in_box(&self, lo: D::Vector, hi: D::Vector) -> f64 {
        mass_in_box(&self.world, lo, hi)
    }

    /// The same scene at particle density `density` (kg/m^3): the same walls, every clump at its
    /// current pose, at rest, with mass and inertia scaled by `density / particle_density()`
    /// (the paper's density iteration: adjust, then let the system reach equilibrium again).
    /// Contact history and time start afresh.
    pub fn with_density(&self, density: f64) -> Result<Self> {
        self.rebuilt(density, |_, _| true)
    }

    /// The same scene with only the clumps that `keep` accepts (called with the clump's index
    /// and rigid body; the others are removed, e.g. to level a bed), every kept clump at its
    /// current pose, at rest; the walls, the mesh walls (not their bodies) and the density
    /// unchanged. Contact history and time start afresh.
    pub fn keep_clumps(
        &self,
        keep: impl Fn(usize, &dem::dem_integrator::RigidBody<D>) -> bool,
    ) -> Result<Self> {
        self.rebuilt(self.density, keep)
    }

    fn rebuilt(
        &self,
        density: f64,
        keep: impl Fn(usize, &dem::dem_integrator::RigidBody<D>) -> bool,
    ) -> Result<Self> {
        let f = density / self.density;
        let mut lab = Self::new(&self.material, density)?;
        // the damping as this scene has it ([`Lab::damp_contacts_only`])
        let d = self.world.config().local_damping;
        if lab.world.config().local_damping != d {
            lab.world.set_local_damping(d);
        }
        for w in &self.world.walls {
            lab.world.add_wall(w.clone()).map_err(sim_err)?;
        }
        for m in self.world.mesh_walls() {
            lab.world.add_mesh_wall(m.clone()).map_err(sim_err)?;
        }
        for (k, (b, p)) in self
            .world
            .clumps()
            .bodies()
            .iter()
            .zip(&self.props)
            .enumerate()
        {
            if !keep(k, b) {
                continue;
            }
            let mut q = p.clone();
            q.density = density;
            q.mass *= f;
            q.principal_inertia *= f;
            q.principal_orientation = D::Rotation::IDENTITY;
            lab.world
                .add_clump_with_properties(
                    &q,
                    b.position,
                    b.orientation,
                    D::Vector::ZERO,
                    D::AngVector::ZERO,
                    lab.particle,
                )
                .map_err(sim_err)?;
            let mut p2 = p.clone();
            p2.density = density;
            p2.mass *= f;
            p2.principal_inertia *= f;
            lab.props.push(p2);
        }
        Ok(lab)
    }

    /// The mass properties of every clump added, in clump order (what [`Lab::with_density`] scales).
    pub fn mass_properties(&self) -> &[MassProperties<D>] {
        &self.props
    }

    /// Continues a checkpointed scene: restores the world `state` (see [`World::restore`]) into this
    /// lab, which holds the scene's walls and materials, and takes `props` as the clumps' mass
    /// properties ([`Lab::mass_properties`] of the lab that was saved).
    pub fn restore(
        &mut self,
        state: dem::WorldState<D, <LinearSpringDashpot as ContactLaw<D>>::History>,
        props: Vec<MassProperties<D>>,
    ) -> Result<()> {
        self.world
            .restore(state)
            .map_err(|e| ExperimentError::run_failed(format!("--resume: {e}")))?;
        self.props = props;
        Ok(())
    }

    /// Total mass of the clumps, kg.
    pub fn clump_mass(&self) -> f64 {
        self.world.clumps().bodies().iter().map(|b| b.mass).sum()
    }
}

/// The unit vector along axis `k`.
pub fn unit<D: Dim>(k: usize) -> D::Vector {
    let mut c = [0.0; 3];
    c[k] = 1.0;
    D::Vector::from_components(&c[..D::N]).expect("D::N components")
}

fn inside<D: Dim>(x: D::Vector, lo: D::Vector, hi: D::Vector) -> bool {
    (0..D::N).all(|k| x.get(k) >= lo.get(k) && x.get(k) < hi.get(k))
}

/// Mass inside the box `lo <= x < hi`, kg: each clump counts whole where its centre of mass lies
/// inside, each free particle (no clump) where its centre lies inside. Counting grains by their
/// centre gives the mass per volume of the packing without bias for a cut through the bulk
/// (a grain cut by the boundary is in or out with probability its inside fraction); the lab's
/// level-struck container does the same on average. Clump members are not summed: in a [`World`]
/// each member carries its clump's whole mass.
pub fn mass_in_box<D: Dim, L: ContactLaw<D>>(
    world: &World<D, L>,
    lo: D::Vector,
    hi: D::Vector,
) -> f64 {
    let clumps: f64 = world
        .clumps()
        .bodies()
        .iter()
        .filter(|b| inside::<D>(b.position, lo, hi))
        .map(|b| b.mass)
        .sum();
    let p = &world.particles;
    let free: f64 = (0..p.len())
        .filter(|&i| p.body[i] == NO_BODY && inside::<D>(p.position[i], lo, hi))
        .map(|i| p.mass[i])
        .sum();
    clumps + free
}

/// The largest speed of a clump (centre of mass) or free particle, m/s.
pub fn max_speed<D: Dim, L: ContactLaw<D>>(world: &World<D, L>) -> f64 {
    let p = &world.particles;
    let free = (0..p.len())
        .filter(|&i| p.body[i] == NO_BODY)
        .map(|i| p.velocity[i].length())
        .fold(0.0, f64::max);
    world
        .clumps()
        .bodies()
        .iter()
        .map(|b| b.velocity.length())
        .fold(free, f64::max)
}

/// Horizontal distance of `x` from the vertical axis through the origin, m (2D: `|x|`).
pub fn distance_from_axis<D: Dim>(x: D::Vector) -> f64 {
    let x = D::to_3d(x);
    if D::N == 2 {
        x.x.abs()
    } else {
        x.x.hypot(x.y)
    }
}

/// [`max_speed`] over the clumps and free particles whose centre is within `radius` (m) of the
/// vertical axis through the origin ([`distance_from_axis`]), m/s.
pub fn max_speed_near_axis<D: Dim, L: ContactLaw<D>>(world: &World<D, L>, radius: f64) -> f64 {
    let p = &world.particles;
    let free = (0..p.len())
        .filter(|&i| p.body[i] == NO_BODY && distance_from_axis::<D>(p.position[i]) <= radius)
        .map(|i| p.velocity[i].length())
        .fold(0.0, f64::max);
    world
        .clumps()
        .bodies()
        .iter()
        .filter(|b| distance_from_axis::<D>(b.position) <= radius)
        .map(|b| b.velocity.length())
        .fold(free, f64::max)
}

/// Volume of the box `lo..hi`, m^3 (2D: area x `depth`).
pub fn box_volume<D: Dim>(lo: D::Vector, hi: D::Vector, depth: f64) -> f64 {
    let v: f64 = (0..D::N).map(|k| hi.get(k) - lo.get(k)).product();
    if D::N == 2 {
        v * depth
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hexagonal packing of discs (radius r, spacing 2r in x, sqrt(3) r between rows) has solid
    /// fraction pi / (2 sqrt 3) = 0.9069. Counted by centre in a box of whole lattice cells
    /// (n x m centres), the measured bulk density is rho pi / (2 sqrt 3) to round-off (1e-12).
    #[test]
    fn hexagonal_packing_has_its_known_bulk_density() {
        let (r, rho, depth) = (0.004, 855.0, 0.05);
        let mut mats = MaterialTable::new();
        let m = mats.add(Material::new("disc", rho).unwrap()).unwrap();
        let cfg = WorldConfig::<D2> {
            depth,
            ..WorldConfig::default()
        };
        let mut w = World::<D2, _>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
        let (nx, ny): (i32, i32) = (12, 10);
        let dy = 3f64.sqrt() * r;
        // one row more and one column more than counted, all around, to test the boundary
        for j in -1..=ny {
            for i in -1..=nx {
                let x = (i as f64 + 0.5 + 0.5 * (j.rem_euclid(2)) as f64) * 2.0 * r;
                let y = (j as f64 + 0.5) * dy;
                w.add_ball(DVec2::new(x, y), DVec2::ZERO, r, m).unwrap();
            }
        }
        let lo = DVec2::ZERO;
        let hi = DVec2::new(nx as f64 * 2.0 * r, ny as f64 * dy);
        // row j's centres: x in [(i + 0.5 (+0.5)) 2r]: exactly nx of them in [0, nx 2r)
        let bulk = mass_in_box(&w, lo, hi) / box_volume::<D2>(lo, hi, depth);
        let expect = rho * std::f64::consts::PI / (2.0 * 3f64.sqrt());
        assert!(
            ((bulk - expect) / expect).abs() < 1e-12,
            "{bulk} vs {expect}"
        );
    }

    /// `max_speed_near_axis` counts free particles and clumps by their centre's horizontal distance
    /// from the vertical axis (3D: sqrt(x^2 + y^2), the height left out): a ball rolling at 1 m/s
    /// 0.2 m out is seen within 0.25 m and not within 0.15 m; a ball at 0.1 m/s above the axis is.
    #[test]
    fn max_speed_near_axis_counts_by_horizontal_distance() {
        let mut mats = MaterialTable::new();
        let m = mats.add(Material::new("ball", 1000.0).unwrap()).unwrap();
        let mut w =
            World::<D3, _>::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
        w.add_ball(
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::new(0.1, 0.0, 0.0),
            0.01,
            m,
        )
        .unwrap();
        w.add_ball(
            DVec3::new(0.12, 0.16, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            0.01,
            m,
        )
        .unwrap();
        assert_eq!(max_speed(&w), 1.0);
        assert_eq!(max_speed_near_axis(&w, 0.25), 1.0);
        assert!((max_speed_near_axis(&w, 0.15) - 0.1).abs() < 1e-15);
        assert!((distance_from_axis::<D3>(DVec3::new(0.12, 0.16, 7.0)) - 0.2).abs() < 1e-15);
        assert_eq!(distance_from_axis::<D2>(DVec2::new(-0.3, 1.0)), 0.3);
    }
}
