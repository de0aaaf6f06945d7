//! PFC local damping.

use crate::IntegratorError;
use dem_core::{check_range, VecOps};
use serde::{Deserialize, Serialize};

/// PFC local damping (Coetzee & Els 2009, eq. 3; Itasca PFC manual): on every degree of freedom
/// a force `F_d = -alpha |F| sign(v)` is added to the unbalanced force `F`, component by component,
/// and the same for torque and spin. It removes the fraction `alpha` of the work of the
/// unbalanced force where that work would accelerate, and brings quasi-static systems to rest
/// quickly. It is not physical; the paper uses alpha = 0.7 (quasi-static tests), 0.2 (bucket),
/// 0.1 (silo).
///
/// In free flight the unbalanced force is the weight, so PFC local damping brakes a falling body to
/// `(1 - alpha) g` (0.3 g at 0.7). [`LocalDamping::contacts_only`] exempts bodies that touch nothing
/// (their force is exactly the weight and their torque zero): they fall at g, as a grain poured in
/// air does, while every body in contact is damped as in PFC. It is our option, not PFC's; the
/// default ([`LocalDamping::new`]) damps every body, as PFC does.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalDamping {
    /// Damping coefficient, dimensionless, 0 <= alpha < 1.
    pub alpha: f64,
    /// Damp only bodies with a contact (a force other than their weight, or a torque); default
    /// false (PFC: every body).
    pub contacts_only: bool,
}

impl LocalDamping {
    /// PFC's default coefficient, 0.7 (the paper's value for quasi-static tests).
    pub const PFC_DEFAULT: f64 = 0.7;

    /// Validated: 0 <= alpha < 1.
    pub fn new(alpha: f64) -> Result<Self, IntegratorError> {
        check_range(
            "local_damping_alpha",
            alpha,
            0.0,
            true,
            1.0,
            false,
            "must be in [0, 1)",
        )?;
        Ok(Self {
            alpha,
            contacts_only: false,
        })
    }

    /// The same damping on bodies in contact only: a body whose force is exactly its weight and
    /// whose torque is zero (it touches nothing) is not damped.
    pub fn contacts_only(self) -> Self {
        Self {
            contacts_only: true,
            ..self
        }
    }

    /// The damping force (or torque) for unbalanced force `f` and velocity `v`.
    #[inline]
    pub fn force<V: VecOps>(&self, f: V, v: V) -> V {
        f.abs_elem().mul_elem(v.sign_or_zero()) * (-self.alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn opposes_velocity_per_component() {
        let d = LocalDamping::new(0.7).unwrap();
        let f = d.force(DVec3::new(2.0, -1.0, 4.0), DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(f, DVec3::new(-1.4, -0.7, 0.0));
        assert!((d.force(3.0f64, -1.0) - 2.1).abs() < 1e-15);
        assert!(LocalDamping::new(1.0)
            .unwrap_err()
            .to_string()
            .contains("local_damping_alpha = 1"));
        assert!(LocalDamping::new(-0.1).is_err());
        assert!(LocalDamping::new(0.0).is_ok());
    }
}
