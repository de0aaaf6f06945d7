//! Constant directional rolling resistance as a wrapper around any law ([`RollingResistance`]).

use crate::{ContactError, ContactInput, ContactLaw, ContactOutput};
use dem_core::{check_non_negative, Dim, Material, PairProperties, VecOps};
use serde::{Deserialize, Serialize};

/// Adds Ai et al. (2011) type A rolling resistance (constant directional torque) to a law `L`:
///
/// `M_r = -mu_r R* F_n omega_rel / |omega_rel|` on `i` (N m; `j` receives `-M_r`), zero when
/// `omega_rel = 0`, with `mu_r` the pair's [`PairProperties::rolling_friction`], `R*` the
/// effective radius and `F_n >= 0` the normal force of `L`. In 2D `omega_rel` is the scalar spin
/// difference (counter-clockwise positive) and the torque is a scalar. Dissipation per step
/// `|M_r| |omega_rel| dt`.
///
/// A wrapper rather than a flag so that a scene without rolling resistance pays nothing.
/// Known property of type A: with no rolling damping the torque flips sign as `omega_rel`
/// crosses zero, so a particle at rest in rolling may chatter at the `mu_r R* F_n dt / I` level.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RollingResistance<L> {
    /// The law that gives the contact force.
    pub base: L,
}

impl<L> RollingResistance<L> {
    /// Wraps `base`.
    pub fn new(base: L) -> Self {
        Self { base }
    }
}

/// Parameters of [`RollingResistance`]: the wrapped law's and the rolling friction.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RollingParams<P> {
    /// The wrapped law's parameters.
    pub base: P,
    /// Rolling friction coefficient `mu_r` (dimensionless, >= 0).
    pub rolling_friction: f64,
}

impl<P> RollingParams<P> {
    /// Pairs `base` with rolling friction `mu_r` (>= 0).
    pub fn new(base: P, rolling_friction: f64) -> Result<Self, ContactError> {
        Ok(Self {
            base,
            rolling_friction: check_non_negative("rolling_friction", rolling_friction)?,
        })
    }
}

impl<D: Dim, L: ContactLaw<D>> ContactLaw<D> for RollingResistance<L> {
    type Params = RollingParams<L::Params>;
    type History = L::History;

    fn pair_params(
        &self,
        a: &Material,
        b: Option<&Material>,
        pair: &PairProperties,
    ) -> Result<Self::Params, ContactError> {
        RollingParams::new(self.base.pair_params(a, b, pair)?, pair.rolling_friction)
    }

    #[inline]
    fn compute(
        &self,
        params: &Self::Params,
        input: &ContactInput<D>,
        history: &mut Self::History,
    ) -> ContactOutput<D> {
        let mut out = self.base.compute(&params.base, input, history);
        let w = input.relative_omega;
        let wl = w.length();
        if wl > 0.0 {
            let m = params.rolling_friction * input.effective_radius * out.normal_force.max(0.0);
            out.rolling_torque = w * (-m / wl);
            out.rolling_dissipation = m * wl * input.dt;
        }
        out
    }

    #[inline]
    fn swap_history(history: &Self::History) -> Self::History {
        L::swap_history(history)
    }

    #[inline]
    fn max_stiffness(&self, params: &Self::Params, effective_radius: f64, overlap: f64) -> f64 {
        self.base
            .max_stiffness(&params.base, effective_radius, overlap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DashpotSpec, LinearParams, LinearSpringDashpot};
    use dem_core::{DVec2, DVec3, D2, D3};

    /// Ai et al. 2011 type A: |M_r| = mu_r R* F_n, opposing omega_rel; exact.
    #[test]
    fn constant_torque_opposes_spin() {
        let law = RollingResistance::new(LinearSpringDashpot::new());
        let p = RollingParams::new(
            LinearParams::direct(1e5, 1e5, 0.5, DashpotSpec::None).unwrap(),
            0.1,
        )
        .unwrap();
        let mut h = Default::default();
        let input = ContactInput::<D2> {
            normal: DVec2::Y,
            overlap: 1e-4,
            relative_velocity: DVec2::ZERO,
            relative_omega: -3.0,
            effective_mass: 0.01,
            effective_radius: 0.02,
            dt: 1e-5,
        };
        let out = law.compute(&p, &input, &mut h);
        assert!((out.rolling_torque - 0.1 * 0.02 * 10.0).abs() < 1e-14);
        assert!((out.rolling_dissipation - 0.1 * 0.02 * 10.0 * 3.0 * 1e-5).abs() < 1e-18);
        let mut h3 = Default::default();
        let input3 = ContactInput::<D3> {
            normal: DVec3::Z,
            overlap: 1e-4,
            relative_velocity: DVec3::ZERO,
            relative_omega: DVec3::ZERO,
            effective_mass: 0.01,
            effective_radius: 0.02,
            dt: 1e-5,
        };
        let out = law.compute(&p, &input3, &mut h3);
        assert_eq!(out.rolling_torque, DVec3::ZERO);
        assert_eq!(out.rolling_dissipation, 0.0);
        assert!(RollingParams::new((), -0.1)
            .unwrap_err()
            .to_string()
            .contains("rolling_friction = -0.1"));
        let pair = PairProperties {
            friction: 0.5,
            restitution: 1.0,
            rolling_friction: f64::NAN,
        };
        let m = Material::new("m", 1000.0).unwrap();
        assert!(
            <RollingResistance<LinearSpringDashpot> as ContactLaw<D3>>::pair_params(
                &law, &m, None, &pair
            )
            .is_err()
        );
    }
}
