//! [`World`]: particles, walls, a contact law and the stages that step them.

use crate::fused::{fused_forces, BlockPlan};
use crate::kernels::{
    gather, pair_forces, wall_forces, wall_stage, ContactStats, PairCtx, PairForce, WallContacts,
    WallForce, PAIR_CHUNK,
};
use crate::machines::Machines;
use crate::simd::run_plane_wall;
use crate::team::Shared;
use crate::{ClumpSet, EnergyLedger, SimulationError, WorldConfig};
use dem_broadphase::{ContactStore, NeighborList};
use dem_contact::ContactLaw;
use dem_core::{check_vector, Dim, Material, MaterialId, MaterialTable, ParticleSet, VecOps};
use dem_integrator::{
    deterministic_sum, KickDrift, KickDriftArrays, KickDriftSummary, LocalDamping, TimeStep,
    VelocityVerlet,
};
use dem_walls::Wall;

mod checkpoint;
mod clump_hooks;
mod removal;
pub use checkpoint::{
    write_atomically, MachinesState, MeshWallState, WallContactState, WorldState,
    CHECKPOINT_VERSION,
};
pub use removal::Removal;

/// A DEM scene and its time stepping, generic over the dimension `D` and the contact law `L`
/// (so a scene pays for exactly the law it uses: no rolling resistance unless `L` is a
/// `RollingResistance<_>`, no wall loop without walls, no damping pass without local damping).
///
/// One step is velocity Verlet (see `dem_integrator`): half kick, drift, neighbour-list rebuild if
/// a particle moved more than half the skin, contact forces (pairs in parallel, then a gather in
/// fixed order, then walls), PFC local damping, half kick.
pub struct World<D: Dim, L: ContactLaw<D>> {
    /// The particles. Adding particles between steps is allowed; the neighbour list is rebuilt.
    pub particles: ParticleSet<D>,
    /// The walls (see [`World::add_wall`]). A wall may also be pushed here directly between
    /// steps: the world sizes its contact lists to match and prepares again before the next step
    /// (test `tests/walls_pushed.rs`). Change a wall's shape or motion in place; to take one away,
    /// move it out of reach (removing one from the middle shifts the later walls' indices).
    pub walls: Vec<Wall<D>>,
    pub(crate) materials: MaterialTable,
    pub(crate) law: L,
    config: WorldConfig<D>,
    pair_overrides: Vec<(MaterialId, MaterialId, L::Params)>,
    pub(crate) wall_overrides: Vec<(MaterialId, MaterialId, L::Params)>,
    pair_params: Vec<L::Params>,
    pub(crate) wall_params: Vec<Vec<L::Params>>,
    wall_contacts: Vec<WallContacts<L::History>>,
    /// Per wall, the force on each candidate of the last evaluation.
    wall_out: Vec<Vec<WallForce<D>>>,
    /// Per wall, the contact stats of the last evaluation.
    wall_stats: Vec<ContactStats>,
    neighbors: NeighborList<D>,
    contacts: ContactStore<L::History>,
    /// Per-pair force buffer of the energy-tracking path (empty otherwise).
    pair_out: Vec<PairForce<D>>,
    /// Forces of the cross-block pairs of the fused path.
    cross_out: Vec<PairForce<D>>,
    pair_stats: Vec<ContactStats>,
    blocks: BlockPlan,
    /// Wall time of each block's pass 2 (ns), summed over the last `block_steps` steps of the
    /// fused path, for [`BlockPlan::rebalance`].
    block_nanos: Vec<u64>,
    block_steps: u32,
    damp_force: Vec<D::Vector>,
    damp_torque: Vec<D::AngVector>,
    dt: Option<f64>,
    limit: f64,
    time: f64,
    steps: u64,
    pub(crate) ready: bool,
    /// Mesh walls, bodies, servos: `None` (and free) until the first is added.
    pub(crate) machines: Option<Box<Machines<D, L>>>,
    ledger: EnergyLedger,
    potential_origin: f64,
    touching_pairs: usize,
    touching_wall: usize,
    skin: f64,
    /// Particles present at the last force evaluation: they come first in storage, since new
    /// ones are appended and storage is reordered only inside `prepare` and rebuilds.
    prepared_count: usize,
    clumps: ClumpSet<D>,
    /// The bookings of the last force evaluation (the ledger's trapezoid).
    pub(crate) ledger_prev: ContactStats,
    /// Per-step wall loads, when recording (see [`World::record_loads`]).
    pub(crate) load_series: Option<Box<crate::LoadSeries<D>>>,
    /// A half kick (s) left by the last step for the next one's kick-drift pass; 0 outside
    /// [`World::run`].
    deferred_kick: f64,
    /// The kick-drift pass of this step already set every force to `m g` and every torque to
    /// zero (the start of the fused force evaluation), so the evaluation need not.
    forces_started: bool,
    /// Per wall, the fused path's sums of the last evaluation: force (N) and torque (N m) on
    /// the wall, and the first candidate with a non-finite contact force.
    #[allow(clippy::type_complexity)]
    wall_sums: Vec<(D::Vector, D::AngVector, Option<usize>)>,
    /// Within one [`World::run`], a bound on how far any particle has moved since the neighbour
    /// list's last build, while it lets steps skip the displacement test ([`Travel`]); `None`:
    /// the next step tests.
    travel: Option<Travel>,
    /// Steps whose kick-drift pass read the reference positions for the displacement test.
    displacement_tests: u64,
}

/// An upper bound on the displacement of every particle since the neighbour list's last build,
/// kept from step to step inside one [`World::run`] (nothing else moves the particles there:
/// the calls between runs may, so every run and every [`World::step`] starts without one).
///
/// The displacement test of the sphere path reads the positions saved at the build, 24 bytes
/// per particle per step (at 80 000 spheres a sixth of what the kick-drift pass streams). A step
/// moves a particle by at most `|v| dt` plus the rounding of `x + v dt`, so the sum of
/// `max |v| dt` over the steps since a test that found every particle within `d` of its
/// reference, plus `d`, bounds every displacement; while that sum stays below half the skin no
/// particle can have tripped the test, and the step need not read the reference. When the next
/// step could cross (`Travel::clear`), its pass tests as before; when a step crosses
/// unforeseen, a separate pass tests. Either way the test runs on every step where it could
/// answer "stale", so the rebuilds fall on the same steps as with a test every step: the same
/// bits (test `travel_bound_gives_the_same_steps_and_bits`).
#[derive(Clone, Copy, Debug)]
struct Travel {
    /// The bound, m.
    bound: f64,
    /// The last step's part of it, m (0: unknown), to foresee the next step's.
    last: f64,
    /// The largest absolute position component at the last test, m: with the bound it bounds
    /// the positions since, for the rounding of their drifts.
    x_max: f64,
}

impl Travel {
    /// Relative margin on the bound for the rounding of the squares, roots and sums that
    /// compute it (each a few ulps; 1e-9 is millions of them).
    const MARGIN: f64 = 1e-9;

    /// After a test that found every squared displacement at most `d2_max` (m^2) and every
    /// position component within `x_max` (m) of zero; `last` (m) the last step's part of the
    /// bound before it (0: unknown).
    fn tested(d2_max: f64, x_max: f64, last: f64) -> Self {
        Travel {
            // + 1e-150: a displacement whose square underflowed
            bound: d2_max.sqrt() * (1.0 + Self::MARGIN) + 1e-150,
            last,
            x_max,
        }
    }

    /// No bound (the next step tests), but the last step's part of one, m, is known.
    fn untested(last: f64) -> Self {
        Travel {
            bound: f64::INFINITY,
            last,
            x_max: f64::INFINITY,
        }
    }

    /// Whether the next step, moving no further than twice this one, stays below `half` (m):
    /// then it need not test.
    fn clear(&self, half: f64) -> bool {
        // false for an infinite bound (`Travel::untested`)
        self.bound + 2.0 * self.last < half * (1.0 - 1e-6)
    }

    /// The bound after a drift by `dt` (s) at speeds up to `sqrt(v2_max)` (m/s): `|v| dt` with
    /// the margin, and the rounding of `x + v dt`, at most an ulp of the new position per
    /// component (`4 eps |x|` with the positions bounded by `x_max` and twice the bound).
    fn drifted(&self, v2_max: f64, dt: f64) -> Self {
        let speed = v2_max.sqrt() * dt * (1.0 + Self::MARGIN);
        let rounding = 4.0 * f64::EPSILON * (self.x_max + 2.0 * self.bound + 2.0 * speed);
        let step = speed + rounding;
        Travel {
            bound: (self.bound + step) * (1.0 + 4.0 * f64::EPSILON),
            last: step,
            x_max: self.x_max,
        }
    }

    /// Whether no particle can be further than `half` (m) from its reference.
    fn within(&self, half: f64) -> bool {
        self.bound < half * (1.0 - 1e-6)
    }
}

impl<D: Dim, L: ContactLaw<D>> World<D, L> {
    /// An empty world with contact law `law`, the materials `materials` and configuration
    /// `config` (gravity, damping, skin, checks).
    pub fn new(
        law: L,
        materials: MaterialTable,
        config: WorldConfig<D>,
    ) -> Result<Self, SimulationError> {
        config.validate()?;
        for m in materials.materials() {
            m.validate()?;
        }
        let neighbors = NeighborList::new(config.skin.unwrap_or(1.0))?;
        let particles = ParticleSet::with_depth(config.depth)?;
        Ok(Self {
            particles,
            walls: Vec::new(),
            materials,
            law,
            config,
            pair_overrides: Vec::new(),
            wall_overrides: Vec::new(),
            pair_params: Vec::new(),
            wall_params: Vec::new(),
            wall_contacts: Vec::new(),
            wall_out: Vec::new(),
            wall_stats: Vec::new(),
            neighbors,
            contacts: ContactStore::new(),
            pair_out: Vec::new(),
            cross_out: Vec::new(),
            pair_stats: Vec::new(),
            blocks: BlockPlan::default(),
            block_nanos: Vec::new(),
            block_steps: 0,
            damp_force: Vec::new(),
            damp_torque: Vec::new(),
            dt: None,
            limit: f64::INFINITY,
            time: 0.0,
            steps: 0,
            ready: false,
            machines: None,
            ledger: EnergyLedger::default(),
            potential_origin: 0.0,
            touching_pairs: 0,
            touching_wall: 0,
            skin: config.skin.unwrap_or(1.0),
            prepared_count: 0,
            clumps: ClumpSet::new(),
            load_series: None,
            ledger_prev: ContactStats::default(),
            deferred_kick: 0.0,
            forces_started: false,
            wall_sums: Vec::new(),
            travel: None,
            displacement_tests: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig<D> {
        &self.config
    }

    /// The material table.
    pub fn materials(&self) -> &MaterialTable {
        &self.materials
    }

    /// The contact law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// Adds a ball of material `material` (its density sets the mass). Returns its index.
    pub fn add_ball(
        &mut self,
        position: D::Vector,
        velocity: D::Vector,
        radius: f64,
        material: MaterialId,
    ) -> Result<usize, SimulationError> {
        let m: &Material = self.materials.get(material)?;
        let i = self
            .particles
            .add_ball(position, velocity, radius, m, material)?;
        self.ready = false;
        Ok(i)
    }

    /// Keeps the per-wall contact lists as long as [`World::walls`], for walls pushed onto (or
    /// popped off) the public `Vec` directly rather than through [`World::add_wall`]: a new wall
    /// gets empty lists and the world is prepared again before the next step, as after
    /// `add_wall`. (Removing a wall from the middle shifts the later walls' indices; their contact
    /// histories stay with the old index. Move a wall out of reach instead.)
    fn sync_wall_lists(&mut self) {
        let n = self.walls.len();
        if self.wall_contacts.len() == n && self.wall_out.len() == n && self.wall_stats.len() == n {
            return;
        }
        self.wall_contacts.resize_with(n, WallContacts::default);
        self.wall_out.resize_with(n, Vec::new);
        self.wall_stats.resize_with(n, ContactStats::default);
        self.ready = false;
    }

    /// Adds a wall; its material must be in the table. Returns its index.
    pub fn add_wall(&mut self, wall: Wall<D>) -> Result<usize, SimulationError> {
        self.materials.get(wall.material)?;
        self.walls.push(wall);
        self.wall_contacts.push(WallContacts::default());
        self.wall_out.push(Vec::new());
        self.wall_stats.push(ContactStats::default());
        self.ready = false;
        Ok(self.walls.len() - 1)
    }

    /// Replaces the parameters the law derives from materials for particle pairs of materials
    /// (a, b), e.g. a contact stiffness given directly as LIGGGHTS `hooke/stiffness` does.
    pub fn set_pair_params(&mut self, a: MaterialId, b: MaterialId, params: L::Params) {
        self.pair_overrides
            .retain(|(x, y, _)| !((*x == a && *y == b) || (*x == b && *y == a)));
        self.pair_overrides.push((a, b, params));
        self.ready = false;
    }

    /// Replaces the parameters for contacts of particles of material `particle` with walls of
    /// material `wall`.
    pub fn set_wall_params(&mut self, particle: MaterialId, wall: MaterialId, params: L::Params) {
        self.wall_overrides
            .retain(|(x, y, _)| !(*x == particle && *y == wall));
        self.wall_overrides.push((particle, wall, params));
        self.ready = false;
    }

    /// Sets the time step (s). It is checked against the stable limit before the next step; a
    /// step above the limit is refused with an error naming both numbers.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), SimulationError> {
        dem_core::check_positive("dt", dt)?;
        self.dt = Some(dt);
        self.ready = false;
        Ok(())
    }

    /// Sets gravity (m/s^2).
    pub fn set_gravity(&mut self, g: D::Vector) -> Result<(), SimulationError> {
        self.config.gravity = check_vector("gravity", g)?;
        Ok(())
    }

    /// Sets or removes PFC local damping.
    pub fn set_local_damping(&mut self, d: Option<LocalDamping>) {
        self.config.local_damping = d;
        self.ready = false;
    }

    /// The time step in use (s): the one set, or `safety x` the stable limit.
    pub fn dt(&mut self) -> Result<f64, SimulationError> {
        self.prepare()?;
        Ok(self.dt.unwrap_or(self.config.safety_factor * self.limit))
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The energy ledger (all zero unless `track_energy` is set in the configuration).
    pub fn ledger(&self) -> &EnergyLedger {
        &self.ledger
    }

    /// The neighbour-list skin in use, m (see [`WorldConfig::skin`]).
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Number of neighbour-list rebuilds so far.
    pub fn neighbor_rebuilds(&self) -> u64 {
        self.neighbors.rebuild_count()
    }

    /// Number of steps so far (of scenes of spheres without the energy ledger's damping path)
    /// whose kick-drift pass tested the displacements against the neighbour list's reference
    /// positions. Inside one [`World::run`] a step skips the test while a bound on every
    /// particle's travel shows it cannot answer "stale", with the same rebuilds as testing every
    /// step; a diagnostic of how often the test ran.
    pub fn displacement_tests(&self) -> u64 {
        self.displacement_tests
    }

    /// Particle pairs touching at the last force evaluation.
    pub fn touching_pairs(&self) -> usize {
        self.touching_pairs
    }

    /// Candidate pairs in the neighbour list (touching or within the skin).
    pub fn neighbor_pairs(&self) -> usize {
        self.contacts.len()
    }

    /// Particle-wall contacts at the last force evaluation.
    pub fn touching_wall_contacts(&self) -> usize {
        self.touching_wall
    }

    /// Coordination number: `2 x touching particle pairs / N` (wall contacts left out, as
    /// LAMMPS `contact/atom` counts).
    pub fn coordination_number(&self) -> f64 {
        if self.particles.is_empty() {
            0.0
        } else {
            2.0 * self.touching_pairs as f64 / self.particles.len() as f64
        }
    }

    fn resolve_params(&mut self) -> Result<(), SimulationError> {
        let n = self.materials.len();
        let mats = self.materials.materials();
        let mut pp = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let (ia, ib) = (MaterialId(a as u16), MaterialId(b as u16));
                let over = self
                    .pair_overrides
                    .iter()
                    .find(|(x, y, _)| (*x == ia && *y == ib) || (*x == ib && *y == ia));
                pp.push(match over {
                    Some(o) => o.2,
                    None => self.law.pair_params(
                        &mats[a],
                        Some(&mats[b]),
                        self.materials.pair(ia, ib),
                    )?,
                });
            }
        }
        let mut wp = Vec::with_capacity(self.walls.len());
        for w in &self.walls {
            let mut row = Vec::with_capacity(n);
            for (a, ma) in mats.iter().enumerate() {
                let ia = MaterialId(a as u16);
                let over = self
                    .wall_overrides
                    .iter()
                    .find(|(x, y, _)| *x == ia && *y == w.material);
                row.push(match over {
                    Some(o) => o.2,
                    None => {
                        let mw = self.materials.get(w.material)?;
                        let b = if w.rigid { None } else { Some(mw) };
                        self.law
                            .pair_params(ma, b, self.materials.pair(ia, w.material))?
                    }
                });
            }
            wp.push(row);
        }
        self.pair_params = pp;
        self.wall_params = wp;
        self.resolve_machine_params()
    }

    /// The stable time-step limit of the scene (s) and what sets it: the smallest critical step
    /// `2 sqrt(m*/k)` over every material pair that can touch (lightest and smallest particle of
    /// each material; a material with a single particle has no self pair) and every wall, with k the law's stiffer of normal and tangential stiffness
    /// (Hertz: at an overlap of `expected_overlap_fraction` of the effective radius).
    pub fn stable_time_step(&mut self) -> Result<(f64, String), SimulationError> {
        self.resolve_params()?;
        let n = self.materials.len();
        let mut m_min = vec![f64::INFINITY; n];
        let mut r_min = vec![f64::INFINITY; n];
        let mut count = vec![0usize; n];
        for i in 0..self.particles.len() {
            let k = self.particles.material[i].0 as usize;
            if k >= n {
                return Err(SimulationError::UnknownMaterial {
                    what: format!("particle {}", i),
                    id: k as u16,
                    count: n,
                });
            }
            count[k] += 1;
            let b = self.particles.body[i];
            let m = if b == dem_core::NO_BODY {
                self.particles.mass[i]
            } else {
                self.clumps.contact_mass(b as usize)
            };
            m_min[k] = m_min[k].min(m);
            r_min[k] = r_min[k].min(self.particles.radius[i]);
        }
        let frac = self.config.expected_overlap_fraction;
        let mut best = (f64::INFINITY, String::from("no contacts possible"));
        for a in 0..n {
            if !m_min[a].is_finite() {
                continue;
            }
            for b in a..n {
                // a material pair is possible only with two particles (a lone ball of a
                // material cannot touch another of the same material)
                if !m_min[b].is_finite() || (a == b && count[a] < 2) {
                    continue;
                }
                let m = m_min[a] * m_min[b] / (m_min[a] + m_min[b]);
                let r = r_min[a] * r_min[b] / (r_min[a] + r_min[b]);
                let dt = self
                    .law
                    .critical_time_step(&self.pair_params[a * n + b], m, r, frac * r);
                if dt < best.0 {
                    best = (
                        dt,
                        format!("contact of materials {a} and {b}, m* = {m:e} kg"),
                    );
                }
            }
            let mesh_params = self.machines.as_ref().map_or(&[][..], |m| &m.params[..]);
            for (w, row) in self.wall_params.iter().chain(mesh_params).enumerate() {
                let (m, r) = (m_min[a], r_min[a]);
                let dt = self.law.critical_time_step(&row[a], m, r, frac * r);
                if dt < best.0 {
                    best = (
                        dt,
                        format!("contact of material {a} with wall {w}, m* = {m:e} kg"),
                    );
                }
            }
        }
        Ok(best)
    }

    /// Resolves parameters, checks the time step, builds neighbour lists and evaluates the
    /// forces of the current state. Called by the first [`World::step`]; call it directly to
    /// see forces before stepping.
    pub fn prepare(&mut self) -> Result<(), SimulationError> {
        self.sync_wall_lists();
        if self.ready {
            return Ok(());
        }
        let (limit, reason) = self.stable_time_step()?;
        self.limit = limit;
        if let Some(dt) = self.dt {
            if limit.is_finite() {
                TimeStep::checked(dt, limit, &reason)?;
            }
        } else if !limit.is_finite() {
            // nothing can touch: any step is stable; take one that moves a particle by at most
            // a tenth of its radius per step at 1 m/s
            self.limit = (self
                .particles
                .radius
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min)
                * 0.1)
                .min(1e-3)
                / self.config.safety_factor;
        }
        let n = self.particles.len();
        let skin = match self.config.skin {
            Some(s) => s,
            None if n > 0 => 0.4 * self.particles.radius.iter().sum::<f64>() / n as f64,
            None => 1.0,
        };
        if skin != self.skin {
            self.neighbors = NeighborList::new(skin)?;
            self.skin = skin;
        }
        let tracked_damping = self.config.track_energy && self.config.local_damping.is_some();
        self.damp_force = if tracked_damping {
            vec![D::Vector::ZERO; n]
        } else {
            Vec::new()
        };
        self.damp_torque = if tracked_damping {
            vec![D::AngVector::ZERO; n]
        } else {
            Vec::new()
        };
        // Nor may the particles that were already there get new forces: those of the last step
        // were computed with the half-step velocities velocity Verlet pairs them with; only the
        // newcomers take the forces evaluated here.
        // (taken before the rebuild, which may reorder the storage)
        let old_forces = (self.steps > 0).then(|| self.forces_by_id());
        let old_loads = (self.steps > 0).then(|| self.clumps.loads());
        self.rebuild_neighbors();
        self.ready = true;
        let dt = self.dt.unwrap_or(self.config.safety_factor * self.limit);
        // Mid-run (particles or walls added between steps) the forces of the current state are
        // evaluated again, but the state has not advanced: the contact histories must not take
        // a second increment for the same step.
        let saved = (self.steps > 0).then(|| {
            let walls: Vec<Vec<L::History>> = self
                .wall_contacts
                .iter()
                .map(|w| w.history.clone())
                .collect();
            let meshes: Vec<_> = self.machines.as_ref().map_or(Vec::new(), |m| {
                m.contacts.iter().map(|c| c.history.clone()).collect()
            });
            (self.contacts.history().to_vec(), walls, meshes)
        });
        if let Some(m) = self.machines.as_mut() {
            m.sync_schedules(self.time);
        }
        let stats = self.compute_forces(dt);
        if let Some((pairs, walls, meshes)) = saved {
            self.contacts.history_mut().copy_from_slice(&pairs);
            for (wc, h) in self.wall_contacts.iter_mut().zip(walls) {
                wc.history = h;
            }
            if let Some(m) = self.machines.as_mut() {
                for (c, h) in m.contacts.iter_mut().zip(meshes) {
                    c.history = h;
                }
            }
        }
        if let Some(m) = self.machines.as_mut() {
            m.body_forces(self.time, self.config.gravity);
        }
        let stats = stats?;
        if let Some(old) = old_loads {
            self.clumps.restore_loads(&old);
        }
        if let Some(old) = old_forces {
            let p = &mut self.particles;
            for i in 0..p.len() {
                if let Ok(k) = old.binary_search_by_key(&p.id[i], |e| e.0) {
                    p.force[i] = old[k].1;
                    p.torque[i] = old[k].2;
                }
            }
        }
        self.prepared_count = self.particles.len();
        if self.config.track_energy && !self.ledger.started {
            self.potential_origin = self.gravity_potential();
            self.update_ledger(&stats);
        }
        Ok(())
    }

    /// (id, force, torque) of every particle that has had its forces evaluated, sorted by id.
    #[allow(clippy::type_complexity)]
    fn forces_by_id(&self) -> Vec<(dem_core::ParticleId, D::Vector, D::AngVector)> {
        let p = &self.particles;
        let n = self.prepared_count.min(p.len());
        let mut v: Vec<_> = (0..n).map(|i| (p.id[i], p.force[i], p.torque[i])).collect();
        v.sort_unstable_by_key(|e| e.0);
        v
    }

    fn rebuild_neighbors(&mut self) {
        // the reference positions are now the present ones: the next step tests (`Travel`)
        self.travel = None;
        if self.config.spatial_sort && self.particles.len() > 1 {
            let cell = 2.0 * self.particles.max_radius() + self.skin;
            if let Ok(order) = dem_broadphase::spatial_order::<D>(
                &self.particles.position,
                cell,
                self.config.cell_order,
            ) {
                self.particles.permute(&order);
                if !self.clumps.is_empty() {
                    self.clumps.refresh_index(&self.particles);
                }
                if !self.damp_force.is_empty() {
                    let f: Vec<_> = order.iter().map(|&k| self.damp_force[k as usize]).collect();
                    let t: Vec<_> = order
                        .iter()
                        .map(|&k| self.damp_torque[k as usize])
                        .collect();
                    self.damp_force = f;
                    self.damp_torque = t;
                }
            }
        }
        let p = &self.particles;
        let n = p.len();
        self.neighbors.build(&p.position, &p.radius, n, &p.body);
        self.contacts.sync(self.neighbors.pairs(), &p.id);
        self.blocks.invalidate();
        self.size_buffers();
        let p = &self.particles;
        for (w, wc) in self.walls.iter().zip(self.wall_contacts.iter_mut()) {
            wc.rebuild(w, p, self.skin);
        }
        if let Some(m) = self.machines.as_mut() {
            m.rebuild(p, self.skin);
        }
    }

    /// Sizes the per-pair buffers to the contact store (the energy-tracking path only: the
    /// fused path needs a buffer for the cross-block pairs alone, sized with its plan).
    fn size_buffers(&mut self) {
        let np = if self.config.track_energy {
            self.contacts.len()
        } else {
            0
        };
        self.pair_out.resize(np, PairForce::default());
        self.pair_out.shrink_to(np);
        self.pair_stats
            .resize(np.div_ceil(PAIR_CHUNK), ContactStats::default());
        self.blocks.invalidate();
        self.wall_out.resize_with(self.walls.len(), Vec::new);
        self.wall_stats
            .resize(self.walls.len(), ContactStats::default());
    }

    fn gravity_potential(&self) -> f64 {
        let p = &self.particles;
        let g = self.config.gravity;
        -deterministic_sum(p.len(), |i| p.mass[i] * g.dot(p.position[i]))
            + self.clumps.energy_correction(p, g)[2]
            + self
                .machines
                .as_ref()
                .map_or(0.0, |m| m.potential_energy(g))
    }

    /// Forces at the current positions with the current velocities. On error the velocities are
    /// untouched.
    fn compute_forces(&mut self, dt: f64) -> Result<ContactStats, SimulationError> {
        if self.config.track_energy {
            self.compute_forces_impl::<true>(dt)
        } else {
            self.compute_forces_impl::<false>(dt)
        }
    }

    fn compute_forces_impl<const TRACK: bool>(
        &mut self,
        dt: f64,
    ) -> Result<ContactStats, SimulationError> {
        let n_mat = self.materials.len();
        let gravity = self.config.gravity;
        let (stats, bad) = if TRACK {
            // buffered: per-chunk energy sums in a fixed order, then the gather
            let ctx = PairCtx {
                law: &self.law,
                params: &self.pair_params,
                n_materials: n_mat,
                p: &self.particles,
                dt,
                overlap_limit: self.config.max_overlap_fraction,
            };
            debug_assert_eq!(self.pair_out.len(), self.contacts.len());
            let (pairs, hist) = self.contacts.pairs_and_history_mut();
            pair_forces::<D, L, TRACK>(&ctx, pairs, hist, &mut self.pair_out, &mut self.pair_stats);
            let mut stats = ContactStats::default();
            for s in &self.pair_stats {
                stats.merge(s);
            }
            let bad = gather(
                &mut self.particles,
                gravity,
                &self.pair_out,
                self.contacts.incidence_offsets(),
                self.contacts.incidence(),
            );
            wall_stage::<D, L, TRACK>(
                &self.law,
                &self.wall_params,
                &self.walls,
                &mut self.wall_contacts,
                &mut self.wall_out,
                &mut self.wall_stats,
                &self.particles,
                dt,
            );
            (stats, bad)
        } else {
            // fused: the same bits without the buffer pass (see `fused`)
            let n = self.particles.len();
            let workers = rayon::current_num_threads();
            if !self.blocks.fits(n, self.contacts.len(), workers) {
                self.blocks.build(n, self.contacts.pairs(), workers);
                self.cross_out
                    .resize(self.blocks.cross_pairs(), PairForce::default());
                // the blocks' work changed: time the new cut afresh
                self.block_nanos.clear();
                self.block_nanos.resize(self.blocks.blocks(), 0);
                self.block_steps = 0;
            }
            let mut force = std::mem::take(&mut self.particles.force);
            let mut torque = std::mem::take(&mut self.particles.torque);
            let ctx = PairCtx {
                law: &self.law,
                params: &self.pair_params,
                n_materials: n_mat,
                p: &self.particles,
                dt,
                overlap_limit: self.config.max_overlap_fraction,
            };
            let (pairs, hist) = self.contacts.pairs_and_history_mut();
            let (law, wall_params, walls) = (&self.law, &self.wall_params, &self.walls);
            self.wall_sums
                .resize(walls.len(), (D::Vector::ZERO, D::AngVector::ZERO, None));
            let wall_contacts = Shared::new(&mut self.wall_contacts);
            let wall_out = Shared::new(&mut self.wall_out);
            let wall_stats = Shared::new(&mut self.wall_stats);
            let wall_sums = Shared::new(&mut self.wall_sums);
            let particles = &self.particles;
            let wall_lanes = crate::simd::LinearD3::new(&ctx);
            // the wall contacts read positions and velocities only: they run beside the
            // cross-block pairs, one part per wall (so the team shares them out); each part also
            // sums its wall's load (force and torque on the wall, in candidate order, as the
            // serial loop of the energy-tracking path does) and notes its first non-finite
            // contact force
            let wall_part = |w: usize| {
                // SAFETY: one part per wall, each takes its own entries
                let (wc, o, st, sum) = unsafe {
                    (
                        &mut wall_contacts.range(w, w + 1)[0],
                        &mut wall_out.range(w, w + 1)[0],
                        &mut wall_stats.range(w, w + 1)[0],
                        &mut wall_sums.range(w, w + 1)[0],
                    )
                };
                *st = ContactStats::default();
                // a plane wall of the benchmark's kind through the 4-lane kernel (the same bits)
                let lanes = wall_lanes.as_ref().filter(|_| !TRACK);
                if !lanes.is_some_and(|k| {
                    run_plane_wall::<D, L>(k, &wall_params[w], &walls[w], wc, o, st)
                }) {
                    wall_forces::<D, L, TRACK>(
                        law,
                        &wall_params[w],
                        &walls[w],
                        wc,
                        particles,
                        dt,
                        o,
                        st,
                    );
                }
                let origin = walls[w].torque_origin;
                let mut wf = D::Vector::ZERO;
                let mut wt = D::AngVector::ZERO;
                let mut first_bad = None;
                for (k, f) in o.iter().enumerate() {
                    if !f.touching {
                        continue;
                    }
                    wf -= f.force;
                    wt += D::cross(f.point - origin, -f.force);
                    if !(f.force.is_finite_vec() && f.torque.is_finite_vec()) {
                        first_bad = Some(k);
                        break;
                    }
                }
                *sum = (wf, wt, first_bad);
            };
            // pass 2 adds each block's wall forces after its pairs, walls in order: every
            // particle's sum in the order of the serial loop. A block visits only the
            // candidates of its own particles (`in_range`); a candidate that does not touch
            // holds a zero force and torque (`WallForce::none`), whose addition leaves a sum
            // unchanged (sums are never -0.0: `fused` module docs), so it is added without a
            // test
            let wall_add = |p0: usize, force: &mut [D::Vector], torque: &mut [D::AngVector]| {
                let phi = p0 + force.len();
                for w in 0..walls.len() {
                    // SAFETY: pass 1, which wrote these, is over; pass 2 only reads them
                    let (wc, o) = unsafe { (&wall_contacts.all()[w], &wall_out.all()[w]) };
                    for &(i, k) in wc.in_range(p0, phi) {
                        let (i, f) = (i as usize - p0, &o[k as usize]);
                        force[i] += f.force;
                        torque[i] += f.torque;
                    }
                }
            };
            let started = std::mem::take(&mut self.forces_started);
            let (stats, bad) = fused_forces::<D, L>(
                &ctx,
                &self.blocks,
                started,
                pairs,
                hist,
                &mut self.cross_out,
                &mut force,
                &mut torque,
                gravity,
                walls.len(),
                &wall_part,
                &wall_add,
                &mut self.block_nanos,
            );
            self.particles.force = force;
            self.particles.torque = torque;
            self.block_steps += 1;
            if self.block_steps == REBALANCE_STEPS {
                // the cuts follow the threads' measured speeds (no bit depends on them)
                self.blocks.rebalance(&self.block_nanos);
                self.block_nanos.fill(0);
                self.block_steps = 0;
            }
            let bad =
                bad.map(|(i, force_finite)| (i, if force_finite { "torque" } else { "force" }));
            (stats, bad)
        };
        self.touching_pairs = stats.touching;
        let mut stats = stats;
        let limit = self.config.max_overlap_fraction;
        if stats.worst_ratio > limit {
            let [a, b] = self.contacts.pairs()[stats.worst_index];
            let (a, b) = (a as usize, b as usize);
            return Err(SimulationError::ExcessiveOverlap {
                step: self.steps,
                particle: self.particles.id[a],
                other: format!("particle {}", self.particles.id[b].0),
                overlap: stats.worst_overlap,
                radius: self.particles.radius[a].min(self.particles.radius[b]),
                limit_fraction: limit,
            });
        }
        if let Some((i, q)) = bad {
            return Err(SimulationError::NonFinite {
                step: self.steps,
                particle: self.particles.id[i],
                quantity: q,
            });
        }
        self.touching_wall = 0;
        for w in 0..self.walls.len() {
            let ws = self.wall_stats[w];
            if ws.worst_ratio > limit {
                let i = self.wall_contacts[w].particles[ws.worst_index] as usize;
                return Err(SimulationError::ExcessiveOverlap {
                    step: self.steps,
                    particle: self.particles.id[i],
                    other: format!("wall {w}"),
                    overlap: ws.worst_overlap,
                    radius: self.particles.radius[i],
                    limit_fraction: limit,
                });
            }
            let wall = &mut self.walls[w];
            let non_finite = |i: usize| SimulationError::NonFinite {
                step: self.steps,
                particle: self.particles.id[i],
                quantity: "wall force",
            };
            let (wf, wt) = if !TRACK {
                // the fused path added the wall forces onto the particles in pass 2 and summed
                // the wall's load in its part of pass 1
                let (wf, wt, first_bad) = self.wall_sums[w];
                if let Some(k) = first_bad {
                    return Err(non_finite(self.wall_contacts[w].particles[k] as usize));
                }
                (wf, wt)
            } else {
                let mut wf = D::Vector::ZERO;
                let mut wt = D::AngVector::ZERO;
                for (k, f) in self.wall_out[w].iter().enumerate() {
                    if !f.touching {
                        continue;
                    }
                    let i = self.wall_contacts[w].particles[k] as usize;
                    self.particles.force[i] += f.force;
                    self.particles.torque[i] += f.torque;
                    wf -= f.force;
                    wt += D::cross(f.point - wall.torque_origin, -f.force);
                    if !(f.force.is_finite_vec() && f.torque.is_finite_vec()) {
                        return Err(non_finite(i));
                    }
                }
                (wf, wt)
            };
            wall.force = wf;
            wall.torque = wt;
            wall.contacts = ws.touching;
            self.touching_wall += ws.touching;
            stats.merge(&ws);
        }
        if let Some(m) = self.machines.as_mut() {
            let (p, law, step) = (&mut self.particles, &self.law, self.steps);
            let before = stats.touching;
            m.forces::<TRACK>(law, p, dt, limit, step, &mut stats)?;
            self.touching_wall += stats.touching - before;
        }
        if !self.clumps.is_empty() {
            let d = self.config.local_damping;
            self.clumps.gather(&mut self.particles, gravity, d);
        }
        // members only (and no ledger): the gather left every particle's force and torque at
        // zero, which local damping keeps zero (|0| sign(v) (-alpha) added to +0 is +0), and the
        // particles' own kicks, the only readers, are skipped (`members_only`)
        let skip_damping = !TRACK && self.members_only();
        if let Some(d) = self.config.local_damping.filter(|_| !skip_damping) {
            self.apply_local_damping::<TRACK>(d);
        }
        Ok(stats)
    }

    fn apply_local_damping<const TRACK: bool>(&mut self, d: LocalDamping) {
        use rayon::prelude::*;
        if d.contacts_only {
            return self.apply_contact_damping::<TRACK>(d);
        }
        let ParticleSet {
            force,
            torque,
            velocity,
            omega,
            ..
        } = &mut self.particles;
        if TRACK {
            force
                .par_iter_mut()
                .zip(velocity.par_iter())
                .zip(self.damp_force.par_iter_mut())
                .with_min_len(KICK_PART)
                .for_each(|((f, v), df)| {
                    *df = d.force(*f, *v);
                    *f += *df;
                });
            torque
                .par_iter_mut()
                .zip(omega.par_iter())
                .zip(self.damp_torque.par_iter_mut())
                .with_min_len(KICK_PART)
                .for_each(|((t, w), dt)| {
                    *dt = d.force(*t, *w);
                    *t += *dt;
                });
        } else {
            force
                .par_iter_mut()
                .zip(velocity.par_iter())
                .with_min_len(KICK_PART)
                .for_each(|(f, v)| *f += d.force(*f, *v));
            torque
                .par_iter_mut()
                .zip(omega.par_iter())
                .with_min_len(KICK_PART)
                .for_each(|(t, w)| *t += d.force(*t, *w));
        }
    }

    /// [`LocalDamping::contacts_only`]: a particle whose force is exactly its weight (the force
    /// pass's start `m g`) and whose torque is zero touches nothing and is not damped. Clump
    /// members were gathered into their bodies (force and torque zero): the damping of a zero
    /// force is zero either way.
    fn apply_contact_damping<const TRACK: bool>(&mut self, d: LocalDamping) {
        use rayon::prelude::*;
        let g = self.config.gravity;
        let ParticleSet {
            force,
            torque,
            velocity,
            omega,
            mass,
            ..
        } = &mut self.particles;
        let damp = move |f: &mut D::Vector,
                         t: &mut D::AngVector,
                         v: D::Vector,
                         w: D::AngVector,
                         m: f64| {
            let free = *f == g * m + D::Vector::ZERO && *t == D::AngVector::ZERO;
            let (a, b) = if free {
                (D::Vector::ZERO, D::AngVector::ZERO)
            } else {
                (d.force(*f, v), d.force(*t, w))
            };
            *f += a;
            *t += b;
            (a, b)
        };
        let state = force
            .par_iter_mut()
            .zip(torque.par_iter_mut())
            .zip(velocity.par_iter().zip(omega.par_iter()))
            .zip(mass.par_iter())
            .with_min_len(KICK_PART);
        if TRACK {
            state
                .zip(
                    self.damp_force
                        .par_iter_mut()
                        .zip(self.damp_torque.par_iter_mut()),
                )
                .for_each(|((((f, t), (v, w)), &m), (df, dt))| {
                    (*df, *dt) = damp(f, t, *v, *w, m);
                });
        } else {
            state.for_each(|(((f, t), (v, w)), &m)| {
                damp(f, t, *v, *w, m);
            });
        }
    }

    fn half_kick(&mut self, h: f64) {
        if self.config.track_energy && self.config.local_damping.is_some() {
            let w = VelocityVerlet::kick_with_work(
                &mut self.particles,
                h,
                &self.damp_force,
                &self.damp_torque,
            );
            self.ledger.dissipated_local_damping -= w;
        } else if !self.members_only() {
            VelocityVerlet::kick(&mut self.particles, h);
        }
    }

    /// Whether every particle is a clump member: then the particles' own kicks and drift are
    /// skipped outside the energy-ledger path, as the clump stages overwrite all they write
    /// (the members' force and torque are zero after the gather, and `ClumpSet::sync` sets
    /// their velocities and spins after each body kick, and their positions and orientations
    /// after the drift).
    fn members_only(&self) -> bool {
        !self.clumps.is_empty() && self.clumps.member_slots() == self.particles.len()
    }

    fn update_ledger(&mut self, stats: &ContactStats) {
        let p = &self.particles;
        let l = &mut self.ledger;
        l.kinetic_translational = p.kinetic_energy_translational();
        l.kinetic_rotational = p.kinetic_energy_rotational();
        l.elastic = stats.elastic;
        // the dissipation of an evaluation is that of the spring increment since the last one
        // (booked as it comes); a wall force acts over two half kicks (the end of its step and
        // the start of the next), so a step books the mean of its own and the last
        // evaluation's wall work (trapezoid): the booked work then matches the kicks made,
        // also for a scene that starts in contact with a moving wall
        if l.started {
            l.dissipated_dashpot += stats.dashpot;
            l.dissipated_slip += stats.slip;
            l.dissipated_rolling += stats.rolling;
            l.work_walls += 0.5 * (self.ledger_prev.wall_work + stats.wall_work);
        }
        self.ledger_prev = *stats;
        let g = self.config.gravity;
        let pe = -deterministic_sum(p.len(), |i| p.mass[i] * g.dot(p.position[i]));
        let c = if self.clumps.is_empty() {
            [0.0; 3]
        } else {
            self.clumps.energy_correction(p, g)
        };
        l.kinetic_translational += c[0];
        l.kinetic_rotational += c[1];
        let mut pe = pe + c[2];
        if let Some(m) = self.machines.as_ref() {
            l.kinetic_bodies = m.kinetic_energy();
            l.elastic_ropes = m.rope_energy();
            pe += m.potential_energy(g);
            if l.started {
                l.work_external += m.step_energy.work_external;
                l.dissipated_ropes += m.step_energy.dissipated_ropes;
            }
        }
        l.potential = pe - self.potential_origin;
        l.close();
    }

    /// Advances one time step. On error the state is left readable: positions are those of the
    /// failed step (finite), velocities at the half step; the forces are those of the failed
    /// evaluation, or (an error found in the kick-drift pass, before it) the `m g` that pass
    /// starts them from.
    pub fn step(&mut self) -> Result<(), SimulationError> {
        // the particles may have been moved since the last step (`Travel`)
        self.travel = None;
        if self.serial_scene() {
            crate::team::serially(|| self.step_impl(false))
        } else {
            self.step_impl(false)
        }
    }

    /// Whether the step runs on the calling thread alone: on one thread, or when the scene has
    /// fewer than [`SERIAL_BELOW`] particles. A step of such a scene takes tens of microseconds;
    /// handing its stages (the kick-drift pass, the clump bodies, the walls) to other threads
    /// costs wake-ups and cache traffic of the same order, and a spinning team helper takes a
    /// core (measured: BENCHMARKS.md, "Small scenes"). The bits are the same either way.
    fn serial_scene(&self) -> bool {
        rayon::current_num_threads() < 2 || self.particles.len() < SERIAL_BELOW
    }

    /// Whether a step's closing half kick may be left to the next step's kick-drift pass
    /// (the same arithmetic in the same order, one pass over the arrays fewer): only when
    /// nothing between the two reads the velocities (no energy ledger, no clumps, no machines).
    fn can_defer_kick(&self) -> bool {
        !self.config.track_energy && self.clumps.is_empty() && self.machines.is_none()
    }

    /// Whether the kick-drift pass may start the forces of the step's evaluation (`m g`, zero
    /// torque): only when that evaluation is the fused one ([`crate::fused`]: no energy
    /// ledger) and nothing between the two reads the forces (no machines).
    fn can_start_forces(&self) -> bool {
        !self.config.track_energy && self.machines.is_none()
    }

    /// One step; with `defer` the closing half kick is left in `deferred_kick` for the next
    /// step (only [`World::run`] asks, never for its last step, so the particles seen between
    /// calls are always fully kicked).
    fn step_impl(&mut self, defer: bool) -> Result<(), SimulationError> {
        // a wall pushed onto `walls` directly makes the world unprepared, before the deferred kick
        self.sync_wall_lists();
        let mut pre = std::mem::take(&mut self.deferred_kick);
        if pre != 0.0 && (!self.ready || !self.clumps.is_empty()) {
            VelocityVerlet::kick(&mut self.particles, pre);
            pre = 0.0;
        }
        self.prepare()?;
        let dt = self.dt.unwrap_or(self.config.safety_factor * self.limit);
        let h = 0.5 * dt;
        let rotate = self.config.sphere_orientation;
        // `Some(moved)`: the neighbour-list displacement test done in the drift pass
        let (bad, moved) = if self.config.track_energy && self.config.local_damping.is_some() {
            if pre != 0.0 {
                VelocityVerlet::kick(&mut self.particles, pre);
            }
            self.half_kick(h);
            (
                VelocityVerlet::drift_with(&mut self.particles, dt, rotate),
                None,
            )
        } else if self.clumps.is_empty() {
            let half = 0.5 * self.neighbors.skin();
            let step = KickDrift {
                pre,
                h,
                dt,
                limit_sq: half * half,
                rotate,
            };
            // the displacement test in this pass, unless the travel bound shows the step
            // cannot need it (`Travel`)
            let prior = self.travel.take();
            let last = prior.map_or(0.0, |t| t.last);
            let travel = prior.filter(|t| t.clear(half));
            let n = self.particles.len();
            let reference = match travel {
                Some(_) => None,
                // a list of another length is stale
                None => self
                    .neighbors
                    .reference_positions()
                    .filter(|r| r.len() == n),
            };
            // the fused force evaluation of this step starts from `m g`: set it in this pass
            // (nothing between the two reads the forces)
            let start = self.can_start_forces().then_some(self.config.gravity);
            let cuts = self.blocks.cuts(n);
            let tested = reference.is_some();
            let s = kick_drift_parts(&mut self.particles, step, reference, start, cuts);
            self.forces_started = start.is_some() && s.bad.is_none();
            let moved = match travel {
                // no reference to test against: not built (or of another length), stale
                None if !tested => true,
                None => {
                    self.displacement_tests += 1;
                    if !s.far {
                        self.travel = Some(Travel::tested(s.d2_max, s.x_max, last));
                    }
                    s.far
                }
                Some(t) => {
                    let t = t.drifted(s.v2_max, dt);
                    if t.within(half) {
                        self.travel = Some(t);
                        false
                    } else {
                        // crossed unforeseen: the test in a pass of its own (the next step
                        // tests in its pass)
                        self.displacement_tests += 1;
                        self.travel = Some(Travel::untested(t.last));
                        self.neighbors.needs_rebuild(&self.particles.position)
                    }
                }
            };
            (s.bad, Some(moved))
        } else if self.members_only() {
            // every particle is a clump member: `clump_kick_drift` sets all that the particle
            // pass would write (positions, velocities, orientations, spins), so it is skipped
            (None, None)
        } else {
            // clump members move again in `clump_kick_drift`: test after it
            let p = &mut self.particles;
            let (bad, _) = VelocityVerlet::kick_drift_moved(p, 0.0, h, dt, None, 0.0, rotate);
            (bad, None)
        };
        if let Some(i) = bad {
            return Err(SimulationError::NonFinite {
                step: self.steps,
                particle: self.particles.id[i],
                quantity: "position",
            });
        }
        if !self.clumps.is_empty() {
            self.clump_kick_drift(h, dt)?;
        }
        let mut wall_moved = false;
        for (w, wc) in self.walls.iter_mut().zip(self.wall_contacts.iter_mut()) {
            if w.velocity != D::Vector::ZERO {
                w.advance(dt);
                wc.moved += w.velocity.length() * dt;
                wall_moved |= wc.moved > 0.5 * self.skin;
            }
        }
        if let Some(m) = self.machines.as_mut() {
            m.advance(self.time, dt, &self.particles, self.skin);
        }
        self.time += dt;
        let stale = match moved {
            Some(m) => m,
            None => self.neighbors.needs_rebuild(&self.particles.position),
        };
        if stale {
            self.rebuild_neighbors();
        } else if wall_moved {
            for (w, wc) in self.walls.iter().zip(self.wall_contacts.iter_mut()) {
                if wc.moved > 0.5 * self.skin {
                    wc.rebuild(w, &self.particles, self.skin);
                }
            }
        }
        let stats = self.compute_forces(dt)?;
        if let Some(m) = self.machines.as_mut() {
            let track = self.config.track_energy;
            m.finish(self.time, dt, self.config.gravity, &mut self.walls, track);
        }
        if defer && self.can_defer_kick() {
            self.deferred_kick = h;
        } else {
            self.half_kick(h);
        }
        if !self.clumps.is_empty() {
            self.clump_kick(h);
        }
        self.steps += 1;
        if self.config.track_energy {
            self.update_ledger(&stats);
        }
        if self.load_series.is_some() {
            self.record_step_loads();
        }
        Ok(())
    }

    /// Runs `n` steps, stopping at the first error.
    ///
    /// The loop runs inside the pool (on one of its workers). On more than one thread the
    /// pool's other workers join a team (`src/team.rs`) for the length of the call: they spin
    /// between the parallel stages of a step instead of sleeping, so a stage starts in well
    /// under a microsecond rather than after a wake-up, and meanwhile run any other pending
    /// work of the pool. Results are the same bits on any number of threads.
    pub fn run(&mut self, n: u64) -> Result<(), SimulationError> {
        // the particles may have been moved since the last step (`Travel`)
        self.travel = None;
        let threads = rayon::current_num_threads();
        let steps = |w: &mut Self| {
            for k in 0..n {
                // every step but the last leaves its closing half kick to the next one
                w.step_impl(k + 1 < n)?;
            }
            Ok(())
        };
        if threads < 2 || self.serial_scene() {
            return rayon::scope(|_| crate::team::serially(|| steps(self)));
        }
        if n < 2 {
            return rayon::scope(|_| steps(self));
        }
        let team = crate::team::Team::new(threads);
        rayon::scope(|s| {
            for m in 1..threads {
                let team = &team;
                s.spawn(move |_| team.help(m));
            }
            // stop the helpers even if a step panics
            struct Stop<'a>(&'a crate::team::Team);
            impl Drop for Stop<'_> {
                fn drop(&mut self) {
                    self.0.stop();
                }
            }
            let _stop = Stop(&team);
            crate::team::with_team(&team, || steps(self))
        })
    }

    /// A hash of the dynamic state (positions, velocities, spins, orientations, forces, time),
    /// for determinism tests: FNV-1a over the raw bits in storage order.
    pub fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf29ce484222325;
        let mut eat = |x: f64| {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x100000001b3);
            }
        };
        let p = &self.particles;
        for i in 0..p.len() {
            for v in [p.position[i], p.velocity[i], p.force[i]] {
                for c in 0..D::Vector::COMPONENTS {
                    eat(v.get(c));
                }
            }
            for w in [p.omega[i], p.torque[i]] {
                for c in 0..D::AngVector::COMPONENTS {
                    eat(w.get(c));
                }
            }
        }
        eat(self.time);
        h
    }
}

/// Particles per part of the kick-drift stage, at least.
const KICK_PART: usize = 1024;

/// Particles per chunk of a kick-drift part, which takes its chunks from the last to the first.
/// The force pass before it walked the particles upwards, so its last particles are the ones
/// still in cache, and the kick-drift's last, the first particles, are the ones the next force
/// pass starts with (each particle is updated on its own: the order changes no bit).
const KICK_CHUNK: usize = 512;

/// Steps of the fused path between two [`BlockPlan::rebalance`]s of the force blocks' cuts
/// (about 50 ms of timing at 5k on two threads, enough to average out the scheduler's noise;
/// 50 steps followed it and lost at 5k: BENCHMARKS.md, "Session 20"). A re-cut costs the cut's
/// binary search over the pairs, a fraction of one step.
const REBALANCE_STEPS: u32 = 200;

/// Scenes with fewer particles step on one thread ([`World::serial_scene`]): below it the pair
/// forces, most of a step, are one block of the fused pass (it has two blocks of at least
/// `fused::MIN_BLOCK` from here on), so a second thread could share only the short stages.
const SERIAL_BELOW: usize = 2 * crate::fused::MIN_BLOCK;

/// The kick-drift pass of [`World::step_impl`] in one stage of [`crate::team::for_parts`]:
/// contiguous parts, one per thread (each particle is updated on its own, so the cut does not
/// change the bits). Returns the parts' [`KickDriftSummary`] combined: the first index with a
/// non-finite position, whether some particle is far from its reference (false without one),
/// and the maxima over all particles.
fn kick_drift_parts<D: Dim>(
    p: &mut ParticleSet<D>,
    step: KickDrift,
    reference: Option<&[D::Vector]>,
    start: Option<D::Vector>,
    cuts: Option<&[usize]>,
) -> KickDriftSummary {
    use crate::team::for_parts;
    use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
    let n = p.position.len();
    let reference = reference.filter(|r| r.len() == n);
    // the force blocks' cuts where there are some (`BlockPlan::cuts`), else equal parts; the
    // pass is per particle, so any cut gives the same bits
    let parts = match cuts {
        Some(c) => c.len() - 1,
        None => rayon::current_num_threads()
            .min(n.div_ceil(KICK_PART))
            .max(1),
    };
    let range = |k: usize| match cuts {
        Some(c) => (c[k], c[k + 1]),
        None => (k * n / parts, (k + 1) * n / parts),
    };
    let bad = AtomicUsize::new(usize::MAX);
    let moved = AtomicBool::new(false);
    // the maxima, as the bits of non-negative f64 (ordered as the numbers; a NaN is caught
    // by the finite test)
    let maxima = [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)];
    let ParticleSet {
        position,
        velocity,
        omega,
        orientation,
        force,
        torque,
        inv_mass,
        inv_inertia,
        mass,
        ..
    } = p;
    let (x, v, q, w) = (
        Shared::new(position),
        Shared::new(velocity),
        Shared::new(orientation),
        Shared::new(omega),
    );
    let (f, t) = (Shared::new(force), Shared::new(torque));
    let (im, ii, m) = (&inv_mass[..n], &inv_inertia[..n], &mass[..n]);
    for_parts(parts, &|k| {
        let (lo0, hi0) = range(k);
        // the part's chunks from its last to its first (`KICK_CHUNK`)
        let mut hi = hi0;
        while hi > lo0 {
            let lo = hi.saturating_sub(KICK_CHUNK).max(lo0);
            // SAFETY: the parts are disjoint ranges of the particles, their chunks too
            let arrays = unsafe {
                KickDriftArrays::<D> {
                    position: x.range(lo, hi),
                    velocity: v.range(lo, hi),
                    force: f.range(lo, hi),
                    inv_mass: &im[lo..hi],
                    orientation: q.range(lo, hi),
                    omega: w.range(lo, hi),
                    torque: t.range(lo, hi),
                    inv_inertia: &ii[lo..hi],
                    reset: start.map(|g| (&m[lo..hi], g)),
                }
            };
            let s = step.run_summary(arrays, reference.map(|r| &r[lo..hi]));
            if s.far {
                moved.store(true, Ordering::Relaxed);
            }
            if let Some(b) = s.bad {
                bad.fetch_min(lo + b, Ordering::Relaxed);
            }
            for (m, x) in maxima.iter().zip([s.d2_max, s.x_max, s.v2_max]) {
                m.fetch_max(x.to_bits(), Ordering::Relaxed);
            }
            hi = lo;
        }
    });
    let bad = match bad.into_inner() {
        usize::MAX => None,
        i => Some(i),
    };
    let [d2, x, v2] = maxima.map(|m| f64::from_bits(m.into_inner()));
    KickDriftSummary {
        bad,
        far: moved.into_inner(),
        d2_max: d2,
        x_max: x,
        v2_max: v2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_broadphase::CellOrder;
    use dem_core::{Material, D3};
    use glam::DVec3;

    /// A fixed pseudo-random sequence (xorshift64 from `seed`) mapped to [-0.5, 0.5).
    fn xorshift(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The kick-drift stage (parts cut at `cuts`, each taken in chunks from its last particle
    /// to its first) against one forward pass of [`KickDrift::run`] over all particles: every
    /// array bit for bit, the lowest particle with a non-finite position, and the stale flag.
    /// 1500 particles: chunks that do not divide the parts, two non-finite particles (the lower
    /// one must be named) and one particle past the displacement limit.
    #[test]
    fn kick_drift_parts_match_one_forward_pass() {
        let mat = Material::new("m", 2500.0).unwrap();
        let mut p = ParticleSet::<D3>::new();
        let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
        let n = 1500;
        for _ in 0..n {
            let x = DVec3::new(rnd(), rnd(), rnd());
            let v = DVec3::new(rnd(), rnd(), rnd());
            p.add_ball(x, v, 0.01 + 0.001 * rnd(), &mat, MaterialId(0))
                .unwrap();
        }
        for k in 0..n {
            p.force[k] = DVec3::new(rnd(), rnd(), rnd());
            p.torque[k] = DVec3::new(rnd(), rnd(), rnd()) * 1e-6;
            p.omega[k] = DVec3::new(rnd(), rnd(), rnd());
        }
        p.velocity[1300].y = f64::NAN;
        p.velocity[700].x = f64::INFINITY;
        let mut reference = p.position.clone();
        reference[1100].z += 0.5;
        let step = KickDrift {
            pre: 2e-5,
            h: 2e-5,
            dt: 4e-5,
            limit_sq: 1e-4,
            rotate: false,
        };
        let g = DVec3::new(0.0, 0.0, -9.81);
        let mut want = p.clone();
        let arrays = KickDriftArrays::<D3> {
            position: &mut want.position,
            velocity: &mut want.velocity,
            force: &mut want.force,
            inv_mass: &want.inv_mass,
            orientation: &mut want.orientation,
            omega: &mut want.omega,
            torque: &mut want.torque,
            inv_inertia: &want.inv_inertia,
            reset: Some((&want.mass, g)),
        };
        let (want_bad, want_far) = step.run(arrays, Some(&reference));
        assert_eq!(want_bad, Some(700));
        assert!(want_far);
        let cut = [0, 800, 1500];
        for cuts in [None, Some(&cut[..])] {
            let mut got = p.clone();
            let s = kick_drift_parts(&mut got, step, Some(&reference), Some(g), cuts);
            assert_eq!((s.bad, s.far), (want_bad, want_far), "cuts {cuts:?}");
            let bits = |v: &[DVec3]| -> Vec<[u64; 3]> {
                v.iter()
                    .map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
                    .collect()
            };
            for (name, a, b) in [
                ("position", &got.position, &want.position),
                ("velocity", &got.velocity, &want.velocity),
                ("force", &got.force, &want.force),
                ("omega", &got.omega, &want.omega),
                ("torque", &got.torque, &want.torque),
            ] {
                let (a, b) = (bits(a), bits(b));
                let first = (0..n).find(|&k| a[k] != b[k]);
                assert_eq!(first, None, "{name} differs, cuts {cuts:?}");
            }
        }
        // all finite and none past the limit (a non-finite position counts as far): not stale
        let mut q = p.clone();
        q.velocity[1300].y = 0.0;
        q.velocity[700].x = 0.0;
        let reference = q.position.clone();
        let mut r = q.clone();
        let s = kick_drift_parts(&mut q, step, Some(&reference), Some(g), Some(&cut));
        assert_eq!((s.bad, s.far), (None, false));
        // the maxima over all parts: the squared displacements and position components with
        // a reference, the squared drift speeds without
        let d2 = (0..n).map(|k| (q.position[k] - reference[k]).length_squared());
        let x = q.position.iter().map(|x| x.abs().max_element());
        let v2 = q.velocity.iter().map(|v| v.length_squared());
        let max = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0, f64::max);
        assert_eq!(
            (s.d2_max, s.x_max, s.v2_max),
            (max(&mut { d2 }), max(&mut { x }), 0.0)
        );
        let s = kick_drift_parts(&mut r, step, None, Some(g), Some(&cut));
        assert_eq!((s.bad, s.far, s.d2_max, s.x_max), (None, false, 0.0, 0.0));
        assert_eq!(s.v2_max, max(&mut { v2 }));
    }

    /// A box of 4 mm spheres thrown about under gravity (the benchmark's law and walls, 1728
    /// spheres on a lattice with random velocity components up to 0.6 m/s): the neighbour list
    /// is rebuilt every few dozen steps.
    fn tumbling_bed() -> World<D3, dem_contact::LinearSpringDashpot> {
        let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15);
        let mut bed = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                for k in 0..12 {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * 0.0043 + 0.0025;
                    bed.push((x, 0.002 * (1.0 + 0.05 * rnd())));
                }
            }
        }
        let mut w = crate::bench_scene::settled_bed_world(&bed, 0.06, 0.06).unwrap();
        for v in w.particles.velocity.iter_mut() {
            *v = DVec3::new(rnd(), rnd(), rnd()) * 1.2;
        }
        w
    }

    /// Within one `run`, steps skip the displacement test while the travel bound allows
    /// (`Travel`): the rebuilds must fall on the same steps as with a test every step (single
    /// `step` calls, which test every step), so the same bits, and most steps must not test.
    #[test]
    fn travel_bound_gives_the_same_steps_and_bits() {
        let steps = 600;
        let mut a = tumbling_bed();
        let mut b = tumbling_bed();
        a.run(steps).unwrap();
        for _ in 0..steps {
            b.step().unwrap();
        }
        assert_eq!(
            b.displacement_tests(),
            steps,
            "single steps test every step"
        );
        assert!(
            b.neighbor_rebuilds() > 5,
            "{} rebuilds",
            b.neighbor_rebuilds()
        );
        assert_eq!(a.neighbor_rebuilds(), b.neighbor_rebuilds());
        assert_eq!(a.state_hash(), b.state_hash());
        // the bed moves fast: the tests run in the last few steps before each rebuild
        let tests = a.displacement_tests();
        assert!(tests < steps / 2, "{tests} tests in {steps} steps");
    }

    /// The travel bound is an upper bound: after every step of a run it is at least the
    /// largest distance of a particle from its position at the last neighbour build.
    #[test]
    fn travel_bound_bounds_every_displacement() {
        let mut w = tumbling_bed();
        w.prepare().unwrap();
        let mut bounded = 0;
        for _ in 0..400 {
            w.step_impl(false).unwrap();
            let Some(t) = w.travel else { continue };
            let Some(r) = w.neighbors.reference_positions() else {
                continue;
            };
            let far = (0..w.particles.len())
                .map(|k| (w.particles.position[k] - r[k]).length())
                .fold(0.0, f64::max);
            assert!(
                t.bound >= far,
                "step {}: bound {} < {far}",
                w.steps,
                t.bound
            );
            // not loose by more than the fastest particle's lead
            if t.bound.is_finite() {
                bounded += 1;
                assert!(t.bound < 0.5 * w.skin, "{} past half the skin", t.bound);
            }
        }
        assert!(bounded > 300, "{bounded} steps bounded");
    }

    /// The storage order is a relabelling: the bed stored in slabs, in Morton order and as
    /// added gives the same motion by id, to the rounding of sums taken in another order (the
    /// orders do differ: the slab and Morton runs differ in their low bits), through the
    /// neighbour rebuilds of a tumbling bed.
    #[test]
    fn cell_orders_relabel_the_same_physics() {
        let steps = 150;
        let run = |sort: bool, order: CellOrder| {
            let mut w = tumbling_bed();
            w.config.spatial_sort = sort;
            w.config.cell_order = order;
            w.run(steps).unwrap();
            assert!(
                w.neighbor_rebuilds() >= 3,
                "{} rebuilds",
                w.neighbor_rebuilds()
            );
            let mut by_id: Vec<_> = (0..w.particles.len())
                .map(|k| {
                    (
                        w.particles.id[k],
                        w.particles.position[k],
                        w.particles.omega[k],
                    )
                })
                .collect();
            by_id.sort_unstable_by_key(|e| e.0);
            let moved = (0..w.particles.len()).any(|k| w.particles.id[k].0 as usize != k);
            (by_id, moved)
        };
        let (slabs, moved_s) = run(true, CellOrder::Slabs);
        let (morton, moved_m) = run(true, CellOrder::Morton);
        let (added, moved_a) = run(false, CellOrder::Slabs);
        assert!(
            moved_s && moved_m && !moved_a,
            "storage reordered only when asked"
        );
        let mut differ = false;
        for other in [&morton, &added] {
            for (a, b) in slabs.iter().zip(other.iter()) {
                assert_eq!(a.0, b.0);
                // measured: at most 1.7e-18 m and 1.3e-13 rad/s apart (rounding, grown
                // through the contacts), against positions of ~0.05 m;
                // a particle given another's state would be millimetres off
                for (what, x, y, tol) in [("position", a.1, b.1, 1e-12), ("spin", a.2, b.2, 1e-8)] {
                    assert!((x - y).length() < tol, "{:?}: {what} {x} vs {y}", a.0);
                }
                differ |= std::ptr::eq(other, &morton) && (a.1 != b.1 || a.2 != b.2);
            }
        }
        assert!(differ, "slabs and Morton should sum in different orders");
    }
}
