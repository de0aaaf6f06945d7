//! [`Metric`] values of `report.json` and the naming rule for metrics: snake_case, the SI unit as suffix.

use serde::{Deserialize, Serialize};

/// A measured result: a number, an array of numbers, or null where the quantity is undefined (the impact
/// program's `tangential_restitution` when the tangential speed before was 0).
///
/// Serialised untagged, as the bare JSON number, array or `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Metric {
    /// One number, in the unit its name ends with.
    Number(f64),
    /// Numbers, such as a vector (`velocity_after_m_per_s`) or a time series (`mass_vs_time_kg`).
    Array(Vec<f64>),
    /// Undefined for this run.
    Null,
}

impl Metric {
    /// The number, if this is [`Metric::Number`].
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Metric::Number(v) => Some(*v),
            _ => None,
        }
    }

    /// The numbers, if this is [`Metric::Array`].
    pub fn as_array(&self) -> Option<&[f64]> {
        match self {
            Metric::Array(v) => Some(v),
            _ => None,
        }
    }

    /// Whether every number in it is finite (true for [`Metric::Null`]). JSON has no NaN or infinity:
    /// serde_json would write them as `null`, hiding a failed run, so [`crate::Report::validate`] refuses them.
    pub fn is_finite(&self) -> bool {
        match self {
            Metric::Number(v) => v.is_finite(),
            Metric::Array(v) => v.iter().all(|x| x.is_finite()),
            Metric::Null => true,
        }
    }
}

impl From<f64> for Metric {
    fn from(v: f64) -> Self {
        Metric::Number(v)
    }
}

impl From<Vec<f64>> for Metric {
    fn from(v: Vec<f64>) -> Self {
        Metric::Array(v)
    }
}

impl From<&[f64]> for Metric {
    fn from(v: &[f64]) -> Self {
        Metric::Array(v.to_vec())
    }
}

impl From<Option<f64>> for Metric {
    fn from(v: Option<f64>) -> Self {
        v.map_or(Metric::Null, Metric::Number)
    }
}

/// The unit suffixes of `CONTRACT.md`, longest first so that [`unit_suffix`] finds `_kg_per_s` before `_s`.
/// A metric without one of these is dimensionless. Compound units the contract also uses
/// (`_kg_m2_per_s`, `particle_steps_per_s`) end in one of these, so they pass as well.
pub const UNIT_SUFFIXES: [&str; 12] = [
    "_kg_per_m3",
    "_rad_per_s",
    "_kg_per_s",
    "_m_per_s",
    "_n_per_m",
    "_deg",
    "_kg",
    "_pa",
    "_m",
    "_s",
    "_n",
    "_j",
];

/// Whether `name` is snake_case: lowercase ASCII letters, digits and single underscores, starting with a
/// letter and not ending with an underscore.
pub fn is_snake_case(name: &str) -> bool {
    let bytes = name.as_bytes();
    !bytes.is_empty()
        && bytes[0].is_ascii_lowercase()
        && bytes
            .iter()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || *b == b'_')
        && !name.ends_with('_')
        && !name.contains("__")
}

/// The unit suffix of a metric name, from [`UNIT_SUFFIXES`]; `None` means dimensionless.
pub fn unit_suffix(name: &str) -> Option<&'static str> {
    UNIT_SUFFIXES.into_iter().find(|s| name.ends_with(s))
}

/// Panics in debug builds if `name` is not a valid metric name, with a message listing the unit suffixes.
///
/// Any snake_case name is accepted, since a dimensionless name carries no suffix; the message reminds the
/// author that a dimensional one must end in one of [`UNIT_SUFFIXES`]. [`crate::Report::metric`] and its
/// siblings call it.
#[track_caller]
pub fn debug_assert_metric_name(name: &str) {
    debug_assert!(
        is_snake_case(name),
        "metric name '{name}' is not snake_case; names are snake_case with the unit as suffix, one of {}, \
         or no suffix when dimensionless",
        UNIT_SUFFIXES.join(", ")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serialises_untagged() {
        assert_eq!(serde_json::to_string(&Metric::Number(2.5)).unwrap(), "2.5");
        assert_eq!(
            serde_json::to_string(&Metric::Array(vec![1.0, 2.0])).unwrap(),
            "[1.0,2.0]"
        );
        assert_eq!(serde_json::to_string(&Metric::Null).unwrap(), "null");
        for m in [Metric::Number(-1e-7), Metric::Array(vec![]), Metric::Null] {
            let s = serde_json::to_string(&m).unwrap();
            assert_eq!(serde_json::from_str::<Metric>(&s).unwrap(), m);
        }
    }

    #[test]
    fn snake_case_names() {
        for ok in [
            "flow_rate_kg_per_s",
            "restitution_normal",
            "energy_error",
            "w1_rad_per_s",
        ] {
            assert!(is_snake_case(ok), "{ok}");
        }
        for bad in [
            "FlowRate",
            "flow-rate",
            "_x",
            "x_",
            "a__b",
            "",
            "1x",
            "flow rate",
        ] {
            assert!(!is_snake_case(bad), "{bad}");
        }
    }

    #[test]
    fn unit_suffix_prefers_the_longest() {
        assert_eq!(unit_suffix("flow_rate_kg_per_s"), Some("_kg_per_s"));
        assert_eq!(unit_suffix("velocity_after_m_per_s"), Some("_m_per_s"));
        assert_eq!(unit_suffix("bulk_density_kg_per_m3"), Some("_kg_per_m3"));
        assert_eq!(unit_suffix("contact_duration_s"), Some("_s"));
        assert_eq!(unit_suffix("max_overlap_m"), Some("_m"));
        assert_eq!(unit_suffix("restitution_normal"), None);
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "_kg_per_s")]
    fn debug_assertion_lists_the_suffixes() {
        debug_assert_metric_name("FlowRate");
    }
}
