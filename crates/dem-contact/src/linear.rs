//! The linear spring-dashpot law with an incremental shear spring ([`LinearSpringDashpot`]).

use crate::coulomb::{rotate_into_plane, tangential};
use crate::{
    ContactError, ContactInput, ContactLaw, ContactOutput, CoulombCap, Dashpot, DashpotSpec,
};
use dem_core::{check_non_negative, check_positive, Dim, Material, PairProperties, VecOps};
use serde::{Deserialize, Serialize};

/// Linear spring-dashpot contact with PFC semantics (Itasca PFC; Coetzee & Els 2009, eqs. 1-2).
///
/// * Normal: `F_n = k_n d + c_n v_n` (N, positive pushes apart), `d` the overlap, `v_n` the
///   approach speed; clamped at `F_n >= 0` unless `allow_tension`.
/// * Shear: the spring force `F_s` is stored in the history. Each step it is first rotated into
///   the current tangent plane (normal part removed, magnitude kept), then incremented by
///   `-k_s v_t dt`. The dashpot adds `-c_t v_t`. The Coulomb limit `mu F_n` caps the total
///   ([`CoulombCap::Total`], default) or the spring ([`CoulombCap::Elastic`], PFC).
/// * Dashpots from a [`DashpotSpec`]; default: from the pair's restitution, with the same
///   damping ratio in shear as in normal.
///
/// Defaults (and why): dashpot [`DashpotSpec::PairRestitution`] (a pair's measured restitution
/// applies without extra set-up), `allow_tension = false` (dry granular contacts do not pull),
/// cap [`CoulombCap::Total`] (LIGGGHTS/LAMMPS and the impact benchmarks).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LinearSpringDashpot {
    /// How the dashpots are set. Default [`DashpotSpec::PairRestitution`].
    pub dashpot: DashpotSpec,
    /// Let the normal dashpot pull (total normal force below zero). Default `false`.
    pub allow_tension: bool,
    /// Which force the Coulomb limit caps. Default [`CoulombCap::Total`].
    pub cap: CoulombCap,
}

impl LinearSpringDashpot {
    /// The law with the defaults documented on [`LinearSpringDashpot`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the dashpot specification (its numbers are checked here).
    pub fn with_dashpot(mut self, dashpot: DashpotSpec) -> Result<Self, ContactError> {
        dashpot.validate()?;
        self.dashpot = dashpot;
        Ok(self)
    }

    /// Allows or forbids a tensile (attractive) total normal force.
    pub fn with_tension(mut self, allow: bool) -> Self {
        self.allow_tension = allow;
        self
    }

    /// Sets the Coulomb cap mode.
    pub fn with_cap(mut self, cap: CoulombCap) -> Self {
        self.cap = cap;
        self
    }
}

/// Resolved parameters of one linear contact pair.
///
/// Two ways to obtain them:
/// * [`ContactLaw::pair_params`] from materials, PFC style: the particles' stiffnesses combine in
///   series, `k = k_a k_b / (k_a + k_b)` (two particles of 450 kN/m make a 225 kN/m contact); a
///   wall material combines in series too; a rigid wall (`b = None`) gives the particle's own
///   stiffness.
/// * [`LinearParams::direct`]: the contact stiffness itself, like LIGGGHTS `hooke/stiffness`
///   and the peer benchmark (the `k` in `F = k d`).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearParams {
    /// Normal contact stiffness, N/m (> 0).
    pub kn: f64,
    /// Shear contact stiffness, N/m (> 0).
    pub ks: f64,
    /// Coulomb friction coefficient (>= 0).
    pub friction: f64,
    /// Resolved dashpots.
    pub damping: Dashpot,
    /// Let the total normal force be negative. Default `false`.
    pub allow_tension: bool,
    /// Coulomb cap mode. Default [`CoulombCap::Total`].
    pub cap: CoulombCap,
}

impl LinearParams {
    /// Contact stiffnesses given directly (N/m, > 0), friction (>= 0) and a dashpot spec
    /// ([`DashpotSpec::PairRestitution`] is refused here: there is no pair); no tension, total cap.
    pub fn direct(
        kn: f64,
        ks: f64,
        friction: f64,
        damping: DashpotSpec,
    ) -> Result<Self, ContactError> {
        let p = Self {
            kn,
            ks,
            friction,
            damping: damping.resolve(None, 1.0)?,
            allow_tension: false,
            cap: CoulombCap::Total,
        };
        p.validate()?;
        Ok(p)
    }

    /// Allows or forbids tension.
    pub fn with_tension(mut self, allow: bool) -> Self {
        self.allow_tension = allow;
        self
    }

    /// Sets the Coulomb cap mode.
    pub fn with_cap(mut self, cap: CoulombCap) -> Self {
        self.cap = cap;
        self
    }

    /// Checks every field (for parameters built by struct literal or deserialised).
    pub fn validate(&self) -> Result<(), ContactError> {
        check_positive("kn", self.kn)?;
        check_positive("ks", self.ks)?;
        check_non_negative("friction", self.friction)?;
        self.damping.validate()
    }
}

/// History of a linear contact: the shear spring force on `i`, N, in the tangent plane.
/// Default zero (a fresh contact).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct LinearHistory<D: Dim> {
    /// Shear spring force on body `i`, N.
    pub shear_force: D::Vector,
}

#[inline]
fn series(a: f64, b: Option<f64>) -> f64 {
    match b {
        Some(b) => a * b / (a + b),
        None => a,
    }
}

impl<D: Dim> ContactLaw<D> for LinearSpringDashpot {
    type Params = LinearParams;
    type History = LinearHistory<D>;

    fn pair_params(
        &self,
        a: &Material,
        b: Option<&Material>,
        pair: &PairProperties,
    ) -> Result<LinearParams, ContactError> {
        let kna = check_positive("normal_stiffness", a.normal_stiffness)?;
        let ksa = check_positive("shear_stiffness", a.shear_stiffness)?;
        let (knb, ksb) = match b {
            Some(b) => (
                Some(check_positive("normal_stiffness", b.normal_stiffness)?),
                Some(check_positive("shear_stiffness", b.shear_stiffness)?),
            ),
            None => (None, None),
        };
        let p = LinearParams {
            kn: series(kna, knb),
            ks: series(ksa, ksb),
            friction: check_non_negative("friction", pair.friction)?,
            damping: self.dashpot.resolve(Some(pair.restitution), 1.0)?,
            allow_tension: self.allow_tension,
            cap: self.cap,
        };
        p.validate()?;
        Ok(p)
    }

    #[inline(always)]
    fn compute(
        &self,
        p: &LinearParams,
        input: &ContactInput<D>,
        history: &mut LinearHistory<D>,
    ) -> ContactOutput<D> {
        let n = input.normal;
        let dt = input.dt;
        let m = input.effective_mass;
        let vn = input.relative_velocity.dot(n);
        let vt = input.relative_velocity - n * vn;

        let f_el = p.kn * input.overlap;
        let (c_n, c_t) = p.damping.coefficients(m, p.kn, p.ks);
        let f_raw = f_el + c_n * vn;
        let f_n = if p.allow_tension {
            f_raw
        } else {
            f_raw.max(0.0)
        };
        // (f_n - f_el) is the dashpot's share; >= 0 power also when the clamp holds it
        let damping_n = ((f_n - f_el) * vn * dt).max(0.0);

        let before = rotate_into_plane(history.shear_force, n);
        let trial = before - vt * (p.ks * dt);
        let t = tangential(
            p.cap, before, trial, vt, c_t, p.ks, p.friction, f_n, f_el, dt,
        );
        history.shear_force = t.spring;

        ContactOutput {
            force: t.force - n * f_n,
            normal_force: f_n,
            rolling_torque: D::AngVector::ZERO,
            elastic_energy: 0.5 * f_el * input.overlap + t.elastic,
            damping_dissipation: damping_n + t.damping,
            slip_dissipation: t.slip,
            rolling_dissipation: 0.0,
        }
    }

    #[inline]
    fn swap_history(history: &LinearHistory<D>) -> LinearHistory<D> {
        LinearHistory {
            shear_force: -history.shear_force,
        }
    }

    #[inline]
    fn max_stiffness(&self, p: &LinearParams, _effective_radius: f64, _overlap: f64) -> f64 {
        p.kn.max(p.ks)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{DVec2, DVec3, D2, D3};

    fn mat(kn: f64, ks: f64) -> Material {
        Material::new("m", 1000.0)
            .unwrap()
            .with_stiffness(kn, ks)
            .unwrap()
    }

    /// PFC series stiffness: two 450 kN/m particles make a 225 kN/m contact (exact).
    #[test]
    fn stiffness_in_series_like_pfc() {
        let law = LinearSpringDashpot::new();
        let pair = PairProperties::new(0.5, 1.0, 0.0).unwrap();
        let a = mat(450e3, 300e3);
        let p = <LinearSpringDashpot as ContactLaw<D3>>::pair_params(&law, &a, Some(&a), &pair)
            .unwrap();
        assert_eq!((p.kn, p.ks), (225e3, 150e3));
        let w =
            <LinearSpringDashpot as ContactLaw<D2>>::pair_params(&law, &a, None, &pair).unwrap();
        assert_eq!((w.kn, w.ks), (450e3, 300e3));
        let s = mat(1e6, 1e6);
        let ws = <LinearSpringDashpot as ContactLaw<D2>>::pair_params(&law, &a, Some(&s), &pair)
            .unwrap();
        assert!((ws.kn - 450e3 * 1e6 / 1.45e6).abs() < 1e-6);
        assert_eq!(p.damping, Dashpot::NONE);
    }

    /// Every validated field rejects a bad value, naming it.
    #[test]
    fn rejects_bad_fields() {
        let e = LinearParams::direct(-1.0, 1.0, 0.5, DashpotSpec::None).unwrap_err();
        assert!(e.to_string().contains("kn = -1"), "{e}");
        let e = LinearParams::direct(1.0, f64::NAN, 0.5, DashpotSpec::None).unwrap_err();
        assert!(e.to_string().contains("ks = NaN"), "{e}");
        let e = LinearParams::direct(1.0, 1.0, -0.2, DashpotSpec::None).unwrap_err();
        assert!(e.to_string().contains("friction = -0.2"), "{e}");
        assert_eq!(
            LinearParams::direct(1.0, 1.0, 0.2, DashpotSpec::PairRestitution),
            Err(ContactError::PairRestitutionUnavailable)
        );
        assert!(LinearParams::direct(1.0, 1.0, 0.2, DashpotSpec::Restitution(1.5)).is_err());
        assert!(LinearSpringDashpot::new()
            .with_dashpot(DashpotSpec::Ratio {
                normal: -1.0,
                shear: 0.0
            })
            .is_err());
        // materials and pairs built by struct literal are re-checked
        let law = LinearSpringDashpot::new();
        let mut bad = mat(1e5, 1e5);
        bad.normal_stiffness = -5.0;
        let pair = PairProperties {
            friction: 0.5,
            restitution: 0.5,
            rolling_friction: 0.0,
        };
        let e = <LinearSpringDashpot as ContactLaw<D3>>::pair_params(&law, &bad, None, &pair);
        assert!(e.unwrap_err().to_string().contains("normal_stiffness = -5"));
        let good = mat(1e5, 1e5);
        let bad_pair = PairProperties {
            restitution: 0.0,
            ..pair
        };
        let e = <LinearSpringDashpot as ContactLaw<D3>>::pair_params(&law, &good, None, &bad_pair);
        assert!(e.unwrap_err().to_string().contains("restitution = 0"));
        let bad_pair = PairProperties {
            friction: f64::NAN,
            ..pair
        };
        assert!(
            <LinearSpringDashpot as ContactLaw<D3>>::pair_params(&law, &good, None, &bad_pair)
                .is_err()
        );
    }

    /// Static loading: F_n = kn d, shear spring = -ks u (Coetzee & Els 2009 eq. 1-2), exact.
    #[test]
    fn spring_forces_and_energy() {
        let p = LinearParams::direct(1e5, 5e4, 0.5, DashpotSpec::None).unwrap();
        let law = LinearSpringDashpot::new();
        let mut h = LinearHistory::<D2>::default();
        let input = ContactInput::<D2> {
            normal: DVec2::Y,
            overlap: 1e-4,
            relative_velocity: DVec2::new(0.01, 0.0),
            relative_omega: 0.0,
            effective_mass: 0.01,
            effective_radius: 0.01,
            dt: 1e-5,
        };
        let out = law.compute(&p, &input, &mut h);
        assert!((out.normal_force - 10.0).abs() < 1e-12);
        assert!((out.force.y + 10.0).abs() < 1e-12);
        assert!((out.force.x + 5e4 * 1e-7).abs() < 1e-15);
        assert!(
            (out.elastic_energy - (0.5 * 1e5 * 1e-8 + 0.5 * (5e-3f64).powi(2) / 5e4)).abs() < 1e-15
        );
        assert_eq!(h.shear_force, out.force - DVec2::new(0.0, -10.0));
        // tension clamp: a fast receding contact has zero normal force
        let pd = LinearParams::direct(
            1e5,
            5e4,
            0.5,
            DashpotSpec::Ratio {
                normal: 0.5,
                shear: 0.5,
            },
        )
        .unwrap();
        let mut h3 = LinearHistory::<D3>::default();
        let rec = ContactInput::<D3> {
            normal: DVec3::Z,
            overlap: 1e-6,
            relative_velocity: DVec3::new(0.0, 0.0, -1.0),
            relative_omega: DVec3::ZERO,
            effective_mass: 0.01,
            effective_radius: 0.01,
            dt: 1e-5,
        };
        let out = law.compute(&pd, &rec, &mut h3);
        assert_eq!(out.normal_force, 0.0);
        assert!(out.damping_dissipation > 0.0);
        let out = law.compute(&pd.with_tension(true), &rec, &mut h3);
        assert!(out.normal_force < 0.0);
    }
}
