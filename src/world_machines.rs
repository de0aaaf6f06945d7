//! The [`World`] API of mesh walls, bodies, servos and measurements (the state lives in
//! `machines`; this file only adds methods).

use crate::machines::{Body, Machines, Servo, WallRef};
use crate::mesh_kernel::MeshContacts;
use crate::{SimulationError, World};
use dem_contact::ContactLaw;
use dem_core::{Dim, MaterialId, ParticleId, VecOps};
use dem_walls::MeshWall;

impl<D: Dim, L: ContactLaw<D>> World<D, L> {
    fn machines_mut(&mut self) -> &mut Machines<D, L> {
        self.ready = false;
        self.machines.get_or_insert_with(Default::default)
    }

    /// Adds a mesh wall (its material must be in the table). Returns its index, for
    /// [`WallRef::Mesh`].
    pub fn add_mesh_wall(&mut self, wall: MeshWall<D>) -> Result<usize, SimulationError> {
        self.materials.get(wall.material)?;
        let m = self.machines_mut();
        m.meshes.push(wall);
        m.contacts.push(MeshContacts::default());
        m.carried.push(false);
        Ok(m.meshes.len() - 1)
    }

    /// The mesh walls.
    pub fn mesh_walls(&self) -> &[MeshWall<D>] {
        self.machines.as_ref().map_or(&[], |m| &m.meshes)
    }

    /// Mesh wall `i`, to change its motion between steps.
    pub fn mesh_wall_mut(&mut self, i: usize) -> Option<&mut MeshWall<D>> {
        self.machines.as_mut().and_then(|m| m.meshes.get_mut(i))
    }

    /// Adds a rigid body and attaches the mesh walls `walls` to it (each keeps its world
    /// placement; from now on it moves with the body). Returns the body's index.
    pub fn add_body(&mut self, body: Body<D>, walls: &[usize]) -> Result<usize, SimulationError> {
        let m = self.machines_mut();
        let n = m.meshes.len();
        if let Some(&bad) = walls.iter().find(|&&w| w >= n || m.carried[w]) {
            return Err(SimulationError::Core(
                dem_core::CoreError::InvalidParameter {
                    field: "body wall index",
                    value: bad as f64,
                    requirement: "must be an existing mesh wall not already carried by a body",
                },
            ));
        }
        let mut body = body;
        body.walls.clear();
        m.bodies.push(body);
        let b = m.bodies.len() - 1;
        for &w in walls {
            m.attach(b, w)?;
        }
        Ok(b)
    }

    /// The bodies.
    pub fn bodies(&self) -> &[Body<D>] {
        self.machines.as_ref().map_or(&[], |m| &m.bodies)
    }

    /// Body `i`, to change its constraints, forces or ropes between steps.
    pub fn body_mut(&mut self, i: usize) -> Option<&mut Body<D>> {
        self.machines.as_mut().and_then(|m| m.bodies.get_mut(i))
    }

    /// Adds a servo over walls that exist. Returns its index.
    pub fn add_servo(&mut self, servo: Servo<D>) -> Result<usize, SimulationError> {
        let n_plain = self.walls.len();
        let n_mesh = self.mesh_walls().len();
        for w in &servo.walls {
            let ok = match *w {
                WallRef::Plain(i) => i < n_plain,
                WallRef::Mesh(i) => i < n_mesh,
            };
            if !ok {
                return Err(SimulationError::Core(
                    dem_core::CoreError::InvalidParameter {
                        field: "servo wall index",
                        value: match *w {
                            WallRef::Plain(i) | WallRef::Mesh(i) => i as f64,
                        },
                        requirement: "must name an existing wall",
                    },
                ));
            }
        }
        let m = self.machines_mut();
        m.servos.push(servo);
        Ok(m.servos.len() - 1)
    }

    /// The servos (with their last measured force).
    pub fn servos(&self) -> &[Servo<D>] {
        self.machines.as_ref().map_or(&[], |m| &m.servos)
    }

    /// Mass (kg) inside the box `[lo, hi]` (m, closed) of body `body`'s given frame (relative to
    /// its centre of mass; the principal axes unless the inertia was given as a tensor): the
    /// payload of a bucket (Figure 25). A free particle counts when its centre is inside, a clump
    /// when its centre of mass is (its members, which each carry the clump's whole mass, are not
    /// summed). 0 for a body that does not exist.
    pub fn mass_in_body_box(&self, body: usize, lo: D::Vector, hi: D::Vector) -> f64 {
        let Some(b) = self.bodies().get(body) else {
            return 0.0;
        };
        let frame = MeshWall::<D>::frame(b.state.position, b.state.orientation);
        let (lo, hi) = (D::to_3d(lo), D::to_3d(hi));
        let inside = |x: D::Vector| {
            let x = b.to_given(frame.to_local(x));
            (0..D::N).all(|k| x[k] >= lo[k] && x[k] <= hi[k])
        };
        let clumps: f64 = self
            .clumps()
            .bodies()
            .iter()
            .filter(|c| inside(c.position))
            .map(|c| c.mass)
            .sum();
        let p = &self.particles;
        let free: f64 = (0..p.len())
            .filter(|&i| p.body[i] == dem_core::NO_BODY && inside(p.position[i]))
            .map(|i| p.mass[i])
            .sum();
        clumps + free
    }

    pub(crate) fn resolve_machine_params(&mut self) -> Result<(), SimulationError> {
        let frac = self.config().expected_overlap_fraction;
        let Some(m) = self.machines.as_mut() else {
            return Ok(());
        };
        let mats = self.materials.materials();
        let mut all = Vec::with_capacity(m.meshes.len());
        for w in &m.meshes {
            let mut row = Vec::with_capacity(mats.len());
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
            all.push(row);
        }
        m.params = all;
        // the servos' default gain: the law's stiffness at the mean particle radius
        let p = &self.particles;
        if !p.is_empty() {
            let r = p.radius.iter().sum::<f64>() / p.len() as f64;
            let mat = p.material[0].0 as usize;
            for s in &mut m.servos {
                let k = s.walls.first().map_or(0.0, |w| {
                    let prm = match *w {
                        WallRef::Plain(i) => self.wall_params.get(i).and_then(|r| r.get(mat)),
                        WallRef::Mesh(i) => m.params.get(i).and_then(|r| r.get(mat)),
                    };
                    prm.map_or(0.0, |prm| self.law.max_stiffness(prm, r, frac * r))
                });
                s.stiffness = k;
            }
        }
        Ok(())
    }
}

/// The particle displacement ratio of Coetzee & Els (2009), section 5.2: reset the particle
/// displacements, move the bucket on, divide each particle's displacement by the bucket's.
/// Serializable, so that a program's checkpoint can hold a ratio whose reset has been taken.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct DisplacementRatio<D: Dim> {
    start: Vec<(ParticleId, D::Vector)>,
    reference: D::Vector,
}

impl<D: Dim> DisplacementRatio<D> {
    /// Resets: remembers every particle's position and the bucket's reference point `reference`.
    pub fn reset<L: ContactLaw<D>>(world: &World<D, L>, reference: D::Vector) -> Self {
        let p = &world.particles;
        let mut start: Vec<_> = (0..p.len()).map(|i| (p.id[i], p.position[i])).collect();
        start.sort_unstable_by_key(|e| e.0);
        Self { start, reference }
    }

    /// `(id, |particle displacement| / |bucket displacement|)` for every particle present at
    /// the reset, in id order; empty while the bucket has not moved.
    pub fn ratios<L: ContactLaw<D>>(
        &self,
        world: &World<D, L>,
        reference: D::Vector,
    ) -> Vec<(ParticleId, f64)> {
        let db = (reference - self.reference).length();
        if db == 0.0 {
            return Vec::new();
        }
        let p = &world.particles;
        let mut now: Vec<_> = (0..p.len()).map(|i| (p.id[i], p.position[i])).collect();
        now.sort_unstable_by_key(|e| e.0);
        let mut out = Vec::with_capacity(self.start.len());
        let mut j = 0;
        for &(id, x0) in &self.start {
            while j < now.len() && now[j].0 < id {
                j += 1;
            }
            if j < now.len() && now[j].0 == id {
                out.push((id, (now[j].1 - x0).length() / db));
            }
        }
        out
    }
}
