//! Checks of single flag values, so that a value wrong on its own stops the program with exit status 2 and a
//! message naming the flag and the value.
//!
//! Two kinds:
//! - checks on parsed values (`positive("--radius", r)?`), returning [`ExperimentError::BadFlag`], for programs
//!   that validate after parsing, or whose rule depends on another flag (the length of `--spin` depends on
//!   `--dim`);
//! - clap value parsers ([`parse_positive`], [`parse_non_negative`], [`parse_finite`], [`parse_list`]), for
//!   `#[arg(value_parser = parse_positive)]`, so clap itself refuses the value with exit status 2.

use crate::error::{ExperimentError, Result};
use std::fmt::Display;

/// `v` if it is finite and > 0, else [`ExperimentError::BadFlag`] naming `flag` and `v`.
pub fn positive(flag: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ExperimentError::bad_flag(
            flag,
            v,
            "must be a finite number > 0",
        ))
    }
}

/// `v` if it is finite and >= 0, else [`ExperimentError::BadFlag`].
pub fn non_negative(flag: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ExperimentError::bad_flag(
            flag,
            v,
            "must be a finite number >= 0",
        ))
    }
}

/// `v` if it is finite (not NaN, not infinite), else [`ExperimentError::BadFlag`].
pub fn finite(flag: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ExperimentError::bad_flag(
            flag,
            v,
            "must be a finite number",
        ))
    }
}

/// `v` if `lo < v <= hi`, else [`ExperimentError::BadFlag`]; e.g. a restitution in (0, 1].
pub fn in_range_open_closed(flag: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v > lo && v <= hi {
        Ok(v)
    } else {
        Err(ExperimentError::bad_flag(
            flag,
            v,
            format!("must be in ({lo}, {hi}]"),
        ))
    }
}

/// `v` if `lo <= v <= hi`, else [`ExperimentError::BadFlag`]; e.g. a Poisson ratio in [0, 0.5].
pub fn in_range_closed(flag: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(ExperimentError::bad_flag(
            flag,
            v,
            format!("must be in [{lo}, {hi}]"),
        ))
    }
}

/// `v` if `lo < v < hi`, else [`ExperimentError::BadFlag`].
pub fn in_range_open(flag: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v > lo && v < hi {
        Ok(v)
    } else {
        Err(ExperimentError::bad_flag(
            flag,
            v,
            format!("must be in ({lo}, {hi})"),
        ))
    }
}

/// `n` if it is at least 1, else [`ExperimentError::BadFlag`]; for counts such as `--steps`.
pub fn positive_count<T: PartialOrd + From<u8> + Display + Copy>(flag: &str, n: T) -> Result<T> {
    if n >= T::from(1u8) {
        Ok(n)
    } else {
        Err(ExperimentError::bad_flag(flag, n, "must be at least 1"))
    }
}

/// Parses a comma-separated list of exactly `count` finite numbers: `--spin 1,2,3`. Spaces around the
/// numbers are allowed.
pub fn vector(flag: &str, s: &str, count: usize) -> Result<Vec<f64>> {
    let values = parse_list(s).map_err(|reason| ExperimentError::bad_flag(flag, s, reason))?;
    if values.len() != count {
        let noun = if count == 1 { "number" } else { "numbers" };
        return Err(ExperimentError::bad_flag(
            flag,
            s,
            format!(
                "expected {count} comma-separated {noun}, got {}",
                values.len()
            ),
        ));
    }
    Ok(values)
}

/// Parses a vector with one component per dimension (`dim` = 2 or 3): a velocity `vx,vy[,vz]`.
pub fn dim_vector(flag: &str, s: &str, dim: u8) -> Result<Vec<f64>> {
    vector(flag, s, usize::from(dim))
}

/// Parses an angular velocity or other pseudo-vector: one number in 2D (about the out-of-plane axis,
/// counter-clockwise positive), `wx,wy,wz` in 3D.
pub fn spin_vector(flag: &str, s: &str, dim: u8) -> Result<Vec<f64>> {
    vector(flag, s, if dim == 2 { 1 } else { 3 })
}

/// Parses a vector of `dim` finite components into a fixed-size array padded with zeros: in 2D `[x, y, 0]`.
/// Handy for building a `glam::DVec3` or `DVec2` from the first components.
pub fn dim_vector3(flag: &str, s: &str, dim: u8) -> Result<[f64; 3]> {
    let v = dim_vector(flag, s, dim)?;
    let mut out = [0.0; 3];
    out[..v.len()].copy_from_slice(&v);
    Ok(out)
}

/// clap value parser: a finite number > 0. Use as `#[arg(long, value_parser = parse_positive)]`.
pub fn parse_positive(s: &str) -> std::result::Result<f64, String> {
    let v = parse_finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err("must be > 0".into())
    }
}

/// clap value parser: a finite number >= 0.
pub fn parse_non_negative(s: &str) -> std::result::Result<f64, String> {
    let v = parse_finite(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err("must be >= 0".into())
    }
}

/// clap value parser: a finite number (NaN and infinities refused).
pub fn parse_finite(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| "not a number".to_string())?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err("must be finite".into())
    }
}

/// clap value parser: an integer count >= 1, such as `--threads` or `--steps`.
pub fn parse_count(s: &str) -> std::result::Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| "not a whole number".to_string())?;
    if n >= 1 {
        Ok(n)
    } else {
        Err("must be at least 1".into())
    }
}

/// A comma-separated list of finite numbers, any count; the parser under [`vector`]. clap's derive reads a
/// field of type `Vec<_>` as a repeated flag, so programs keep a list flag such as `--spin` as `String` and
/// call [`vector`], [`dim_vector`] or [`spin_vector`] on it once `--dim` is known.
pub fn parse_list(s: &str) -> std::result::Result<Vec<f64>, String> {
    if s.trim().is_empty() {
        return Err("empty list".into());
    }
    s.split(',')
        .map(|part| {
            parse_finite(part).map_err(|reason| format!("component '{}' {reason}", part.trim()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_bad_flag(r: Result<impl std::fmt::Debug>, flag: &str, value: &str) {
        match r {
            Err(e @ ExperimentError::BadFlag { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(flag) && msg.contains(value), "{msg}");
                assert_eq!(e.exit_code(), 2);
            }
            other => panic!("expected BadFlag, got {other:?}"),
        }
    }

    #[test]
    fn scalar_checks() {
        assert_eq!(positive("--radius", 0.01).unwrap(), 0.01);
        is_bad_flag(positive("--radius", -0.5), "--radius", "-0.5");
        is_bad_flag(positive("--radius", 0.0), "--radius", "0");
        is_bad_flag(positive("--radius", f64::NAN), "--radius", "NaN");
        assert_eq!(non_negative("--friction", 0.0).unwrap(), 0.0);
        is_bad_flag(
            non_negative("--friction", -1e-9),
            "--friction",
            "-0.000000001",
        );
        is_bad_flag(finite("--spin", f64::INFINITY), "--spin", "inf");
    }

    #[test]
    fn restitution_range_is_open_closed() {
        assert_eq!(
            in_range_open_closed("--restitution", 1.0, 0.0, 1.0).unwrap(),
            1.0
        );
        assert!(in_range_open_closed("--restitution", 0.5, 0.0, 1.0).is_ok());
        is_bad_flag(
            in_range_open_closed("--restitution", 0.0, 0.0, 1.0),
            "--restitution",
            "0",
        );
        is_bad_flag(
            in_range_open_closed("--restitution", 1.1, 0.0, 1.0),
            "--restitution",
            "1.1",
        );
        is_bad_flag(
            in_range_open_closed("--restitution", f64::NAN, 0.0, 1.0),
            "--restitution",
            "NaN",
        );
        assert!(in_range_closed("--poisson", 0.5, 0.0, 0.5).is_ok());
        assert!(in_range_open("--poisson", 0.5, 0.0, 0.5).is_err());
    }

    #[test]
    fn counts() {
        assert_eq!(positive_count("--steps", 5u64).unwrap(), 5);
        is_bad_flag(positive_count("--steps", 0u64), "--steps", "0");
        assert_eq!(parse_count("4").unwrap(), 4);
        assert!(parse_count("0").is_err());
        assert!(parse_count("-1").is_err());
        assert!(parse_count("two").is_err());
    }

    #[test]
    fn vectors_have_the_count_of_the_dimension() {
        assert_eq!(
            spin_vector("--spin", "1, 2,3", 3).unwrap(),
            vec![1.0, 2.0, 3.0]
        );
        assert_eq!(spin_vector("--spin", "-4", 2).unwrap(), vec![-4.0]);
        is_bad_flag(spin_vector("--spin", "1,2", 3), "--spin", "1,2");
        is_bad_flag(spin_vector("--spin", "1,2,3", 2), "--spin", "1,2,3");
        is_bad_flag(spin_vector("--spin", "1,x,3", 3), "--spin", "1,x,3");
        is_bad_flag(spin_vector("--spin", "", 2), "--spin", "");
        assert_eq!(dim_vector("--box", "1,2", 2).unwrap(), vec![1.0, 2.0]);
        assert_eq!(dim_vector3("--box", "1,2", 2).unwrap(), [1.0, 2.0, 0.0]);
        assert_eq!(vector("--inertia", "1,2,3", 3).unwrap().len(), 3);
        assert!(vector("--orientation", "1,0,0", 4).is_err());
    }

    #[test]
    fn clap_parsers() {
        assert_eq!(parse_positive("2e-6").unwrap(), 2e-6);
        assert!(parse_positive("0").is_err());
        assert!(parse_positive("nan").is_err());
        assert!(parse_positive("abc").is_err());
        assert_eq!(parse_non_negative("0").unwrap(), 0.0);
        assert!(parse_non_negative("-1").is_err());
        assert!(parse_finite("inf").is_err());
        assert_eq!(parse_list("1,2.5,-3").unwrap(), vec![1.0, 2.5, -3.0]);
        assert!(parse_list("1,,3").is_err());
    }
}
