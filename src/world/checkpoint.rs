//! Checkpoint and restart: the dynamic state of a [`World`], saved and restored so that the
//! resumed run continues with the same bits as the uninterrupted one.
//!
//! The state holds what the next steps read: particles, walls, time and step count, the time
//! step and its limit, the neighbour list as built (pairs and the positions it was built at, so
//! rebuilds happen at the same steps), every contact history, the wall candidate lists, the
//! local-damping forces of the last evaluation (the energy ledger books their work in the next
//! kick), and the ledger. The *scene* (contact law, materials, configuration, parameter
//! overrides) is not in it: the program rebuilds the scene as it did the first time and then
//! restores the state into it, and [`World::restore`] checks that the two agree in particle
//! materials and wall count.
//!
//! Files are written to a temporary name in the same directory and renamed into place, so a
//! run killed mid-write leaves the previous checkpoint intact.

use super::World;
use crate::kernels::WallContacts;
use crate::machines::{Body, Servo};
use crate::{ClumpSet, EnergyLedger, SimulationError};
use dem_broadphase::{NeighborList, NeighborState};
use dem_contact::ContactLaw;
use dem_core::{Dim, ParticleId, ParticleSet};
use dem_walls::Wall;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the checkpoint layout; a file of another version is refused. 2: bodies carry
/// their principal axes and resultant, ropes their stretch, the ledger the body and rope terms.
pub const CHECKPOINT_VERSION: u32 = 2;

/// Candidate particles of one wall with their contact histories (by global id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct WallContactState<H: Serialize + for<'a> Deserialize<'a>> {
    /// Local indices of the candidates.
    pub particles: Vec<u32>,
    /// Their global ids.
    pub ids: Vec<ParticleId>,
    /// Their contact histories.
    pub history: Vec<H>,
    /// Wall displacement since the candidates were built, m.
    pub moved: f64,
}

/// The moving state of one mesh wall (its geometry, material and schedule are scene).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct MeshWallState<D: Dim, H: Serialize + for<'a> Deserialize<'a>> {
    /// Reference point, m.
    pub position: D::Vector,
    /// Orientation (local to world).
    pub orientation: D::Rotation,
    /// Velocity, m/s.
    pub velocity: D::Vector,
    /// Angular velocity, rad/s.
    pub omega: D::AngVector,
    /// Load of the particles in the last step, N.
    pub force: D::Vector,
    /// Torque of that load, N m.
    pub torque: D::AngVector,
    /// Contacts in the last step.
    pub contacts: usize,
    /// Contact histories by (particle id, region key).
    pub history: Vec<(ParticleId, u32, H)>,
    /// Displacement bound since the candidates were built, m.
    pub moved: f64,
}

/// Mesh walls, bodies (with ropes and recorded series) and servos.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct MachinesState<D: Dim, H: Serialize + for<'a> Deserialize<'a>> {
    /// Each mesh wall's motion and contacts.
    pub meshes: Vec<MeshWallState<D, H>>,
    /// The bodies.
    pub bodies: Vec<Body<D>>,
    /// The servos (with their measured-force memory).
    pub servos: Vec<Servo<D>>,
}

/// The dynamic state of a [`World`] (see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct WorldState<D: Dim, H: Serialize + for<'a> Deserialize<'a>> {
    /// [`CHECKPOINT_VERSION`] of the writer.
    pub version: u32,
    /// Spatial dimension of the writer (2 or 3).
    pub dim: usize,
    /// The particles.
    pub particles: ParticleSet<D>,
    /// The walls.
    pub walls: Vec<Wall<D>>,
    /// The time step set by the user, s.
    pub dt: Option<f64>,
    /// Stable limit in use, s.
    pub limit: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list skin, m.
    pub skin: f64,
    /// The neighbour list as built.
    pub neighbors: NeighborState<D>,
    /// Contact history of every pair of the list, in list order.
    pub contact_history: Vec<H>,
    /// Candidates and histories of each wall.
    pub wall_contacts: Vec<WallContactState<H>>,
    /// Local-damping forces and torques of the last evaluation (empty unless tracked).
    pub damp_force: Vec<D::Vector>,
    /// See `damp_force`.
    pub damp_torque: Vec<D::AngVector>,
    /// The energy ledger.
    pub ledger: EnergyLedger,
    /// Potential energy at the start, J.
    pub potential_origin: f64,
    /// The wall work booked by the last force evaluation, J (the ledger's trapezoid).
    pub ledger_wall_work: f64,
    /// Touching particle pairs at the last evaluation.
    pub touching_pairs: usize,
    /// Touching wall contacts at the last evaluation.
    pub touching_wall: usize,
    /// Particles whose forces had been evaluated.
    pub prepared_count: usize,
    /// The clumps (rigid bodies of member particles).
    pub clumps: ClumpSet<D>,
    /// Mesh walls, bodies and servos, if the scene has any.
    pub machines: Option<MachinesState<D, H>>,
}

impl<D: Dim, L: ContactLaw<D>> World<D, L> {
    /// The dynamic state, for a checkpoint. Prepares the world first (so a checkpoint taken
    /// before the first step holds evaluated forces).
    pub fn state(&mut self) -> Result<WorldState<D, L::History>, SimulationError> {
        self.prepare()?;
        Ok(WorldState {
            version: CHECKPOINT_VERSION,
            dim: D::N,
            particles: self.particles.clone(),
            walls: self.walls.clone(),
            dt: self.dt,
            limit: self.limit,
            time: self.time,
            steps: self.steps,
            skin: self.skin,
            neighbors: self.neighbors.state(),
            contact_history: self.contacts.history().to_vec(),
            wall_contacts: self
                .wall_contacts
                .iter()
                .map(|w| WallContactState {
                    particles: w.particles.clone(),
                    ids: w.ids.clone(),
                    history: w.history.clone(),
                    moved: w.moved,
                })
                .collect(),
            damp_force: self.damp_force.clone(),
            damp_torque: self.damp_torque.clone(),
            ledger: self.ledger,
            potential_origin: self.potential_origin,
            ledger_wall_work: self.ledger_prev.wall_work,
            touching_pairs: self.touching_pairs,
            touching_wall: self.touching_wall,
            prepared_count: self.prepared_count,
            clumps: self.clumps.clone(),
            machines: self.machines.as_ref().map(|m| MachinesState {
                meshes: m
                    .meshes
                    .iter()
                    .zip(&m.contacts)
                    .map(|(w, c)| MeshWallState {
                        position: w.position(),
                        orientation: w.orientation(),
                        velocity: w.velocity,
                        omega: w.omega,
                        force: w.force,
                        torque: w.torque,
                        contacts: w.contacts,
                        history: c.history.clone(),
                        moved: c.moved,
                    })
                    .collect(),
                bodies: m.bodies.clone(),
                servos: m.servos.clone(),
            }),
        })
    }

    /// Replaces the dynamic state by `state`. The world must hold the same scene (law,
    /// materials, configuration, overrides, and as many walls); the step after this one gives
    /// the same bits as the step after [`World::state`] did.
    pub fn restore(&mut self, state: WorldState<D, L::History>) -> Result<(), SimulationError> {
        let bad = |why: String| Err(SimulationError::BadCheckpoint(why));
        if state.version != CHECKPOINT_VERSION {
            return bad(format!(
                "layout version {} (this build reads {CHECKPOINT_VERSION})",
                state.version
            ));
        }
        if state.dim != D::N {
            return bad(format!("a {}D state for a {}D world", state.dim, D::N));
        }
        if state.walls.len() != self.walls.len() || state.wall_contacts.len() != state.walls.len() {
            return bad(format!(
                "{} walls saved, the scene has {}",
                state.walls.len(),
                self.walls.len()
            ));
        }
        let n = state.particles.len();
        let n_mat = self.materials.len();
        if let Some(i) = (0..n).find(|&i| state.particles.material[i].0 as usize >= n_mat) {
            return bad(format!(
                "particle {i} has material {} but the scene has {n_mat} materials",
                state.particles.material[i].0
            ));
        }
        for (w, c) in state.wall_contacts.iter().enumerate() {
            if c.particles.len() != c.ids.len()
                || c.history.len() != c.ids.len()
                || c.particles.iter().any(|&i| i as usize >= n)
            {
                return bad(format!("wall {w} candidate list is inconsistent"));
            }
        }
        match (&state.machines, &self.machines) {
            (None, None) => {}
            (Some(s), Some(m))
                if s.meshes.len() == m.meshes.len()
                    && s.bodies.len() == m.bodies.len()
                    && s.servos.len() == m.servos.len() => {}
            _ => {
                return bad(String::from(
                    "the saved mesh walls, bodies or servos do not match the scene's",
                ))
            }
        }
        if state.clumps.len() != self.clumps.len() && !self.clumps.is_empty() {
            return bad(format!(
                "{} clumps saved, the scene has {}",
                state.clumps.len(),
                self.clumps.len()
            ));
        }
        let neighbors = NeighborList::from_state(state.neighbors)?;
        self.contacts.restore(
            neighbors.pairs(),
            &state.particles.id,
            state.contact_history,
        )?;
        self.neighbors = neighbors;
        self.particles = state.particles;
        self.walls = state.walls;
        self.wall_contacts = state
            .wall_contacts
            .into_iter()
            .map(|w| {
                let mut c = WallContacts {
                    particles: w.particles,
                    ids: w.ids,
                    history: w.history,
                    moved: w.moved,
                    by_local: Vec::new(),
                };
                c.index_locals();
                c
            })
            .collect();
        self.dt = state.dt;
        self.limit = state.limit;
        self.time = state.time;
        self.steps = state.steps;
        self.skin = state.skin;
        self.damp_force = state.damp_force;
        self.damp_torque = state.damp_torque;
        self.ledger = state.ledger;
        self.potential_origin = state.potential_origin;
        self.ledger_prev = crate::kernels::ContactStats {
            wall_work: state.ledger_wall_work,
            ..Default::default()
        };
        self.touching_pairs = state.touching_pairs;
        self.touching_wall = state.touching_wall;
        self.prepared_count = state.prepared_count;
        self.clumps = state.clumps;
        if let (Some(saved), Some(m)) = (state.machines, self.machines.as_mut()) {
            for ((w, c), s) in m
                .meshes
                .iter_mut()
                .zip(m.contacts.iter_mut())
                .zip(saved.meshes)
            {
                w.set_pose(s.position, s.orientation);
                w.velocity = s.velocity;
                w.omega = s.omega;
                w.force = s.force;
                w.torque = s.torque;
                w.contacts = s.contacts;
                // candidates are rebuilt from the current positions: a superset of the touching
                // triangles, as at any rebuild, so the contacts found are the same
                c.rebuild(w, &self.particles, state.skin);
                c.history = s.history;
                c.moved = s.moved;
            }
            m.bodies = saved.bodies;
            m.servos = saved.servos;
        }
        self.resolve_params()?;
        self.size_buffers();
        self.ready = true;
        Ok(())
    }

    /// Writes [`World::state`] to `path` (binary, postcard), through a temporary file renamed
    /// into place.
    pub fn save_checkpoint(&mut self, path: &Path) -> Result<(), SimulationError> {
        let state = self.state()?;
        let bytes = postcard::to_stdvec(&state)
            .map_err(|e| SimulationError::BadCheckpoint(format!("encoding: {e}")))?;
        write_atomically(path, &bytes)
    }

    /// Reads a checkpoint written by [`World::save_checkpoint`] and restores it.
    pub fn load_checkpoint(&mut self, path: &Path) -> Result<(), SimulationError> {
        let bytes = std::fs::read(path).map_err(|e| SimulationError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let state: WorldState<D, L::History> = postcard::from_bytes(&bytes).map_err(|e| {
            SimulationError::BadCheckpoint(format!("{}: not a checkpoint ({e})", path.display()))
        })?;
        self.restore(state)
    }
}

/// Writes `bytes` to `path` through `path.tmp` and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SimulationError> {
    let io = |e: std::io::Error| SimulationError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}
