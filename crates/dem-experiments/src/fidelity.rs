//! [`Fidelity`]: how large and long a run is, from a one-minute check to the paper's full size.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The size of a run, chosen with `--fidelity` (default [`Fidelity::Standard`]).
///
/// Serialised, parsed and printed as `quick`, `standard`, `paper`, as `report.json` and the command line spell
/// them.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// At most 60 s of wall time on 2 cores: a smoke test of the whole pipeline, numbers only roughly right.
    Quick,
    /// At most 15 min of wall time on 2 cores: the default, sized so the metrics are meaningful.
    #[default]
    Standard,
    /// The paper's full size, however long it takes.
    Paper,
}

impl Fidelity {
    /// All three, smallest first.
    pub const ALL: [Fidelity; 3] = [Fidelity::Quick, Fidelity::Standard, Fidelity::Paper];

    /// The lowercase name: `quick`, `standard` or `paper`.
    pub fn as_str(self) -> &'static str {
        match self {
            Fidelity::Quick => "quick",
            Fidelity::Standard => "standard",
            Fidelity::Paper => "paper",
        }
    }

    /// Picks the value for this fidelity: `fidelity.choose(2_000, 12_000, 48_000)` for a particle count.
    pub fn choose<T>(self, quick: T, standard: T, paper: T) -> T {
        match self {
            Fidelity::Quick => quick,
            Fidelity::Standard => standard,
            Fidelity::Paper => paper,
        }
    }

    /// The contract's wall-time budget on 2 cores, in seconds: 60 for quick, 900 for standard, none for paper.
    /// Programs size their runs to stay well inside it.
    pub fn wall_budget_s(self) -> Option<f64> {
        match self {
            Fidelity::Quick => Some(60.0),
            Fidelity::Standard => Some(900.0),
            Fidelity::Paper => None,
        }
    }

    /// Scales a paper-size count down by `factor` per fidelity level below paper (standard: `paper / factor`,
    /// quick: `paper / factor^2`), never below `min`. For sizes that follow one rule rather than a table.
    pub fn scale_count(self, paper: usize, factor: usize, min: usize) -> usize {
        let factor = factor.max(1);
        let n = match self {
            Fidelity::Paper => paper,
            Fidelity::Standard => paper / factor,
            Fidelity::Quick => paper / factor.saturating_mul(factor),
        };
        n.max(min)
    }
}

impl fmt::Display for Fidelity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Fidelity {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Fidelity::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| format!("unknown fidelity '{s}': expected quick, standard or paper"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serde_names_are_lowercase() {
        for f in Fidelity::ALL {
            let json = serde_json::to_string(&f).unwrap();
            assert_eq!(json, format!("\"{}\"", f.as_str()));
            assert_eq!(serde_json::from_str::<Fidelity>(&json).unwrap(), f);
            assert_eq!(f.as_str().parse::<Fidelity>().unwrap(), f);
        }
        assert!("Quick".parse::<Fidelity>().is_err());
    }

    #[test]
    fn default_is_standard() {
        assert_eq!(Fidelity::default(), Fidelity::Standard);
    }

    #[test]
    fn choose_and_scale() {
        assert_eq!(Fidelity::Quick.choose(1, 2, 3), 1);
        assert_eq!(Fidelity::Paper.choose(1, 2, 3), 3);
        assert_eq!(Fidelity::Paper.scale_count(40_000, 4, 100), 40_000);
        assert_eq!(Fidelity::Standard.scale_count(40_000, 4, 100), 10_000);
        assert_eq!(Fidelity::Quick.scale_count(40_000, 4, 100), 2_500);
        assert_eq!(Fidelity::Quick.scale_count(400, 4, 100), 100);
    }
}
