//! Viscous dashpots: how they are specified ([`DashpotSpec`]) and their resolved form
//! ([`Dashpot`]).

use crate::closed_form::damping_ratio_from_restitution;
use crate::ContactError;
use dem_core::{check_non_negative, check_range};
use serde::{Deserialize, Serialize};

/// How a law sets its normal and shear dashpots.
///
/// Every form resolves to a [`Dashpot`], whose coefficient (N s/m) for a spring of stiffness
/// `k` (N/m) and a contact of effective mass `m*` (kg) is `c = 2 zeta sqrt(m* k) + m* gamma`.
/// The dashpot force on body `i` is `-c v` with `v` the normal or tangential part of the
/// relative velocity of `i` with respect to `j` at the contact.
///
/// Default: [`DashpotSpec::PairRestitution`], so a material pair with the default restitution
/// of 1 is undamped, and a pair with measured restitution gets it without further set-up.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum DashpotSpec {
    /// No dashpot (`c = 0`).
    None,
    /// From the restitution `e` of the material pair ([`dem_core::PairProperties::restitution`]):
    /// linear law `zeta = -ln e / sqrt(pi^2 + ln^2 e)` (exact for the linear spring-dashpot with
    /// tension allowed); Hertz-Mindlin `zeta = sqrt(5/6) (-ln e / sqrt(pi^2 + ln^2 e))`
    /// (Tsuji et al. 1992, as LIGGGHTS `hertz`). The same ratio acts in shear, with the shear
    /// stiffness. Not available with the `direct` constructors (no pair there).
    #[default]
    PairRestitution,
    /// As [`DashpotSpec::PairRestitution`] with an explicit restitution, in (0, 1].
    Restitution(f64),
    /// Critical damping ratios (dimensionless, >= 0): `c = 2 zeta sqrt(m* k)`, `k` the normal
    /// stiffness for `normal` and the shear stiffness for `shear` (Hertz: the tangent
    /// stiffnesses `S_n`, `S_t` at the current overlap).
    Ratio {
        /// Normal critical damping ratio, >= 0 (1 = critically damped).
        normal: f64,
        /// Shear critical damping ratio, >= 0.
        shear: f64,
    },
    /// Mass-proportional damping as LAMMPS/LIGGGHTS `gran/hooke/history` (`gamma_n`,
    /// `gamma_t`, 1/s, >= 0): `c = m* gamma`. The peer benchmark uses `gamma_n = 6657.938`,
    /// `gamma_t = 3328.969`.
    MassProportional {
        /// Normal damping rate, 1/s, >= 0.
        gamma_n: f64,
        /// Tangential damping rate, 1/s, >= 0.
        gamma_t: f64,
    },
}

/// Resolved dashpot coefficients: `c = 2 zeta sqrt(m* k) + m* gamma` (N s/m) in each direction.
/// Default: no damping.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Dashpot {
    /// Normal critical damping ratio `zeta_n` (dimensionless, >= 0).
    pub ratio_normal: f64,
    /// Shear critical damping ratio `zeta_t` (dimensionless, >= 0).
    pub ratio_shear: f64,
    /// Normal mass-proportional rate `gamma_n`, 1/s (>= 0).
    pub gamma_normal: f64,
    /// Shear mass-proportional rate `gamma_t`, 1/s (>= 0).
    pub gamma_shear: f64,
}

impl Dashpot {
    /// No damping.
    pub const NONE: Dashpot = Dashpot {
        ratio_normal: 0.0,
        ratio_shear: 0.0,
        gamma_normal: 0.0,
        gamma_shear: 0.0,
    };

    /// Normal dashpot coefficient, N s/m, for effective mass `m` (kg) and normal stiffness `k`
    /// (N/m).
    #[inline]
    pub fn normal_coefficient(&self, m: f64, k: f64) -> f64 {
        // the branch is the same for every contact of a pair type: it skips a square root
        let viscous = if self.ratio_normal != 0.0 {
            2.0 * self.ratio_normal * (m * k).sqrt()
        } else {
            0.0
        };
        viscous + m * self.gamma_normal
    }

    /// Shear dashpot coefficient, N s/m, for effective mass `m` (kg) and shear stiffness `k`
    /// (N/m).
    #[inline]
    pub fn shear_coefficient(&self, m: f64, k: f64) -> f64 {
        let viscous = if self.ratio_shear != 0.0 {
            2.0 * self.ratio_shear * (m * k).sqrt()
        } else {
            0.0
        };
        viscous + m * self.gamma_shear
    }

    /// Normal and shear coefficients at once, N s/m: the same values as
    /// [`Dashpot::normal_coefficient`] with `kn` and [`Dashpot::shear_coefficient`] with `ks`
    /// (N/m), bit for bit. The square roots of the ratio terms sit behind one branch, which
    /// the compiler keeps as a branch (two one-sided branches it turns into selects that
    /// compute both roots for every contact, also where both ratios are 0).
    #[inline]
    pub fn coefficients(&self, m: f64, kn: f64, ks: f64) -> (f64, f64) {
        let (mut cn, mut ct) = (m * self.gamma_normal, m * self.gamma_shear);
        if self.ratio_normal != 0.0 || self.ratio_shear != 0.0 {
            // a zero ratio adds +0.0 (m, k, gamma >= 0): the sums keep their bits
            cn += 2.0 * self.ratio_normal * (m * kn).sqrt();
            ct += 2.0 * self.ratio_shear * (m * ks).sqrt();
        }
        (cn, ct)
    }

    /// Checks every field is finite and >= 0.
    pub fn validate(&self) -> Result<(), ContactError> {
        check_non_negative("damping ratio_normal", self.ratio_normal)?;
        check_non_negative("damping ratio_shear", self.ratio_shear)?;
        check_non_negative("damping gamma_normal", self.gamma_normal)?;
        check_non_negative("damping gamma_shear", self.gamma_shear)?;
        Ok(())
    }
}

/// Checks a restitution coefficient: in (0, 1].
pub(crate) fn check_restitution(e: f64) -> Result<f64, ContactError> {
    Ok(check_range(
        "restitution",
        e,
        0.0,
        false,
        1.0,
        true,
        "must be in (0, 1]",
    )?)
}

impl DashpotSpec {
    /// Checks the numbers the spec holds (ratios and rates >= 0, restitution in (0, 1]).
    pub fn validate(&self) -> Result<(), ContactError> {
        self.resolve(Some(1.0), 1.0).map(|_| ())
    }

    /// Resolves the spec. `pair_restitution` is the pair's restitution (`None` where no pair is
    /// known); `restitution_scale` multiplies the ratio obtained from a restitution (1 for the
    /// linear law, sqrt(5/6) for Hertz-Mindlin).
    pub(crate) fn resolve(
        &self,
        pair_restitution: Option<f64>,
        restitution_scale: f64,
    ) -> Result<Dashpot, ContactError> {
        let from_e = |e: f64| -> Result<Dashpot, ContactError> {
            let z = restitution_scale * damping_ratio_from_restitution(check_restitution(e)?);
            Ok(Dashpot {
                ratio_normal: z,
                ratio_shear: z,
                ..Dashpot::NONE
            })
        };
        let d = match *self {
            DashpotSpec::None => Dashpot::NONE,
            DashpotSpec::PairRestitution => {
                from_e(pair_restitution.ok_or(ContactError::PairRestitutionUnavailable)?)?
            }
            DashpotSpec::Restitution(e) => from_e(e)?,
            DashpotSpec::Ratio { normal, shear } => Dashpot {
                ratio_normal: check_non_negative("damping ratio normal", normal)?,
                ratio_shear: check_non_negative("damping ratio shear", shear)?,
                ..Dashpot::NONE
            },
            DashpotSpec::MassProportional { gamma_n, gamma_t } => Dashpot {
                gamma_normal: check_non_negative("gamma_n", gamma_n)?,
                gamma_shear: check_non_negative("gamma_t", gamma_t)?,
                ..Dashpot::NONE
            },
        };
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `coefficients` gives the bits of the two one-sided functions, for every kind of spec.
    #[test]
    fn coefficients_match_the_one_sided_functions() {
        let dashpots = [
            Dashpot::NONE,
            DashpotSpec::Restitution(0.4).resolve(None, 1.0).unwrap(),
            Dashpot {
                ratio_shear: 0.0,
                ..DashpotSpec::Restitution(0.7).resolve(None, 1.0).unwrap()
            },
            DashpotSpec::MassProportional {
                gamma_n: 6657.938,
                gamma_t: 3328.969,
            }
            .resolve(None, 1.0)
            .unwrap(),
            Dashpot {
                ratio_normal: 0.0,
                ratio_shear: 0.3,
                gamma_normal: 12.5,
                gamma_shear: 0.0,
            },
        ];
        for d in dashpots {
            for (m, kn, ks) in [
                (4.2e-5, 1e4, 2857.142857),
                (0.3, 2e6, 1.5e6),
                (1.0, 1.0, 0.0),
            ] {
                let (cn, ct) = d.coefficients(m, kn, ks);
                assert_eq!(cn.to_bits(), d.normal_coefficient(m, kn).to_bits(), "{d:?}");
                assert_eq!(ct.to_bits(), d.shear_coefficient(m, ks).to_bits(), "{d:?}");
            }
        }
    }

    #[test]
    fn resolves_and_rejects() {
        // e = 1 is undamped
        let d = DashpotSpec::Restitution(1.0).resolve(None, 1.0).unwrap();
        assert_eq!(d, Dashpot::NONE);
        let d = DashpotSpec::PairRestitution
            .resolve(Some(0.5), 1.0)
            .unwrap();
        assert!((d.ratio_normal - 0.2154537).abs() < 1e-6 && d.ratio_shear == d.ratio_normal);
        assert_eq!(
            DashpotSpec::PairRestitution.resolve(None, 1.0),
            Err(ContactError::PairRestitutionUnavailable)
        );
        let e = DashpotSpec::Restitution(0.0)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("restitution = 0"), "{e}");
        assert!(DashpotSpec::Restitution(1.01).validate().is_err());
        assert!(DashpotSpec::Restitution(f64::NAN).validate().is_err());
        let e = DashpotSpec::Ratio {
            normal: -0.1,
            shear: 0.0,
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("normal = -0.1"), "{e}");
        assert!(DashpotSpec::Ratio {
            normal: 0.1,
            shear: f64::NAN
        }
        .validate()
        .is_err());
        let e = DashpotSpec::MassProportional {
            gamma_n: -1.0,
            gamma_t: 0.0,
        }
        .validate();
        assert!(e.unwrap_err().to_string().contains("gamma_n = -1"));
        assert!(DashpotSpec::MassProportional {
            gamma_n: 1.0,
            gamma_t: -1.0
        }
        .validate()
        .is_err());
        let mut bad = Dashpot::NONE;
        bad.gamma_shear = f64::INFINITY;
        assert!(bad.validate().is_err());
    }

    #[test]
    fn mass_proportional_coefficient_is_m_gamma() {
        // LAMMPS gran/hooke/history: F = m_eff gamma_n v_n
        let d = DashpotSpec::MassProportional {
            gamma_n: 6657.938,
            gamma_t: 3328.969,
        }
        .resolve(None, 1.0)
        .unwrap();
        let m = 8.37758e-5 / 2.0;
        assert!((d.normal_coefficient(m, 1e4) - m * 6657.938).abs() < 1e-15);
        assert!((d.shear_coefficient(m, 2857.0) - m * 3328.969).abs() < 1e-15);
    }
}
