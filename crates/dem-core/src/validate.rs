//! Input validators shared by every crate: each returns the value or an error naming the field.

use crate::{CoreError, VecOps};

/// `value` must be finite.
pub fn check_finite(field: &'static str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::InvalidParameter {
            field,
            value,
            requirement: "must be finite",
        })
    }
}

/// `value` must be finite and > 0.
pub fn check_positive(field: &'static str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::InvalidParameter {
            field,
            value,
            requirement: "must be finite and > 0",
        })
    }
}

/// `value` must be finite and >= 0.
pub fn check_non_negative(field: &'static str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::InvalidParameter {
            field,
            value,
            requirement: "must be finite and >= 0",
        })
    }
}

/// `value` must lie in the range described by `lo`, `hi` and the inclusivity flags.
/// `requirement` is the human-readable form of the range, e.g. `"must be in (0, 1]"`.
pub fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    lo_inclusive: bool,
    hi: f64,
    hi_inclusive: bool,
    requirement: &'static str,
) -> Result<f64, CoreError> {
    let above = if lo_inclusive {
        value >= lo
    } else {
        value > lo
    };
    let below = if hi_inclusive {
        value <= hi
    } else {
        value < hi
    };
    if value.is_finite() && above && below {
        Ok(value)
    } else {
        Err(CoreError::InvalidParameter {
            field,
            value,
            requirement,
        })
    }
}

/// A Poisson's ratio, in (-1, 0.5) (the range where an isotropic solid is stable and
/// compressible).
pub fn check_poisson(value: f64) -> Result<f64, CoreError> {
    check_range(
        "poisson_ratio",
        value,
        -1.0,
        false,
        0.5,
        false,
        "must be in (-1, 0.5)",
    )
}

/// Every component of `v` must be finite.
pub fn check_vector<V: VecOps>(field: &'static str, v: V) -> Result<V, CoreError> {
    if v.is_finite_vec() {
        Ok(v)
    } else {
        Err(CoreError::NonFiniteVector {
            field,
            value: v.to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_field_and_value() {
        let e = check_positive("radius", -0.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid radius = -0.5: must be finite and > 0"
        );
        assert!(check_positive("radius", f64::NAN).is_err());
        assert!(check_non_negative("friction", 0.0).is_ok());
        assert!(check_non_negative("friction", -1e-9).is_err());
        let r = check_range(
            "restitution",
            0.0,
            0.0,
            false,
            1.0,
            true,
            "must be in (0, 1]",
        );
        assert!(r.unwrap_err().to_string().contains("restitution = 0"));
        assert!(check_range("restitution", 1.0, 0.0, false, 1.0, true, "").is_ok());
        let e = check_vector("position", glam::DVec3::new(0.0, f64::INFINITY, 0.0)).unwrap_err();
        assert!(e.to_string().contains("position"));
    }
}
