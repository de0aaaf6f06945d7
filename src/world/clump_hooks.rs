//! The clump stages of [`World`] (see [`crate::ClumpSet`]): adding clumps and stepping their
//! bodies. A child module of `world` so it reaches the world's private state.

use super::World;
use crate::{ClumpSet, SimulationError};
use dem_clump::generate::Sample;
use dem_clump::{ClumpDim, ClumpTemplate, MassMethod, MassProperties};
use dem_contact::ContactLaw;
use dem_core::{Dim, MaterialId, VecOps};

impl<D: Dim, L: ContactLaw<D>> World<D, L> {
    /// The clumps.
    pub fn clumps(&self) -> &ClumpSet<D> {
        &self.clumps
    }

    /// The centre-of-mass velocity of clump `b` (m/s), to set between steps (as PFC's
    /// `clump.vel`); `None` if there is no clump `b`. The value is not checked here: the next
    /// step's drift stops on a non-finite one ([`crate::SimulationError::NonFinite`], "clump
    /// position"). A clump's members carry no state of their own (the clump stages set their
    /// positions and velocities from the body every step), so this, not a member's velocity,
    /// is what moves a clump.
    pub fn clump_velocity_mut(&mut self, b: usize) -> Option<&mut D::Vector> {
        self.clumps.body_velocity_mut(b)
    }

    /// Adds a clump built from `template` with the material `material` (its density sets the
    /// mass; the union of the members, [`MassMethod::Union`], with the world's 2D depth). The
    /// clump's centre of mass is put at `position` (m), its template frame turned to
    /// `orientation` (template frame to world), with centre-of-mass velocity `velocity` (m/s)
    /// and world angular velocity `omega` (rad/s). Returns the clump's index, which is also
    /// its members' `body` id.
    pub fn add_clump(
        &mut self,
        template: &ClumpTemplate<D>,
        position: D::Vector,
        orientation: D::Rotation,
        velocity: D::Vector,
        omega: D::AngVector,
        material: MaterialId,
    ) -> Result<usize, SimulationError>
    where
        D: ClumpDim,
    {
        let density = self.materials.get(material)?.density;
        let props = template.mass_properties(density, self.config.depth, MassMethod::Union)?;
        self.add_clump_with_properties(&props, position, orientation, velocity, omega, material)
    }

    /// As [`World::add_clump`] with precomputed mass properties (their mass and inertia are
    /// used as they are: e.g. PFC's sum of members, or a scaled template of a sample).
    pub fn add_clump_with_properties(
        &mut self,
        props: &MassProperties<D>,
        position: D::Vector,
        orientation: D::Rotation,
        velocity: D::Vector,
        omega: D::AngVector,
        material: MaterialId,
    ) -> Result<usize, SimulationError>
    where
        D: ClumpDim,
    {
        let m = self.materials.get(material)?.clone();
        let b = self.clumps.add(
            &mut self.particles,
            props,
            &m,
            material,
            position,
            orientation,
            velocity,
            omega,
        )?;
        self.ready = false;
        Ok(b)
    }

    /// Adds every clump of a generated sample (at rest, at its placed pose) with material
    /// `material`; the sample's mass properties are used as they are. Returns the index of the
    /// first clump added. The fill routine: place a loose sample above or inside a container
    /// with [`dem_clump::generate::generate`], add it, and [`World::run_until_settled`].
    pub fn add_sample(
        &mut self,
        sample: &Sample<D>,
        material: MaterialId,
    ) -> Result<usize, SimulationError>
    where
        D: ClumpDim,
    {
        let first = self.clumps.len();
        for c in &sample.clumps {
            self.add_clump_with_properties(
                &c.properties,
                c.position,
                c.orientation,
                D::Vector::ZERO,
                D::AngVector::ZERO,
                material,
            )?;
        }
        Ok(first)
    }

    /// Steps at least `min_time` (s; the time to fall, so that a sample at rest at the start
    /// does not count as settled), then until no particle or clump moves faster than `speed`
    /// (m/s), checked every 100 steps, or until `max_time` (s) has passed. Returns whether it
    /// settled.
    pub fn run_until_settled(
        &mut self,
        speed: f64,
        min_time: f64,
        max_time: f64,
    ) -> Result<bool, SimulationError> {
        dem_core::check_positive("settle speed", speed)?;
        dem_core::check_non_negative("settle min_time", min_time)?;
        dem_core::check_positive("settle max_time", max_time)?;
        let t_min = self.time + min_time;
        let t_end = self.time + max_time;
        let s2 = speed * speed;
        while self.time < t_end {
            self.run(100)?;
            let p = &self.particles;
            let still = p.velocity.iter().all(|v| v.length_squared() <= s2)
                && self
                    .clumps
                    .bodies()
                    .iter()
                    .all(|b| b.velocity.length_squared() <= s2);
            if still && self.time >= t_min {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// First half kick and drift of the bodies, then the members follow.
    pub(super) fn clump_kick_drift(&mut self, h: f64, dt: f64) -> Result<(), SimulationError> {
        let track = self.config.track_energy && self.config.local_damping.is_some();
        let (w, bad) = self.clumps.kick_drift(h, dt, track);
        if track {
            self.ledger.dissipated_local_damping -= w;
        }
        if let Some(b) = bad {
            let i = self.clumps.members(b)[0] as usize;
            return Err(SimulationError::NonFinite {
                step: self.steps,
                particle: self.particles.id[i],
                quantity: "clump position",
            });
        }
        self.clumps.sync(&mut self.particles, true);
        Ok(())
    }

    /// Second half kick of the bodies, then the members' velocities follow.
    pub(super) fn clump_kick(&mut self, h: f64) {
        let track = self.config.track_energy && self.config.local_damping.is_some();
        let w = self.clumps.kick(h, track);
        if track {
            self.ledger.dissipated_local_damping -= w;
        }
        self.clumps.sync(&mut self.particles, false);
    }
}
