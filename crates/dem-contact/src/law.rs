//! The [`ContactLaw`] trait and the data that flows through it.

use crate::ContactError;
use dem_core::{Dim, Material, PairProperties};
use serde::{de::DeserializeOwned, Serialize};
use std::fmt::Debug;

/// Geometry and kinematics of one contact between body `i` and body `j` (a particle or a wall),
/// measured by the caller at the current step.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ContactInput<D: Dim> {
    /// Unit contact normal pointing from `i` towards `j` (for a wall: from the particle centre
    /// towards the wall).
    pub normal: D::Vector,
    /// Overlap, m: `r_i + r_j - distance` for two balls; > 0 in contact.
    pub overlap: f64,
    /// Velocity of `i`'s material point at the contact minus that of `j`, m/s (full vector:
    /// the law splits it into normal and tangential parts).
    pub relative_velocity: D::Vector,
    /// `omega_i - omega_j`, rad/s (rolling resistance only).
    pub relative_omega: D::AngVector,
    /// Effective mass `m_i m_j / (m_i + m_j)`, kg (`m_i` against a fixed wall).
    pub effective_mass: f64,
    /// Effective radius `r_i r_j / (r_i + r_j)`, m (`r_i` against a flat wall).
    pub effective_radius: f64,
    /// Time step, s.
    pub dt: f64,
}

/// What a law returns for one contact and one step.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ContactOutput<D: Dim> {
    /// Total contact force on `i`, N (normal + tangential, springs + dashpots). `j` receives
    /// `-force` at the same contact point, so forces and torques about that point balance.
    pub force: D::Vector,
    /// Normal component of `force` along `-normal`, N: positive when it pushes the bodies apart.
    pub normal_force: f64,
    /// Rolling-resistance torque on `i`, N m (`j` receives the opposite). Zero for laws without
    /// rolling resistance.
    pub rolling_torque: D::AngVector,
    /// Elastic energy held in the contact's springs after this step, J.
    pub elastic_energy: f64,
    /// Energy dissipated by the dashpots during this step, J (>= 0).
    pub damping_dissipation: f64,
    /// Energy dissipated by Coulomb slip during this step, J (>= 0).
    pub slip_dissipation: f64,
    /// Energy dissipated by rolling resistance during this step, J (>= 0).
    pub rolling_dissipation: f64,
}

impl<D: Dim> Default for ContactOutput<D> {
    fn default() -> Self {
        use dem_core::VecOps;
        Self {
            force: D::Vector::ZERO,
            normal_force: 0.0,
            rolling_torque: D::AngVector::ZERO,
            elastic_energy: 0.0,
            damping_dissipation: 0.0,
            slip_dissipation: 0.0,
            rolling_dissipation: 0.0,
        }
    }
}

/// A contact law: a pure function of contact geometry, per-pair parameters and the contact's
/// own typed history. It knows nothing about storage or neighbour search, so the same law serves
/// particle-particle and particle-wall contacts and can be property-tested alone.
pub trait ContactLaw<D: Dim>: Clone + Debug + Send + Sync + 'static {
    /// Parameters of one material pair, resolved once before the run.
    type Params: Copy + Debug + Send + Sync + 'static;
    /// What the contact remembers between steps (e.g. the shear spring). `Default` is the
    /// history of a fresh contact; the caller resets it when the contact opens.
    type History: Copy
        + Debug
        + Default
        + PartialEq
        + Send
        + Sync
        + 'static
        + Serialize
        + DeserializeOwned;

    /// Parameters for a contact between materials `a` and `b` with pair properties `pair`.
    /// `b = None` is a rigid body (a wall of infinite stiffness).
    fn pair_params(
        &self,
        a: &Material,
        b: Option<&Material>,
        pair: &PairProperties,
    ) -> Result<Self::Params, ContactError>;

    /// Force of one contact for one step; updates `history`. Only called with `overlap > 0`.
    fn compute(
        &self,
        params: &Self::Params,
        input: &ContactInput<D>,
        history: &mut Self::History,
    ) -> ContactOutput<D>;

    /// The history as seen from the swapped pair `(j, i)`.
    fn swap_history(history: &Self::History) -> Self::History;

    /// Largest of the normal and tangential contact stiffness, N/m, at overlap `overlap` (m)
    /// and effective radius `effective_radius` (m): the stiffness that bounds the stable time step.
    fn max_stiffness(&self, params: &Self::Params, effective_radius: f64, overlap: f64) -> f64;

    /// Critical (stable) time step of a contact of effective mass `m` (kg): for a linear spring
    /// 2 sqrt(m / k) (undamped central difference limit), for Hertz the same at the stiffness of
    /// the expected peak overlap `overlap` (m).
    fn critical_time_step(
        &self,
        params: &Self::Params,
        effective_mass: f64,
        effective_radius: f64,
        overlap: f64,
    ) -> f64 {
        2.0 * (effective_mass / self.max_stiffness(params, effective_radius, overlap)).sqrt()
    }
}
