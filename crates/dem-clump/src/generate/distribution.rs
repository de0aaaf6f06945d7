//! Shape and size distributions.

use crate::{ClumpDim, ClumpError, ClumpTemplate, MassMethod, MassProperties};
use dem_core::{check_positive, Dim};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// The size of a sampled clump: the scale applied to its template.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SizeDistribution {
    /// The template's largest member radius uniform in `[min, max]` (m), the template scaled
    /// with it (the paper's corn: radii from a uniform range).
    UniformRadius {
        /// Smallest radius, m.
        min: f64,
        /// Largest radius, m.
        max: f64,
    },
    /// The sieve size ([`MassProperties::sieve_size`], the second-largest principal extent)
    /// distributed with the piecewise-linear cumulative distribution through the points
    /// (`sizes[k]`, `passing[k]`): the fraction by count passing each sieve, linear in between
    /// (the paper's Figure 21 and its "the distribution between these sizes was assumed to be
    /// linear"). `sizes` ascending (m), `passing` non-decreasing from 0 to 1.
    Sieve {
        /// Sieve apertures, m.
        sizes: Vec<f64>,
        /// Cumulative fraction passing each sieve.
        passing: Vec<f64>,
    },
}

impl SizeDistribution {
    /// A uniform radius range, validated (0 < min <= max).
    pub fn uniform_radius(min: f64, max: f64) -> Result<Self, ClumpError> {
        check_positive("size min radius", min)?;
        check_positive("size max radius", max)?;
        if min > max {
            return Err(ClumpError::InvalidDistribution {
                field: "uniform radius range",
                reason: format!("min {min} > max {max}"),
            });
        }
        Ok(Self::UniformRadius { min, max })
    }

    /// A sieve distribution, validated: at least two sieves, ascending positive sizes, passing
    /// fractions non-decreasing from exactly 0 to exactly 1.
    pub fn sieve(sizes: Vec<f64>, passing: Vec<f64>) -> Result<Self, ClumpError> {
        let bad = |reason: String| ClumpError::InvalidDistribution {
            field: "sieve distribution",
            reason,
        };
        if sizes.len() < 2 || sizes.len() != passing.len() {
            return Err(bad(format!(
                "{} sizes and {} passing fractions (need equal counts >= 2)",
                sizes.len(),
                passing.len()
            )));
        }
        for &s in &sizes {
            check_positive("sieve size", s)?;
        }
        if sizes.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad(format!("sizes {sizes:?} must be strictly ascending")));
        }
        if passing.windows(2).any(|w| w[1] < w[0])
            || passing[0] != 0.0
            || *passing.last().unwrap() != 1.0
            || passing.iter().any(|p| !p.is_finite())
        {
            return Err(bad(format!(
                "passing fractions {passing:?} must rise from 0 to 1"
            )));
        }
        Ok(Self::Sieve { sizes, passing })
    }

    /// Draws a size (m): a radius or a sieve size, as the variant says.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let u: f64 = rng.random();
        self.quantile(u)
    }

    /// The inverse of [`SizeDistribution::cdf`] at `u` in [0, 1].
    pub fn quantile(&self, u: f64) -> f64 {
        match self {
            Self::UniformRadius { min, max } => min + (max - min) * u,
            Self::Sieve { sizes, passing } => {
                let k = passing
                    .windows(2)
                    .position(|w| u <= w[1] && w[1] > w[0])
                    .unwrap_or(passing.len() - 2);
                let f = (u - passing[k]) / (passing[k + 1] - passing[k]);
                sizes[k] + (sizes[k + 1] - sizes[k]) * f.clamp(0.0, 1.0)
            }
        }
    }

    /// The cumulative distribution at size `x` (m).
    pub fn cdf(&self, x: f64) -> f64 {
        match self {
            Self::UniformRadius { min, max } => {
                if max > min {
                    ((x - min) / (max - min)).clamp(0.0, 1.0)
                } else if x >= *min {
                    1.0
                } else {
                    0.0
                }
            }
            Self::Sieve { sizes, passing } => {
                if x <= sizes[0] {
                    return 0.0;
                }
                for k in 0..sizes.len() - 1 {
                    if x <= sizes[k + 1] {
                        let f = (x - sizes[k]) / (sizes[k + 1] - sizes[k]);
                        return passing[k] + (passing[k + 1] - passing[k]) * f;
                    }
                }
                1.0
            }
        }
    }

    /// The largest size the distribution can draw, m.
    pub fn max_size(&self) -> f64 {
        match self {
            Self::UniformRadius { max, .. } => *max,
            Self::Sieve { sizes, .. } => *sizes.last().unwrap(),
        }
    }

    /// The measure of a clump this distribution is about (largest member radius, or sieve
    /// size), m.
    pub fn measure<D: ClumpDim>(&self, p: &MassProperties<D>) -> f64 {
        match self {
            Self::UniformRadius { .. } => p.radii.iter().cloned().fold(0.0, f64::max),
            Self::Sieve { .. } => p.sieve_size(),
        }
    }
}

/// One entry of a shape distribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ShapeEntry<D: Dim> {
    /// The template.
    pub template: ClumpTemplate<D>,
    /// Requested fraction by count, in [0, 1].
    pub fraction: f64,
    /// Size distribution of this shape.
    pub size: SizeDistribution,
}

/// A shape distribution: templates with fractions by count (summing to 1), each with its own
/// size distribution (the paper's Figures 20 and 21).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ShapeDistribution<D: Dim> {
    /// The entries.
    pub entries: Vec<ShapeEntry<D>>,
}

impl<D: ClumpDim> ShapeDistribution<D> {
    /// Validated: at least one entry, fractions finite and >= 0, summing to 1 within 1e-9.
    pub fn new(
        entries: Vec<(ClumpTemplate<D>, f64, SizeDistribution)>,
    ) -> Result<Self, ClumpError> {
        if entries.is_empty() {
            return Err(ClumpError::InvalidDistribution {
                field: "shape distribution",
                reason: "no templates".into(),
            });
        }
        let fr: Vec<f64> = entries.iter().map(|e| e.1).collect();
        let sum: f64 = fr.iter().sum();
        if fr.iter().any(|f| !f.is_finite() || *f < 0.0) || (sum - 1.0).abs() > 1e-9 {
            return Err(ClumpError::InvalidDistribution {
                field: "shape fractions",
                reason: format!("{fr:?} must be >= 0 and sum to 1 (sum {sum})"),
            });
        }
        Ok(Self {
            entries: entries
                .into_iter()
                .map(|(template, fraction, size)| ShapeEntry {
                    template,
                    fraction,
                    size,
                })
                .collect(),
        })
    }

    /// One template with fraction 1.
    pub fn single(template: ClumpTemplate<D>, size: SizeDistribution) -> Self {
        Self {
            entries: vec![ShapeEntry {
                template,
                fraction: 1.0,
                size,
            }],
        }
    }

    /// Draws a template index by its fraction.
    pub fn sample_shape<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for (k, e) in self.entries.iter().enumerate() {
            acc += e.fraction;
            if u < acc {
                return k;
            }
        }
        // round-off at the top: the last entry with a positive fraction
        self.entries
            .iter()
            .rposition(|e| e.fraction > 0.0)
            .unwrap_or(0)
    }

    /// Mass properties of every template as built (unscaled).
    pub fn base_properties(
        &self,
        density: f64,
        depth: f64,
        method: MassMethod,
    ) -> Result<Vec<MassProperties<D>>, ClumpError> {
        self.entries
            .iter()
            .map(|e| e.template.mass_properties(density, depth, method))
            .collect()
    }
}
