//! Structure-of-arrays particle storage.

use crate::validate::{check_positive, check_vector};
use crate::{CoreError, Dim, Material, MaterialId, Rotation, VecOps};
use serde::{Deserialize, Serialize};

/// A particle's global id: unique in the scene, never reused, unchanged when the storage is
/// reordered (and, under domain decomposition, when the particle moves to another rank).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ParticleId(pub u64);

/// `body[i] == NO_BODY` for a free particle that is not a clump member.
pub const NO_BODY: u32 = u32::MAX;

/// Spheres (3D) or discs (2D), one entry per particle in each array.
///
/// Arrays are public so the hot loops of the other crates read them without indirection; keep
/// them the same length (use [`ParticleSet::add_ball`] and [`ParticleSet::permute`]).
///
/// Sign conventions: `force` and `torque` are what acts *on* the particle; spins are
/// counter-clockwise positive (2D: about +z).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ParticleSet<D: Dim> {
    /// Out-of-plane depth of every disc, m (2D only; 1 in 3D, unused). Sets disc mass and inertia.
    pub depth: f64,
    /// Global ids.
    pub id: Vec<ParticleId>,
    /// Centre positions, m.
    pub position: Vec<D::Vector>,
    /// Centre velocities, m/s.
    pub velocity: Vec<D::Vector>,
    /// Angular velocities, rad/s.
    pub omega: Vec<D::AngVector>,
    /// Orientations (body to world).
    pub orientation: Vec<D::Rotation>,
    /// Resultant force on each particle, N (rebuilt every step).
    pub force: Vec<D::Vector>,
    /// Resultant torque about each centre, N m (rebuilt every step).
    pub torque: Vec<D::AngVector>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
    /// 1/mass, 1/kg; 0 for a particle held fixed.
    pub inv_mass: Vec<f64>,
    /// Centroidal moment of inertia, kg m^2 (scalar: balls are isotropic).
    pub inertia: Vec<f64>,
    /// 1/inertia; 0 for a particle whose rotation is held fixed.
    pub inv_inertia: Vec<f64>,
    /// Material of each particle.
    pub material: Vec<MaterialId>,
    /// Clump (rigid body) each particle belongs to, or [`NO_BODY`].
    pub body: Vec<u32>,
    next_id: u64,
}

impl<D: Dim> Default for ParticleSet<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<D: Dim> ParticleSet<D> {
    /// An empty set with depth 1 m.
    pub fn new() -> Self {
        Self {
            depth: 1.0,
            id: Vec::new(),
            position: Vec::new(),
            velocity: Vec::new(),
            omega: Vec::new(),
            orientation: Vec::new(),
            force: Vec::new(),
            torque: Vec::new(),
            radius: Vec::new(),
            mass: Vec::new(),
            inv_mass: Vec::new(),
            inertia: Vec::new(),
            inv_inertia: Vec::new(),
            material: Vec::new(),
            body: Vec::new(),
            next_id: 0,
        }
    }

    /// An empty set whose discs have out-of-plane depth `depth` (m, > 0). In 3D the depth is
    /// stored but not used.
    pub fn with_depth(depth: f64) -> Result<Self, CoreError> {
        let mut s = Self::new();
        s.depth = check_positive("depth", depth)?;
        Ok(s)
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a solid ball of `material` (its density sets the mass) with id [`ParticleSet::next_id`],
    /// at rest in rotation. Returns its index.
    pub fn add_ball(
        &mut self,
        position: D::Vector,
        velocity: D::Vector,
        radius: f64,
        material: &Material,
        material_id: MaterialId,
    ) -> Result<usize, CoreError> {
        let id = ParticleId(self.next_id);
        self.add_ball_with_id(
            id,
            position,
            velocity,
            radius,
            material.density,
            material_id,
        )
    }

    /// Adds a ball with an explicit global id and density (kg/m^3), e.g. a particle arriving from
    /// another domain. Later automatic ids continue above the largest id seen.
    pub fn add_ball_with_id(
        &mut self,
        id: ParticleId,
        position: D::Vector,
        velocity: D::Vector,
        radius: f64,
        density: f64,
        material_id: MaterialId,
    ) -> Result<usize, CoreError> {
        check_vector("position", position)?;
        check_vector("velocity", velocity)?;
        check_positive("radius", radius)?;
        check_positive("density", density)?;
        let mass = density * D::ball_volume(radius, self.depth);
        let inertia = D::BALL_INERTIA_FACTOR * mass * radius * radius;
        check_positive("mass", mass)?;
        check_positive("inertia", inertia)?;
        self.id.push(id);
        self.next_id = self.next_id.max(id.0 + 1);
        self.position.push(position);
        self.velocity.push(velocity);
        self.omega.push(D::AngVector::ZERO);
        self.orientation.push(D::Rotation::IDENTITY);
        self.force.push(D::Vector::ZERO);
        self.torque.push(D::AngVector::ZERO);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.inertia.push(inertia);
        self.inv_inertia.push(1.0 / inertia);
        self.material.push(material_id);
        self.body.push(NO_BODY);
        Ok(self.len() - 1)
    }

    /// The id the next [`ParticleSet::add_ball`] will use.
    pub fn next_id(&self) -> ParticleId {
        ParticleId(self.next_id)
    }

    /// Holds particle `i` fixed in translation and rotation (infinite mass and inertia).
    pub fn fix(&mut self, i: usize) {
        self.inv_mass[i] = 0.0;
        self.inv_inertia[i] = 0.0;
        self.velocity[i] = D::Vector::ZERO;
        self.omega[i] = D::AngVector::ZERO;
    }

    /// Sets every force and torque to zero.
    pub fn clear_forces(&mut self) {
        self.force.fill(D::Vector::ZERO);
        self.torque.fill(D::AngVector::ZERO);
    }

    /// Reorders the storage: new index `k` holds old particle `order[k]`. `order` must be a
    /// permutation of `0..len()` (a programming error otherwise, checked by an assertion).
    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(order.len(), self.len(), "permutation length");
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let nv: Vec<T> = order.iter().map(|&k| v[k as usize]).collect();
            *v = nv;
        }
        apply(&mut self.id, order);
        apply(&mut self.position, order);
        apply(&mut self.velocity, order);
        apply(&mut self.omega, order);
        apply(&mut self.orientation, order);
        apply(&mut self.force, order);
        apply(&mut self.torque, order);
        apply(&mut self.radius, order);
        apply(&mut self.mass, order);
        apply(&mut self.inv_mass, order);
        apply(&mut self.inertia, order);
        apply(&mut self.inv_inertia, order);
        apply(&mut self.material, order);
        apply(&mut self.body, order);
    }

    /// Removes every particle `i` with `keep[i] == false`, keeping the order of the others.
    /// Global ids are not reused: [`ParticleSet::next_id`] is unchanged, so a later particle
    /// never takes a removed one's id. `body` entries are copied as they are (a caller that
    /// removes clump members renumbers them). Returns the number removed. `keep` must have
    /// [`ParticleSet::len`] entries (a programming error otherwise, checked by an assertion).
    pub fn retain(&mut self, keep: &[bool]) -> usize {
        assert_eq!(keep.len(), self.len(), "retain mask length");
        fn apply<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        let before = self.len();
        apply(&mut self.id, keep);
        apply(&mut self.position, keep);
        apply(&mut self.velocity, keep);
        apply(&mut self.omega, keep);
        apply(&mut self.orientation, keep);
        apply(&mut self.force, keep);
        apply(&mut self.torque, keep);
        apply(&mut self.radius, keep);
        apply(&mut self.mass, keep);
        apply(&mut self.inv_mass, keep);
        apply(&mut self.inertia, keep);
        apply(&mut self.inv_inertia, keep);
        apply(&mut self.material, keep);
        apply(&mut self.body, keep);
        before - self.len()
    }

    /// Translational kinetic energy, J.
    pub fn kinetic_energy_translational(&self) -> f64 {
        self.mass
            .iter()
            .zip(&self.velocity)
            .map(|(m, v)| 0.5 * m * v.length_squared())
            .sum()
    }

    /// Rotational kinetic energy, J.
    pub fn kinetic_energy_rotational(&self) -> f64 {
        self.inertia
            .iter()
            .zip(&self.omega)
            .map(|(i, w)| 0.5 * i * w.length_squared())
            .sum()
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Largest radius, m (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{D2, D3};
    use glam::{DVec2, DVec3};

    #[test]
    fn add_rejects_bad_input_by_name() {
        let m = Material::new("m", 1000.0).unwrap();
        let mut s = ParticleSet::<D3>::new();
        let e = s
            .add_ball(DVec3::ZERO, DVec3::ZERO, -0.1, &m, MaterialId(0))
            .unwrap_err();
        assert!(e.to_string().contains("radius = -0.1"), "{e}");
        let e = s
            .add_ball(
                DVec3::new(f64::NAN, 0.0, 0.0),
                DVec3::ZERO,
                0.1,
                &m,
                MaterialId(0),
            )
            .unwrap_err();
        assert!(e.to_string().contains("position"), "{e}");
        assert!(s.is_empty());
        assert!(ParticleSet::<D2>::with_depth(0.0).is_err());
    }

    #[test]
    fn permute_keeps_ids_with_their_data() {
        let m = Material::new("m", 1000.0).unwrap();
        let mut s = ParticleSet::<D2>::with_depth(0.5).unwrap();
        for k in 0..4 {
            s.add_ball(
                DVec2::new(k as f64, 0.0),
                DVec2::ZERO,
                0.1 + k as f64 * 0.01,
                &m,
                MaterialId(0),
            )
            .unwrap();
        }
        s.permute(&[3, 1, 0, 2]);
        assert_eq!(s.id[0], ParticleId(3));
        assert_eq!(s.position[0].x, 3.0);
        assert!((s.radius[0] - 0.13).abs() < 1e-15);
        // disc inertia 1/2 m r^2
        assert!((s.inertia[0] - 0.5 * s.mass[0] * 0.13 * 0.13).abs() < 1e-18);
        assert_eq!(s.next_id(), ParticleId(4));
    }

    /// Removing particles 1 and 3 of five keeps the others in order with their ids (0, 2, 4) and
    /// masses; the next id stays 5, so no id is reused.
    #[test]
    fn retain_keeps_ids_and_never_reuses_them() {
        let m = Material::new("m", 1000.0).unwrap();
        let mut s = ParticleSet::<D2>::new();
        for k in 0..5 {
            s.add_ball(
                DVec2::new(k as f64, 0.0),
                DVec2::ZERO,
                0.1 + k as f64 * 0.01,
                &m,
                MaterialId(0),
            )
            .unwrap();
        }
        let masses = s.mass.clone();
        assert_eq!(s.retain(&[true, false, true, false, true]), 2);
        assert_eq!(s.id, vec![ParticleId(0), ParticleId(2), ParticleId(4)]);
        assert_eq!(s.mass, vec![masses[0], masses[2], masses[4]]);
        assert_eq!(s.position[2].x, 4.0);
        assert_eq!(s.next_id(), ParticleId(5));
        let i = s
            .add_ball(DVec2::ZERO, DVec2::ZERO, 0.1, &m, MaterialId(0))
            .unwrap();
        assert_eq!(s.id[i], ParticleId(5));
    }
}
