//! [`SampleReport`]: what a generated sample holds against what was asked for.

use super::{PlacedClump, ShapeDistribution};
use crate::{ClumpDim, MassProperties};
use dem_core::VecOps;
use serde::{Deserialize, Serialize};

/// The achieved size distribution of one template against the requested one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeCheck {
    /// What "size" means for this template's distribution: `largest_member_radius` or
    /// `sieve_size` (the second-largest principal extent).
    pub measure: String,
    /// Smallest, mean and largest size drawn, m (0 without clumps).
    pub min_m: f64,
    /// Mean size, m.
    pub mean_m: f64,
    /// Largest size, m.
    pub max_m: f64,
    /// Sizes at which the cumulative distributions are compared, m (the sieves, or five points
    /// across a uniform range).
    pub at_m: Vec<f64>,
    /// Requested cumulative fraction at `at_m`.
    pub requested_cdf: Vec<f64>,
    /// Achieved cumulative fraction (by count) at `at_m`.
    pub achieved_cdf: Vec<f64>,
    /// Kolmogorov-Smirnov statistic `sup |F_n - F|` of the sizes drawn against the requested
    /// distribution.
    pub ks_statistic: f64,
    /// Its 95 % critical value `1.358 / sqrt(n)` (asymptotic Kolmogorov distribution); a
    /// statistic above it rejects the sample at the 5 % level.
    pub ks_critical_95: f64,
}

/// One template's part of a sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TemplateReport {
    /// Template name.
    pub name: String,
    /// Requested fraction by count.
    pub requested_fraction: f64,
    /// Achieved fraction by count.
    pub achieved_fraction: f64,
    /// Clumps of this template.
    pub count: usize,
    /// Their total volume, m^3.
    pub volume_m3: f64,
    /// Their total mass, kg.
    pub mass_kg: f64,
    /// Volume of the template as built, m^3.
    pub template_volume_m3: f64,
    /// Mass of the template as built, kg.
    pub template_mass_kg: f64,
    /// Principal moments of the template as built, kg m^2 (2D: one).
    pub template_principal_inertia_kg_m2: Vec<f64>,
    /// Length / width of the shape (scale-free).
    pub aspect_length_width: f64,
    /// Length / height of the shape (3D; null in 2D).
    pub aspect_length_height: Option<f64>,
    /// Mean principal moments of the clumps drawn, kg m^2.
    pub mean_principal_inertia_kg_m2: Vec<f64>,
    /// Achieved against requested sizes.
    pub size: SizeCheck,
}

/// The report of a generated sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleReport {
    /// Clumps placed.
    pub count: usize,
    /// Total volume, m^3.
    pub volume_m3: f64,
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Container volume, m^3.
    pub container_volume_m3: f64,
    /// Solid fraction `volume / container volume`.
    pub solid_fraction: f64,
    /// Mean principal moments of all clumps, kg m^2.
    pub mean_principal_inertia_kg_m2: Vec<f64>,
    /// Count-weighted mean length / width.
    pub mean_aspect_length_width: f64,
    /// Per template, in the order of the shape distribution.
    pub templates: Vec<TemplateReport>,
    /// Pearson's chi-square of the shape counts against the requested fractions (templates with
    /// a zero fraction left out).
    pub shape_chi_square: f64,
    /// Its degrees of freedom (templates with a positive fraction, minus one).
    pub shape_chi_square_dof: usize,
    /// The 95 % critical value of chi-square for those degrees of freedom.
    pub shape_chi_square_critical_95: f64,
}

/// The 95 % quantile of chi-square with `k` degrees of freedom: table values for 1..=10
/// (NIST/SEMATECH e-Handbook, table 1.3.6.7.4), the Wilson-Hilferty approximation above.
pub fn chi_square_critical_95(k: usize) -> f64 {
    const T: [f64; 10] = [
        3.841, 5.991, 7.815, 9.488, 11.070, 12.592, 14.067, 15.507, 16.919, 18.307,
    ];
    match k {
        0 => 0.0,
        1..=10 => T[k - 1],
        _ => {
            let k = k as f64;
            let a = 2.0 / (9.0 * k);
            k * (1.0 - a + 1.645 * a.sqrt()).powi(3)
        }
    }
}

fn principal_vec<D: ClumpDim>(p: &MassProperties<D>) -> Vec<f64> {
    p.principal_inertia.to_vec()
}

impl SampleReport {
    /// Builds the report of `clumps` drawn from `shapes` (`base`: the templates' properties).
    pub fn new<D: ClumpDim>(
        shapes: &ShapeDistribution<D>,
        base: &[MassProperties<D>],
        clumps: &[PlacedClump<D>],
        container_volume: f64,
    ) -> Self {
        let n = clumps.len();
        let comps = D::AngVector::COMPONENTS;
        let mut templates = Vec::new();
        let mut chi = 0.0;
        let mut dof = 0usize;
        let mut all_inertia = vec![0.0; comps];
        let mut aspect_sum = 0.0;
        for (t, (e, bp)) in shapes.entries.iter().zip(base).enumerate() {
            let mine: Vec<&PlacedClump<D>> = clumps.iter().filter(|c| c.template == t).collect();
            let k = mine.len();
            let mut inertia = vec![0.0; comps];
            for c in &mine {
                for (s, v) in inertia.iter_mut().zip(principal_vec(&c.properties)) {
                    *s += v;
                }
            }
            for (a, s) in all_inertia.iter_mut().zip(&inertia) {
                *a += s;
            }
            if k > 0 {
                inertia.iter_mut().for_each(|s| *s /= k as f64);
            }
            aspect_sum += k as f64 * bp.aspect_length_width();
            if e.fraction > 0.0 {
                let expected = e.fraction * n as f64;
                if expected > 0.0 {
                    chi += (k as f64 - expected).powi(2) / expected;
                }
                dof += 1;
            }
            let mut sizes: Vec<f64> = mine.iter().map(|c| c.size).collect();
            sizes.sort_by(f64::total_cmp);
            let ks = sizes
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    let f = e.size.cdf(x);
                    (f - i as f64 / k as f64)
                        .abs()
                        .max(((i + 1) as f64 / k as f64 - f).abs())
                })
                .fold(0.0, f64::max);
            let at: Vec<f64> = match &e.size {
                super::SizeDistribution::Sieve { sizes, .. } => sizes.clone(),
                super::SizeDistribution::UniformRadius { min, max } => {
                    (0..5).map(|j| min + (max - min) * j as f64 / 4.0).collect()
                }
            };
            let achieved: Vec<f64> = at
                .iter()
                .map(|&x| {
                    if k == 0 {
                        0.0
                    } else {
                        sizes.iter().filter(|&&s| s <= x).count() as f64 / k as f64
                    }
                })
                .collect();
            let measure = match e.size {
                super::SizeDistribution::Sieve { .. } => "sieve_size",
                super::SizeDistribution::UniformRadius { .. } => "largest_member_radius",
            };
            templates.push(TemplateReport {
                name: e.template.name().to_string(),
                requested_fraction: e.fraction,
                achieved_fraction: if n > 0 { k as f64 / n as f64 } else { 0.0 },
                count: k,
                volume_m3: mine.iter().map(|c| c.properties.volume).sum(),
                mass_kg: mine.iter().map(|c| c.properties.mass).sum(),
                template_volume_m3: bp.volume,
                template_mass_kg: bp.mass,
                template_principal_inertia_kg_m2: principal_vec(bp),
                aspect_length_width: bp.aspect_length_width(),
                aspect_length_height: (!D::PLANAR).then(|| bp.aspect_length_height()),
                mean_principal_inertia_kg_m2: inertia,
                size: SizeCheck {
                    measure: measure.into(),
                    min_m: sizes.first().copied().unwrap_or(0.0),
                    mean_m: if k > 0 {
                        sizes.iter().sum::<f64>() / k as f64
                    } else {
                        0.0
                    },
                    max_m: sizes.last().copied().unwrap_or(0.0),
                    requested_cdf: at.iter().map(|&x| e.size.cdf(x)).collect(),
                    at_m: at,
                    achieved_cdf: achieved,
                    ks_statistic: ks,
                    ks_critical_95: if k > 0 {
                        1.358 / (k as f64).sqrt()
                    } else {
                        f64::INFINITY
                    },
                },
            });
        }
        let volume: f64 = clumps.iter().map(|c| c.properties.volume).sum();
        if n > 0 {
            all_inertia.iter_mut().for_each(|s| *s /= n as f64);
        }
        let dof = dof.saturating_sub(1);
        Self {
            count: n,
            volume_m3: volume,
            mass_kg: clumps.iter().map(|c| c.properties.mass).sum(),
            container_volume_m3: container_volume,
            solid_fraction: volume / container_volume,
            mean_principal_inertia_kg_m2: all_inertia,
            mean_aspect_length_width: if n > 0 { aspect_sum / n as f64 } else { 0.0 },
            templates,
            shape_chi_square: chi,
            shape_chi_square_dof: dof,
            shape_chi_square_critical_95: chi_square_critical_95(dof),
        }
    }
}
