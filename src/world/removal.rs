//! Changing the population of a [`World`] between steps: scaling the particle density
//! ([`World::scale_density`], the density calibration's ratio step) and removing particles and
//! clumps (grains that left the scene:
//! discharged from a silo, fallen out of a domain), so they cost nothing afterwards.
//!
//! Global particle ids stay what they were and are never reused (the particle set's next id is
//! unchanged). Clump indices are compacted (a clump after a removed one moves down);
//! [`crate::ClumpSet::first_member_id`] names a clump across removals.

use super::World;
use dem_contact::ContactLaw;
use dem_core::{Dim, VecOps, NO_BODY};

/// What one [`World::remove_where`] took out.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Removal {
    /// Particles removed (free particles and clump members), count.
    pub particles: usize,
    /// Clumps removed, count.
    pub clumps: usize,
    /// Mass removed, kg (a clump counted once, by its body's mass).
    pub mass: f64,
    /// Kinetic plus gravitational potential energy removed, J (the potential `-m g . x`, from the
    /// world origin; booked in [`crate::EnergyLedger::removed`] when energy is tracked).
    pub energy: f64,
}

impl<D: Dim, L: ContactLaw<D>> World<D, L> {
    /// Removes every free particle whose centre, and every clump (all its members) whose centre
    /// of mass, satisfies `remove(position)` (m). Call it between steps; the next step rebuilds
    /// the neighbour and wall candidate lists (contact history is carried by global id, so the
    /// remaining contacts keep theirs). Remove particles that touch nothing: the energy of a
    /// removed particle's contact springs is not booked.
    ///
    /// The particles that stay keep their order and their global ids; ids are never reused.
    /// The time step is not changed: a world on the stable estimate (no `set_dt`) may get a
    /// larger estimate at the next step if the removed particles set the limit.
    pub fn remove_where(&mut self, remove: impl Fn(D::Vector) -> bool) -> Removal {
        let g = self.config.gravity;
        let p = &self.particles;
        let n = p.len();
        let keep_body: Vec<bool> = self
            .clumps
            .bodies()
            .iter()
            .map(|b| !remove(b.position))
            .collect();
        let keep: Vec<bool> = (0..n)
            .map(|i| match p.body[i] {
                NO_BODY => !remove(p.position[i]),
                b => keep_body[b as usize],
            })
            .collect();
        let mut out = Removal::default();
        for i in (0..n).filter(|&i| !keep[i]) {
            out.particles += 1;
            if p.body[i] == NO_BODY {
                out.mass += p.mass[i];
                out.energy += 0.5 * p.mass[i] * p.velocity[i].length_squared()
                    + 0.5 * p.inertia[i] * p.omega[i].length_squared()
                    - p.mass[i] * g.dot(p.position[i]);
            }
        }
        if out.particles == 0 {
            return out;
        }
        for (b, body) in self.clumps.bodies().iter().enumerate() {
            if !keep_body[b] {
                out.clumps += 1;
                out.mass += body.mass;
                out.energy += body.kinetic_energy() - body.mass * g.dot(body.position);
            }
        }
        // the particles of the last force evaluation come first; those kept still do
        let prepared = self.prepared_count.min(n);
        self.prepared_count = keep[..prepared].iter().filter(|&&k| k).count();
        if self.damp_force.len() == n {
            let mut k = keep.iter();
            self.damp_force.retain(|_| *k.next().unwrap_or(&true));
            let mut k = keep.iter();
            self.damp_torque.retain(|_| *k.next().unwrap_or(&true));
        }
        self.particles.retain(&keep);
        if out.clumps > 0 || !self.clumps.is_empty() {
            let map = self.clumps.retain(&keep_body);
            for b in self.particles.body.iter_mut() {
                if *b != NO_BODY {
                    *b = map[*b as usize];
                }
            }
            self.clumps.refresh_index(&self.particles);
        }
        if self.config.track_energy && self.ledger.started {
            self.ledger.removed += out.energy;
        }
        self.ready = false;
        out
    }

    /// Multiplies the mass and moment of inertia of every particle and clump by `factor`
    /// (> 0, finite), as if the particle density were `factor` times larger, keeping positions,
    /// velocities and spins: the ratio step of a density calibration (Coetzee & Els 2009,
    /// section 3.2: density times measured over numerical bulk density, then settle again).
    /// Materials keep their density (grains added later get the old one). The next step
    /// re-estimates the stable time step (a world on the estimate gets `sqrt(factor)` times its
    /// step when the particles set it).
    pub fn scale_density(&mut self, factor: f64) -> Result<(), crate::SimulationError> {
        dem_core::check_positive("density factor", factor)?;
        let p = &mut self.particles;
        for i in 0..p.len() {
            p.mass[i] *= factor;
            p.inertia[i] *= factor;
            if p.inv_mass[i] > 0.0 {
                p.inv_mass[i] /= factor;
            }
            if p.inv_inertia[i] > 0.0 {
                p.inv_inertia[i] /= factor;
            }
        }
        self.clumps.scale_mass(factor);
        self.ready = false;
        Ok(())
    }
}
