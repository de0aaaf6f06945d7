//! Stable time step.

use crate::IntegratorError;
use dem_core::{check_positive, check_range};

/// A validated time step and the stable limit it was checked against.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TimeStep {
    /// The step, s.
    pub dt: f64,
    /// The stable limit of the scene, s (e.g. `2 sqrt(m*/k)` for a linear contact).
    pub limit: f64,
}

impl TimeStep {
    /// The default safety factor, 0.1: about 16 steps per undamped linear contact
    /// (`t_c = pi sqrt(m*/k)` against `dt = 0.1 x 2 sqrt(m*/k)`), the low end of the 10-50
    /// steps per contact DEM practice asks for. It leaves room for the shorter rotational limit
    /// of the shear spring (`2 sqrt(m/(7 k_s))` for two equal spheres) and for multi-contact
    /// stiffening; the energy error of one collision is then about 1 %.
    pub const DEFAULT_SAFETY: f64 = 0.1;

    /// `dt = safety * limit`, safety in (0, 1].
    pub fn from_limit(limit: f64, safety: f64) -> Result<Self, IntegratorError> {
        check_positive("stable_time_step", limit)?;
        check_range(
            "safety_factor",
            safety,
            0.0,
            false,
            1.0,
            true,
            "must be in (0, 1]",
        )?;
        Ok(Self {
            dt: safety * limit,
            limit,
        })
    }

    /// Checks a requested `dt` (> 0) against the stable `limit`; `reason` says what sets the limit.
    pub fn checked(dt: f64, limit: f64, reason: &str) -> Result<Self, IntegratorError> {
        check_positive("dt", dt)?;
        check_positive("stable_time_step", limit)?;
        if dt > limit {
            return Err(IntegratorError::UnstableTimeStep {
                dt,
                limit,
                reason: reason.to_string(),
            });
        }
        Ok(Self { dt, limit })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_dt_above_limit_naming_both() {
        let e = TimeStep::checked(2e-5, 1e-5, "linear kn = 1e4 N/m").unwrap_err();
        let s = e.to_string();
        assert!(s.contains("2e-5") && s.contains("1e-5"), "{s}");
        assert!(TimeStep::checked(1e-5, 1e-5, "").is_ok());
        assert!(TimeStep::checked(-1.0, 1e-5, "")
            .unwrap_err()
            .to_string()
            .contains("dt = -1"));
        assert!(TimeStep::checked(f64::NAN, 1e-5, "").is_err());
        let t = TimeStep::from_limit(1e-4, 0.2).unwrap();
        assert!((t.dt - 2e-5).abs() < 1e-20);
        assert!(TimeStep::from_limit(1e-4, 1.5).is_err());
    }
}
