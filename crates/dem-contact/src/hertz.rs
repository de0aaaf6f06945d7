//! The Hertz-Mindlin law (no-slip Mindlin tangential spring) ([`HertzMindlin`]).

use crate::coulomb::{rotate_into_plane, tangential};
use crate::{
    ContactError, ContactInput, ContactLaw, ContactOutput, CoulombCap, Dashpot, DashpotSpec,
};
use dem_core::{
    check_non_negative, check_poisson, check_positive, Dim, Material, PairProperties, VecOps,
};
use serde::{Deserialize, Serialize};

/// `sqrt(5/6)`: the factor between the Tsuji/LIGGGHTS Hertz damping and the critical damping
/// ratio of [`Dashpot`] (`F_nd = -2 sqrt(5/6) beta sqrt(S_n m*) v_n`).
const TSUJI_FACTOR: f64 = 0.912_870_929_175_276_9;

/// Hertz normal force with the no-slip Mindlin tangential spring, as LIGGGHTS `hertz` /
/// `tangential history` (Di Renzo & Di Maio 2004; Tsuji et al. 1992 for the damping).
///
/// With `d` the overlap, `R*` the effective radius and the effective moduli
/// `E* = 1 / ((1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b)`,
/// `G* = 1 / (2 (2 - nu_a)(1 + nu_a)/E_a + 2 (2 - nu_b)(1 + nu_b)/E_b)` (a rigid body `b` drops
/// its term):
/// * `F_n = 4/3 E* sqrt(R* d) d + c_n v_n` (N, positive pushes apart), clamped at >= 0 unless
///   `allow_tension`; normal tangent stiffness `S_n = 2 E* sqrt(R* d)`;
/// * tangential stiffness `S_t = 8 G* sqrt(R* d)`. Variant: the history is the accumulated
///   tangential displacement `xi` (m), rotated into the current tangent plane each step then
///   incremented by `v_t dt`, and `F_t = -S_t xi - c_t v_t` with `S_t` at the current overlap
///   (LIGGGHTS/LAMMPS; the incremental `dF = -S_t du` variant differs while `d` changes). On
///   slip `xi` is reset so that `-S_t xi - c_t v_t` equals the capped force;
/// * damping from the restitution `e`: `c = 2 sqrt(5/6) beta sqrt(S m*)`,
///   `beta = -ln e / sqrt(ln^2 e + pi^2)`, with `S_n` in normal and `S_t` in shear (other
///   [`DashpotSpec`] forms: see there).
///
/// 2D: the same point-contact formula is applied to the disc radii (each disc acts as the
/// equatorial section of a sphere of its radius; the out-of-plane depth sets only mass and
/// inertia). The exact line-contact (cylinder) Hertz law has no closed force-overlap relation,
/// and the point-contact choice keeps 2D and 3D durations and restitution comparable.
///
/// Defaults as [`LinearSpringDashpot`](crate::LinearSpringDashpot): dashpot from the pair's
/// restitution, no tension, total Coulomb cap.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HertzMindlin {
    /// How the dashpots are set. Default [`DashpotSpec::PairRestitution`].
    pub dashpot: DashpotSpec,
    /// Let the normal dashpot pull. Default `false`.
    pub allow_tension: bool,
    /// Which force the Coulomb limit caps. Default [`CoulombCap::Total`].
    pub cap: CoulombCap,
}

impl HertzMindlin {
    /// The law with the defaults documented on [`HertzMindlin`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the dashpot specification (its numbers are checked here).
    pub fn with_dashpot(mut self, dashpot: DashpotSpec) -> Result<Self, ContactError> {
        dashpot.validate()?;
        self.dashpot = dashpot;
        Ok(self)
    }

    /// Allows or forbids a tensile total normal force.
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

/// Resolved parameters of one Hertz-Mindlin contact pair.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HertzParams {
    /// Effective Young's modulus `E*`, Pa (> 0).
    pub e_star: f64,
    /// Effective shear modulus `G*`, Pa (> 0).
    pub g_star: f64,
    /// Coulomb friction coefficient (>= 0).
    pub friction: f64,
    /// Resolved dashpots (ratios relative to `S_n`, `S_t`).
    pub damping: Dashpot,
    /// Let the total normal force be negative. Default `false`.
    pub allow_tension: bool,
    /// Coulomb cap mode. Default [`CoulombCap::Total`].
    pub cap: CoulombCap,
}

impl HertzParams {
    /// Effective moduli given directly (Pa, > 0), friction (>= 0) and a dashpot spec
    /// ([`DashpotSpec::PairRestitution`] is refused: no pair); no tension, total cap.
    pub fn direct(
        e_star: f64,
        g_star: f64,
        friction: f64,
        damping: DashpotSpec,
    ) -> Result<Self, ContactError> {
        let p = Self {
            e_star,
            g_star,
            friction,
            damping: damping.resolve(None, TSUJI_FACTOR)?,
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

    /// Checks every field.
    pub fn validate(&self) -> Result<(), ContactError> {
        check_positive("e_star", self.e_star)?;
        check_positive("g_star", self.g_star)?;
        check_non_negative("friction", self.friction)?;
        self.damping.validate()
    }

    /// Normal and tangential tangent stiffness `(S_n, S_t)`, N/m, at overlap `overlap` (m) and
    /// effective radius `effective_radius` (m).
    #[inline]
    pub fn stiffness(&self, effective_radius: f64, overlap: f64) -> (f64, f64) {
        let a = (effective_radius * overlap.max(0.0)).sqrt();
        (2.0 * self.e_star * a, 8.0 * self.g_star * a)
    }
}

fn checked_elastic(m: &Material) -> Result<(f64, f64), ContactError> {
    let e = check_positive("youngs_modulus", m.youngs_modulus)?;
    let nu = check_poisson(m.poisson_ratio)?;
    Ok((e, nu))
}

/// Effective Young's modulus `E* = 1 / ((1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b)`, Pa, from
/// `(E, nu)` of `a` and of `b` (`None`: a rigid body, only `a`'s term).
#[inline]
pub fn effective_youngs_modulus(a: (f64, f64), b: Option<(f64, f64)>) -> f64 {
    let term = |(e, nu): (f64, f64)| (1.0 - nu * nu) / e;
    1.0 / (term(a) + b.map_or(0.0, term))
}

/// Effective shear modulus `G* = 1 / (2 (2 - nu_a)(1 + nu_a)/E_a + 2 (2 - nu_b)(1 + nu_b)/E_b)`,
/// Pa, from `(E, nu)` of `a` and of `b` (`None`: rigid, only `a`'s term).
#[inline]
pub fn effective_shear_modulus(a: (f64, f64), b: Option<(f64, f64)>) -> f64 {
    let term = |(e, nu): (f64, f64)| 2.0 * (2.0 - nu) * (1.0 + nu) / e;
    1.0 / (term(a) + b.map_or(0.0, term))
}

/// History of a Hertz-Mindlin contact: the accumulated tangential displacement of `i` relative
/// to `j`, m, in the tangent plane. Default zero (a fresh contact).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct HertzHistory<D: Dim> {
    /// Tangential displacement `xi`, m (the spring force on `i` is `-S_t xi`).
    pub shear_displacement: D::Vector,
}

impl<D: Dim> ContactLaw<D> for HertzMindlin {
    type Params = HertzParams;
    type History = HertzHistory<D>;

    fn pair_params(
        &self,
        a: &Material,
        b: Option<&Material>,
        pair: &PairProperties,
    ) -> Result<HertzParams, ContactError> {
        let ea = checked_elastic(a)?;
        let eb = b.map(checked_elastic).transpose()?;
        let p = HertzParams {
            e_star: effective_youngs_modulus(ea, eb),
            g_star: effective_shear_modulus(ea, eb),
            friction: check_non_negative("friction", pair.friction)?,
            damping: self.dashpot.resolve(Some(pair.restitution), TSUJI_FACTOR)?,
            allow_tension: self.allow_tension,
            cap: self.cap,
        };
        p.validate()?;
        Ok(p)
    }

    #[inline(always)]
    fn compute(
        &self,
        p: &HertzParams,
        input: &ContactInput<D>,
        history: &mut HertzHistory<D>,
    ) -> ContactOutput<D> {
        let n = input.normal;
        let dt = input.dt;
        let m = input.effective_mass;
        let d = input.overlap;
        let vn = input.relative_velocity.dot(n);
        let vt = input.relative_velocity - n * vn;
        let (s_n, s_t) = p.stiffness(input.effective_radius, d);

        // 4/3 E* sqrt(R d) d = (2/3) S_n d
        let f_el = 2.0 / 3.0 * s_n * d;
        let f_raw = f_el + p.damping.normal_coefficient(m, s_n) * vn;
        let f_n = if p.allow_tension {
            f_raw
        } else {
            f_raw.max(0.0)
        };
        let damping_n = ((f_n - f_el) * vn * dt).max(0.0);

        let xi = rotate_into_plane(history.shear_displacement, n);
        let before = xi * (-s_t);
        let trial = before - vt * (s_t * dt);
        let c_t = p.damping.shear_coefficient(m, s_t);
        let t = tangential(
            p.cap, before, trial, vt, c_t, s_t, p.friction, f_n, f_el, dt,
        );
        // S_t > 0 whenever d R > 0; guard the underflow case
        let inv = if s_t > 0.0 { -1.0 / s_t } else { 0.0 };
        history.shear_displacement = t.spring * inv;

        ContactOutput {
            force: t.force - n * f_n,
            normal_force: f_n,
            rolling_torque: D::AngVector::ZERO,
            // 8/15 E* sqrt(R) d^(5/2) = (2/5) f_el d
            elastic_energy: 0.4 * f_el * d + t.elastic,
            damping_dissipation: damping_n + t.damping,
            slip_dissipation: t.slip,
            rolling_dissipation: 0.0,
        }
    }

    #[inline]
    fn swap_history(history: &HertzHistory<D>) -> HertzHistory<D> {
        HertzHistory {
            shear_displacement: -history.shear_displacement,
        }
    }

    #[inline]
    fn max_stiffness(&self, p: &HertzParams, effective_radius: f64, overlap: f64) -> f64 {
        let (s_n, s_t) = p.stiffness(effective_radius, overlap);
        s_n.max(s_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{DVec3, D3};

    fn mat(e: f64, nu: f64) -> Material {
        Material::new("m", 2500.0)
            .unwrap()
            .with_elastic(e, nu)
            .unwrap()
    }

    /// E*, G* of identical spheres: E/(2(1-nu^2)), E/(4(2-nu)(1+nu)); rigid wall drops b's term.
    /// Exact to 1e-12 relative.
    #[test]
    fn effective_moduli() {
        let law = HertzMindlin::new();
        let pair = PairProperties::new(0.3, 1.0, 0.0).unwrap();
        let a = mat(1e7, 0.3);
        let p = <HertzMindlin as ContactLaw<D3>>::pair_params(&law, &a, Some(&a), &pair).unwrap();
        assert!((p.e_star / (1e7 / (2.0 * 0.91)) - 1.0).abs() < 1e-12);
        assert!((p.g_star / (1e7 / (4.0 * 1.7 * 1.3)) - 1.0).abs() < 1e-12);
        let w = <HertzMindlin as ContactLaw<D3>>::pair_params(&law, &a, None, &pair).unwrap();
        assert!((w.e_star / (1e7 / 0.91) - 1.0).abs() < 1e-12);
        assert!((w.g_star - 2.0 * p.g_star).abs() < 1e-6);
        // S_n = 2 E* sqrt(R d), S_t = 8 G* sqrt(R d)
        let (sn, st) = w.stiffness(0.01, 1e-4);
        assert!(
            (sn - 2.0 * w.e_star * 1e-3).abs() < 1e-6 && (st - 8.0 * w.g_star * 1e-3).abs() < 1e-6
        );
        assert_eq!(
            <HertzMindlin as ContactLaw<D3>>::max_stiffness(&law, &w, 0.01, 1e-4),
            sn.max(st)
        );
    }

    /// Bad Young's modulus, Poisson's ratio, friction and restitution are rejected by name.
    #[test]
    fn rejects_bad_fields() {
        let law = HertzMindlin::new();
        let pair = PairProperties::new(0.3, 1.0, 0.0).unwrap();
        for (e, nu, field) in [
            (0.0, 0.3, "youngs_modulus = 0"),
            (f64::NAN, 0.3, "youngs_modulus = NaN"),
            (1e7, 0.5, "poisson_ratio = 0.5"),
            (1e7, -1.0, "poisson_ratio = -1"),
            (1e7, f64::NAN, "poisson_ratio = NaN"),
        ] {
            let mut m = mat(1e7, 0.3);
            m.youngs_modulus = e;
            m.poisson_ratio = nu;
            let err = <HertzMindlin as ContactLaw<D3>>::pair_params(
                &law,
                &mat(1e7, 0.3),
                Some(&m),
                &pair,
            )
            .unwrap_err();
            assert!(err.to_string().contains(field), "{err}");
        }
        let bad = PairProperties {
            friction: -1.0,
            ..pair
        };
        assert!(
            <HertzMindlin as ContactLaw<D3>>::pair_params(&law, &mat(1e7, 0.3), None, &bad)
                .is_err()
        );
        let bad = PairProperties {
            restitution: 2.0,
            ..pair
        };
        assert!(
            <HertzMindlin as ContactLaw<D3>>::pair_params(&law, &mat(1e7, 0.3), None, &bad)
                .is_err()
        );
        assert!(HertzParams::direct(-1.0, 1.0, 0.1, DashpotSpec::None).is_err());
        assert!(HertzParams::direct(1.0, 0.0, 0.1, DashpotSpec::None).is_err());
        assert!(HertzParams::direct(1.0, 1.0, f64::NAN, DashpotSpec::None).is_err());
    }

    /// Tsuji damping: c_n = 2 sqrt(5/6) beta sqrt(S_n m*), beta from e (LIGGGHTS hertz). 1e-12.
    #[test]
    fn tsuji_damping_coefficient() {
        let p = HertzParams::direct(1e7, 4e6, 0.3, DashpotSpec::Restitution(0.5)).unwrap();
        let l = 0.5f64.ln();
        let beta = -l / (l * l + std::f64::consts::PI.powi(2)).sqrt();
        let (sn, _) = p.stiffness(0.01, 1e-4);
        let expect = 2.0 * (5.0f64 / 6.0).sqrt() * beta * (sn * 0.01).sqrt();
        assert!((p.damping.normal_coefficient(0.01, sn) / expect - 1.0).abs() < 1e-12);
        // the normal force then includes it
        let law = HertzMindlin::new();
        let mut h = HertzHistory::<D3>::default();
        let input = ContactInput::<D3> {
            normal: DVec3::Z,
            overlap: 1e-4,
            relative_velocity: DVec3::new(0.0, 0.0, 0.2),
            relative_omega: DVec3::ZERO,
            effective_mass: 0.01,
            effective_radius: 0.01,
            dt: 1e-6,
        };
        let out = law.compute(&p, &input, &mut h);
        let f_el = 4.0 / 3.0 * 1e7 * 1e-3 * 1e-4;
        assert!((out.normal_force - (f_el + expect * 0.2)).abs() < 1e-9);
    }
}
