//! The energy ledger.

use serde::{Deserialize, Serialize};

/// Energy bookkeeping of a run, J. Positive dissipation is energy taken out of the system;
/// `work_walls` is the work done on the particles by moving walls (prescribed, servo-driven, or
/// carried by a prescribed body; the walls of a dynamic body exchange work with its kinetic
/// energy instead), `work_external` the work of body constraints, external body loads and
/// winches.
///
/// Closure: `kinetic + potential + elastic + dissipated + removed - work_walls - work_external` (kinetic,
/// elastic and dissipated including the bodies' and ropes' terms) should stay equal to its
/// initial value. [`EnergyLedger::closure_error`] is the largest deviation seen, relative to the
/// largest `kinetic + elastic + |potential|` seen (potential measured from its initial value,
/// so the choice of origin does not matter).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Translational kinetic energy, J.
    pub kinetic_translational: f64,
    /// Rotational kinetic energy, J.
    pub kinetic_rotational: f64,
    /// Kinetic energy of the dynamic rigid bodies (translation and rotation), J.
    pub kinetic_bodies: f64,
    /// Gravitational potential energy of the particles and the dynamic bodies' (scaled)
    /// weights, relative to the initial state, J.
    pub potential: f64,
    /// Elastic energy in contact springs, J.
    pub elastic: f64,
    /// Elastic energy in taut ropes, `k s^2 / 2`, J.
    pub elastic_ropes: f64,
    /// Cumulative dissipation by viscous dashpots, J.
    pub dissipated_dashpot: f64,
    /// Cumulative dissipation by Coulomb slip, J.
    pub dissipated_slip: f64,
    /// Cumulative dissipation by rolling resistance, J.
    pub dissipated_rolling: f64,
    /// Cumulative dissipation by PFC local damping, J.
    pub dissipated_local_damping: f64,
    /// Cumulative dissipation in rope dashpots, J.
    pub dissipated_ropes: f64,
    /// Cumulative work of moving walls on the particles, J.
    pub work_walls: f64,
    /// Cumulative work of body constraints, external body loads and winches, J.
    pub work_external: f64,
    /// Cumulative mechanical energy (kinetic plus gravitational potential, the potential from
    /// the same origin as `potential`'s sum) carried out of the scene by removed particles and
    /// clumps ([`crate::World::remove_where`]), J. Contact springs of a removed particle are not
    /// counted: remove particles out of contact.
    #[serde(default)]
    pub removed: f64,
    /// `kinetic + potential + elastic` at the start, J.
    pub initial_total: f64,
    /// Largest `kinetic + elastic + |potential|` seen, J: the scale of `closure_error`.
    pub scale: f64,
    /// Largest relative closure error seen.
    pub closure_error: f64,
    /// Whether `initial_total` has been set.
    pub started: bool,
}

impl EnergyLedger {
    /// Kinetic + potential + elastic (particles, bodies, ropes), J.
    pub fn mechanical(&self) -> f64 {
        self.kinetic_translational
            + self.kinetic_rotational
            + self.kinetic_bodies
            + self.potential
            + self.elastic
            + self.elastic_ropes
    }

    /// Total dissipation, J.
    pub fn dissipated(&self) -> f64 {
        self.dissipated_dashpot
            + self.dissipated_slip
            + self.dissipated_rolling
            + self.dissipated_local_damping
            + self.dissipated_ropes
    }

    /// The current closure residual, J: mechanical + dissipated + removed - wall work -
    /// external work - initial.
    pub fn residual(&self) -> f64 {
        self.mechanical() + self.dissipated() + self.removed
            - self.work_walls
            - self.work_external
            - self.initial_total
    }

    /// Records the current state: updates the scale and the largest closure error.
    pub fn close(&mut self) {
        if !self.started {
            self.initial_total = self.mechanical();
            self.started = true;
        }
        let s = self.kinetic_translational
            + self.kinetic_rotational
            + self.kinetic_bodies
            + self.elastic
            + self.elastic_ropes
            + self.potential.abs();
        self.scale = self.scale.max(s);
        if self.scale > 0.0 {
            self.closure_error = self.closure_error.max(self.residual().abs() / self.scale);
        }
    }
}
