//! # dem-contact
//!
//! Contact laws of the DEM workspace: pure functions of one contact's geometry, per-pair
//! parameters and the contact's own typed history, returning forces, torques and energies. They
//! know nothing about particle storage or neighbour search, so one law serves particle-particle
//! and particle-wall contacts, in 2D ([`D2`](dem_core::D2)) and 3D ([`D3`](dem_core::D3)) alike.
//!
//! | law | normal | tangential | history |
//! | --- | --- | --- | --- |
//! | [`LinearSpringDashpot`] | `k_n d + c_n v_n` | incremental spring `dF_s = -k_s v_t dt` + dashpot | shear force (N) |
//! | [`HertzMindlin`] | `4/3 E* sqrt(R* d) d + c_n v_n` | `-S_t xi - c_t v_t`, `S_t = 8 G* sqrt(R* d)` | displacement `xi` (m) |
//! | [`RollingResistance<L>`] | that of `L` | that of `L`, plus torque `-mu_r R* F_n w/|w|` | that of `L` |
//!
//! ## Conventions
//! `normal` points from `i` to `j`; `d > 0` is the overlap; `v = v_i - v_j` at the contact,
//! `v_n = v . n` (> 0 approaching), `v_t = v - v_n n`. [`ContactOutput::force`] acts on `i`;
//! `j` receives its negative at the same point. `normal_force` is positive when repulsive.
//!
//! ## Equations and sources
//! * Linear spring-dashpot, PFC semantics (Itasca PFC manual; Coetzee & Els 2009, eqs. 1-2):
//!   `F_n = k_n d`, the shear force stored and updated incrementally, rotated into the current
//!   tangent plane each step; PFC stiffnesses combine in series, `k = k_a k_b / (k_a + k_b)`;
//!   or the contact stiffness is given directly as LIGGGHTS `hooke/stiffness`.
//! * Dashpots ([`DashpotSpec`]): critical ratio `c = 2 beta sqrt(m* k)`; from restitution,
//!   `beta = -ln e / sqrt(pi^2 + ln^2 e)` (linear), Tsuji et al. (1992) / LIGGGHTS
//!   `c = 2 sqrt(5/6) beta sqrt(S m*)` (Hertz); mass-proportional `c = m* gamma` (LAMMPS).
//! * Coulomb cap ([`CoulombCap`]): `|F_t| <= mu F_n`, by default on the total tangential force
//!   against the total normal force with the LAMMPS `gran/hooke/history` spring reset; PFC's
//!   elastic-only cap as an option.
//! * Hertz-Mindlin with no-slip Mindlin stiffness (Mindlin 1949; Di Renzo & Di Maio 2004):
//!   `E* = 1/((1-nu_a^2)/E_a + (1-nu_b^2)/E_b)`,
//!   `G* = 1/(2(2-nu_a)(1+nu_a)/E_a + 2(2-nu_b)(1+nu_b)/E_b)`, `S_n = 2 E* sqrt(R* d)`. In 2D the
//!   point-contact formula is applied to the disc radii (see [`HertzMindlin`]).
//! * Rolling resistance, Ai et al. (2011) type A.
//! * Closed forms for validation and time-step choice: [`hertz_contact_duration`] (Johnson
//!   1985), [`hertz_max_overlap`], [`hertz_max_force`], [`rayleigh_time_step`] (Li et al. 2005),
//!   [`linear_contact_duration`], [`linear_restitution`], [`linear_max_overlap`],
//!   [`damping_ratio_from_restitution`].
//!
//! ## Energies
//! Each step reports the elastic energy held (`k_n d^2/2 + |F_s|^2/(2 k_s)`, Hertz
//! `8/15 E* sqrt(R*) d^(5/2) + S_t |xi|^2/2`) and the energy dissipated by dashpots, slip and
//! rolling in that step, so that kinetic + elastic + dissipated is conserved to O(dt) (exactly
//! in a slipping step's tangential part; the Hertz tangential spring with varying `S_t` is not
//! conservative, so there it is approximate).
//!
//! ## Example, generic over the dimension
//! ```
//! use dem_contact::prelude::*;
//! use dem_core::prelude::*;
//!
//! fn push<D: Dim>() -> f64 {
//!     let law = LinearSpringDashpot::new();
//!     let steel = Material::new("steel", 7850.0).unwrap().with_stiffness(4e5, 4e5).unwrap();
//!     let pair = PairProperties::new(0.3, 0.8, 0.0).unwrap();
//!     // two particles: stiffnesses in series, 2e5 N/m
//!     let params = ContactLaw::<D>::pair_params(&law, &steel, Some(&steel), &pair).unwrap();
//!     let mut history = LinearHistory::<D>::default();
//!     let input = ContactInput::<D> {
//!         normal: D::up(),
//!         overlap: 1e-5,
//!         relative_velocity: D::Vector::ZERO,
//!         relative_omega: D::AngVector::ZERO,
//!         effective_mass: 0.01,
//!         effective_radius: 0.005,
//!         dt: 1e-6,
//!     };
//!     let out = law.compute(&params, &input, &mut history);
//!     // the force on i points away from j
//!     assert!(out.force.dot(D::up()) < 0.0);
//!     out.normal_force
//! }
//!
//! assert!((push::<D2>() - 2.0).abs() < 1e-12);
//! assert!((push::<D3>() - 2.0).abs() < 1e-12);
//! ```
#![warn(missing_docs)]

mod closed_form;
mod coulomb;
mod dashpot;
mod error;
mod hertz;
mod law;
mod linear;
mod rolling;

pub use closed_form::{
    damping_ratio_from_restitution, hertz_contact_duration, hertz_max_force, hertz_max_overlap,
    linear_contact_duration, linear_max_overlap, linear_restitution, rayleigh_time_step,
    HERTZ_DURATION_CONSTANT,
};
pub use coulomb::CoulombCap;
pub use dashpot::{Dashpot, DashpotSpec};
pub use error::ContactError;
pub use hertz::{
    effective_shear_modulus, effective_youngs_modulus, HertzHistory, HertzMindlin, HertzParams,
};
pub use law::{ContactInput, ContactLaw, ContactOutput};
pub use linear::{LinearHistory, LinearParams, LinearSpringDashpot};
pub use rolling::{RollingParams, RollingResistance};

/// The items most programs need.
pub mod prelude {
    pub use crate::{
        ContactError, ContactInput, ContactLaw, ContactOutput, CoulombCap, DashpotSpec,
        HertzHistory, HertzMindlin, HertzParams, LinearHistory, LinearParams, LinearSpringDashpot,
        RollingParams, RollingResistance,
    };
}
