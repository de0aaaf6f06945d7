//! Seeded generation of clump samples: shapes and sizes drawn from distributions, random
//! orientations, placement without overlap in a box or cylinder, and the sample report.
//!
//! The generator is random sequential addition: each clump is drawn (shape by fraction, size
//! by its distribution, orientation uniform), then up to `max_attempts` centre positions are
//! drawn uniformly in the container until every member lies inside and clear of every member
//! already placed. A clump that finds no place stops the generation with
//! [`ClumpError::ContainerTooSmall`]. Random sequential addition jams near a solid fraction of
//! 0.38 (spheres) to 0.55 (discs), so ask for a loose sample and let it settle under gravity.
//!
//! The generator is `Xoshiro256PlusPlus` seeded by `seed` (rand's portable generator: the same
//! sample for the same seed on every platform and rand release).

mod distribution;
mod report;

pub use distribution::{ShapeDistribution, ShapeEntry, SizeDistribution};
pub use report::{SampleReport, SizeCheck, TemplateReport};

use crate::{ClumpDim, ClumpError, MassMethod, MassProperties};
use dem_core::{check_positive, check_vector, Dim, VecOps};
use glam::DVec3;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Where clumps are placed.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum Container<D: Dim> {
    /// The axis-aligned box `min <= x <= max`, m.
    Box {
        /// Lower corner, m.
        min: D::Vector,
        /// Upper corner, m.
        max: D::Vector,
    },
    /// A cylinder with its axis along "up" (+z in 3D), from the base centre up by `height` (m),
    /// of `radius` (m). In 2D the section through the axis: the rectangle `|x - x_0| <= radius`,
    /// `0 <= y - y_0 <= height`.
    Cylinder {
        /// Centre of the base, m.
        base: D::Vector,
        /// Radius, m.
        radius: f64,
        /// Height, m.
        height: f64,
    },
}

impl<D: ClumpDim> Container<D> {
    /// Checks the geometry (finite corners with `min < max`; positive radius and height).
    pub fn validate(&self) -> Result<(), ClumpError> {
        match self {
            Self::Box { min, max } => {
                check_vector("container min", *min)?;
                check_vector("container max", *max)?;
                for k in 0..D::N {
                    check_positive("container size", max.get(k) - min.get(k))?;
                }
            }
            Self::Cylinder {
                base,
                radius,
                height,
            } => {
                check_vector("container base", *base)?;
                check_positive("container radius", *radius)?;
                check_positive("container height", *height)?;
            }
        }
        Ok(())
    }

    /// Volume, m^3 (2D: area x `depth`).
    pub fn volume(&self, depth: f64) -> f64 {
        match self {
            Self::Box { min, max } => {
                let mut v = 1.0;
                for k in 0..D::N {
                    v *= max.get(k) - min.get(k);
                }
                if D::PLANAR {
                    v * depth
                } else {
                    v
                }
            }
            Self::Cylinder { radius, height, .. } => {
                if D::PLANAR {
                    2.0 * radius * height * depth
                } else {
                    std::f64::consts::PI * radius * radius * height
                }
            }
        }
    }

    /// True when the ball (centre `c`, radius `r`, 3D embedding) lies inside.
    pub fn contains_ball(&self, c: DVec3, r: f64) -> bool {
        match self {
            Self::Box { min, max } => {
                let (lo, hi) = (D::to_3d(*min), D::to_3d(*max));
                (0..D::N).all(|k| c[k] - r >= lo[k] && c[k] + r <= hi[k])
            }
            Self::Cylinder {
                base,
                radius,
                height,
            } => {
                let b = D::to_3d(*base);
                let d = c - b;
                if D::PLANAR {
                    d.x.abs() + r <= *radius && d.y - r >= 0.0 && d.y + r <= *height
                } else {
                    d.truncate().length() + r <= *radius && d.z - r >= 0.0 && d.z + r <= *height
                }
            }
        }
    }

    /// A point drawn uniformly inside (3D embedding).
    pub fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        match self {
            Self::Box { min, max } => {
                let (lo, hi) = (D::to_3d(*min), D::to_3d(*max));
                let mut p = lo;
                for k in 0..D::N {
                    p[k] = lo[k] + (hi[k] - lo[k]) * rng.random::<f64>();
                }
                p
            }
            Self::Cylinder {
                base,
                radius,
                height,
            } => {
                let b = D::to_3d(*base);
                if D::PLANAR {
                    b + DVec3::new(
                        radius * (2.0 * rng.random::<f64>() - 1.0),
                        height * rng.random::<f64>(),
                        0.0,
                    )
                } else {
                    let rr = radius * rng.random::<f64>().sqrt();
                    let a = 2.0 * std::f64::consts::PI * rng.random::<f64>();
                    b + DVec3::new(rr * a.cos(), rr * a.sin(), height * rng.random::<f64>())
                }
            }
        }
    }
}

/// How many clumps to place.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SampleTarget {
    /// Exactly this many clumps.
    Count(usize),
    /// Clumps until their total mass reaches this many kg (the last one may overshoot).
    Mass(f64),
}

/// The settings of a generation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleSettings {
    /// Solid density, kg/m^3.
    pub density: f64,
    /// Out-of-plane depth of 2D discs, m (ignored in 3D). Default 1.
    pub depth: f64,
    /// How template mass is computed. Default [`MassMethod::Union`].
    pub method: MassMethod,
    /// Seed of every random choice. Default 1.
    pub seed: u64,
    /// Positions tried per clump before the container counts as full. Default 1000.
    pub max_attempts: usize,
}

impl SampleSettings {
    /// Defaults for `density` (kg/m^3).
    pub fn new(density: f64) -> Self {
        Self {
            density,
            depth: 1.0,
            method: MassMethod::Union,
            seed: 1,
            max_attempts: 1000,
        }
    }
}

/// One placed clump.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct PlacedClump<D: Dim> {
    /// Index of its template in the shape distribution.
    pub template: usize,
    /// Scale applied to the template.
    pub scale: f64,
    /// The size drawn (m): a radius or a sieve size, as the template's size distribution says.
    pub size: f64,
    /// World position of the centre of mass, m.
    pub position: D::Vector,
    /// Orientation of the template frame in the world.
    pub orientation: D::Rotation,
    /// Mass properties of the scaled template.
    pub properties: MassProperties<D>,
}

impl<D: ClumpDim> PlacedClump<D> {
    /// Member centres in the world (3D embedding), m.
    pub fn member_centres(&self) -> Vec<DVec3> {
        let r = D::rotation_matrix(D::compose(
            self.orientation,
            self.properties.principal_orientation,
        ));
        let x = D::to_3d(self.position);
        self.properties
            .body_offsets
            .iter()
            .map(|b| x + r * D::to_3d(*b))
            .collect()
    }
}

/// A generated sample and its report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Sample<D: Dim> {
    /// The clumps, in the order drawn.
    pub clumps: Vec<PlacedClump<D>>,
    /// Mass properties of each template as built (unscaled).
    pub base_properties: Vec<MassProperties<D>>,
    /// Per-template and whole-sample statistics.
    pub report: SampleReport,
}

/// Draws and places a sample (see the module docs).
pub fn generate<D: ClumpDim>(
    shapes: &ShapeDistribution<D>,
    container: &Container<D>,
    target: SampleTarget,
    settings: &SampleSettings,
) -> Result<Sample<D>, ClumpError> {
    container.validate()?;
    check_positive("density", settings.density)?;
    let depth = if D::PLANAR {
        check_positive("depth", settings.depth)?
    } else {
        1.0
    };
    let base = shapes.base_properties(settings.density, depth, settings.method)?;
    let cvol = container.volume(depth);
    let requested = match target {
        SampleTarget::Count(n) => n,
        SampleTarget::Mass(m) => {
            check_positive("target mass", m)?;
            if m / settings.density > cvol {
                return Err(ClumpError::ContainerTooSmall {
                    placed: 0,
                    requested: 0,
                    attempts: 0,
                    container_volume: cvol,
                    placed_volume: 0.0,
                });
            }
            usize::MAX
        }
    };
    // grid cell: the largest member diameter any draw can give
    let mut rmax: f64 = 0.0;
    for (e, p) in shapes.entries.iter().zip(&base) {
        let f = e.size.max_size() / e.size.measure(p);
        rmax = rmax.max(f * e.template.max_radius());
    }
    let cell = 2.0 * rmax;
    let key = |c: DVec3| {
        (
            (c.x / cell).floor() as i64,
            (c.y / cell).floor() as i64,
            (c.z / cell).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<(DVec3, f64)>> = HashMap::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    let mut clumps: Vec<PlacedClump<D>> = Vec::new();
    let (mut mass, mut vol) = (0.0, 0.0);
    let dz: i64 = if D::PLANAR { 0 } else { 1 };
    loop {
        let done = match target {
            SampleTarget::Count(n) => clumps.len() >= n,
            SampleTarget::Mass(m) => mass >= m,
        };
        if done {
            break;
        }
        let t = shapes.sample_shape(&mut rng);
        let e = &shapes.entries[t];
        let size = e.size.sample(&mut rng);
        let scale = size / e.size.measure(&base[t]);
        let props = base[t].scaled(scale)?;
        let mut placed = None;
        for _ in 0..settings.max_attempts {
            let q = D::random_rotation(&mut rng);
            let x = container.sample_point(&mut rng);
            let rot = D::rotation_matrix(D::compose(q, props.principal_orientation));
            let members: Vec<(DVec3, f64)> = props
                .body_offsets
                .iter()
                .zip(&props.radii)
                .map(|(b, r)| (x + rot * D::to_3d(*b), *r))
                .collect();
            let free = members.iter().all(|&(c, r)| {
                if !container.contains_ball(c, r) {
                    return false;
                }
                let (i, j, k) = key(c);
                for a in -1..=1 {
                    for b in -1..=1 {
                        for d in -dz..=dz {
                            if let Some(v) = grid.get(&(i + a, j + b, k + d)) {
                                if v.iter().any(|&(o, ro)| (o - c).length() < r + ro) {
                                    return false;
                                }
                            }
                        }
                    }
                }
                true
            });
            if free {
                placed = Some((x, q, members));
                break;
            }
        }
        let Some((x, q, members)) = placed else {
            return Err(ClumpError::ContainerTooSmall {
                placed: clumps.len(),
                requested: if requested == usize::MAX {
                    clumps.len() + 1
                } else {
                    requested
                },
                attempts: settings.max_attempts,
                container_volume: cvol,
                placed_volume: vol,
            });
        };
        for (c, r) in members {
            grid.entry(key(c)).or_default().push((c, r));
        }
        mass += props.mass;
        vol += props.volume;
        clumps.push(PlacedClump {
            template: t,
            scale,
            size,
            position: D::from_3d(x),
            orientation: q,
            properties: props,
        });
    }
    let report = SampleReport::new(shapes, &base, &clumps, cvol);
    Ok(Sample {
        clumps,
        base_properties: base,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;
    use dem_core::{D2, D3};
    use glam::{DVec2, DVec3};

    fn roomy() -> Container<D3> {
        Container::Box {
            min: DVec3::ZERO,
            max: DVec3::splat(3.0),
        }
    }

    /// 2000 gravel clumps (fixed seed 1) in a roomy box: Pearson's chi-square of the shape counts is below its
    /// 95 % critical value (7.815 for 3 degrees of freedom), and each shape's sieve-size sample passes the
    /// Kolmogorov-Smirnov test against the requested piecewise-linear distribution at 95 % (1.358 / sqrt(n)).
    /// A shape fraction off by 0.05 would give a chi-square near 17 and fail.
    #[test]
    fn sampled_shapes_and_sizes_match_the_requested_distributions() {
        let shapes = builtin::gravel_distribution().unwrap();
        let s = generate(
            &shapes,
            &roomy(),
            SampleTarget::Count(2000),
            &SampleSettings::new(2650.0),
        )
        .unwrap();
        let r = &s.report;
        assert_eq!(r.count, 2000);
        assert!(
            r.shape_chi_square < r.shape_chi_square_critical_95,
            "chi2 {}",
            r.shape_chi_square
        );
        for t in &r.templates {
            assert!(
                t.size.ks_statistic < t.size.ks_critical_95,
                "{}: KS {} vs {}",
                t.name,
                t.size.ks_statistic,
                t.size.ks_critical_95
            );
        }
        // the sizes drawn are the sieve sizes of the scaled clumps
        for c in s.clumps.iter().take(50) {
            assert!((c.properties.sieve_size() - c.size).abs() < 1e-12 * c.size);
        }
        // the same seed gives the same sample
        let again = generate(
            &shapes,
            &roomy(),
            SampleTarget::Count(50),
            &SampleSettings::new(2650.0),
        )
        .unwrap();
        assert_eq!(again.clumps[..], s.clumps[..50]);
    }

    /// Placement: no two members of different clumps overlap and all lie inside a cylinder; a mass target is
    /// reached; a container too small is refused naming the counts.
    #[test]
    fn placement_respects_the_container_and_refuses_when_full() {
        let t = builtin::corn();
        let shapes = ShapeDistribution::single(t, builtin::corn_size());
        let cyl = Container::<D2>::Cylinder {
            base: DVec2::ZERO,
            radius: 0.05,
            height: 0.2,
        };
        let mut set = SampleSettings::new(855.0);
        set.depth = 0.01;
        let s = generate(&shapes, &cyl, SampleTarget::Mass(0.01), &set).unwrap();
        assert!(s.report.mass_kg >= 0.01);
        let members: Vec<(DVec3, f64, usize)> = s
            .clumps
            .iter()
            .enumerate()
            .flat_map(|(k, c)| {
                c.member_centres()
                    .into_iter()
                    .zip(c.properties.radii.clone())
                    .map(move |(m, r)| (m, r, k))
            })
            .collect();
        for (i, a) in members.iter().enumerate() {
            assert!(cyl.contains_ball(a.0, a.1));
            for b in &members[i + 1..] {
                if a.2 != b.2 {
                    assert!((a.0 - b.0).length() >= a.1 + b.1);
                }
            }
        }
        let tiny = Container::<D2>::Box {
            min: DVec2::ZERO,
            max: DVec2::splat(0.03),
        };
        let e = generate(&shapes, &tiny, SampleTarget::Count(50), &set).unwrap_err();
        assert!(
            matches!(e, ClumpError::ContainerTooSmall { requested: 50, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("of 50 clumps"), "{e}");
    }

    /// Uniform orientations on SO(3): the rotated x axis has mean 0 and each squared component mean 1/3
    /// (4000 draws: 4 standard errors, 0.037 and 0.019).
    #[test]
    fn orientations_are_uniform() {
        use rand::SeedableRng;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let n = 4000;
        let (mut m, mut m2) = (DVec3::ZERO, DVec3::ZERO);
        for _ in 0..n {
            let v = D3::random_rotation(&mut rng) * DVec3::X;
            m += v;
            m2 += v * v;
        }
        m /= n as f64;
        m2 /= n as f64;
        for k in 0..3 {
            assert!(m[k].abs() < 0.037, "{m:?}");
            assert!((m2[k] - 1.0 / 3.0).abs() < 0.019, "{m2:?}");
        }
    }

    #[test]
    fn bad_distributions_are_refused() {
        assert!(SizeDistribution::sieve(vec![1.0, 2.0], vec![0.0, 0.5]).is_err());
        assert!(SizeDistribution::sieve(vec![2.0, 1.0], vec![0.0, 1.0]).is_err());
        assert!(SizeDistribution::uniform_radius(2.0, 1.0).is_err());
        let t = builtin::gravel_sphere();
        let e = ShapeDistribution::new(vec![(
            t,
            0.7,
            SizeDistribution::uniform_radius(1.0, 2.0).unwrap(),
        )])
        .unwrap_err();
        assert!(e.to_string().contains("sum 0.7"), "{e}");
        let d = SizeDistribution::sieve(vec![1.0, 2.0, 4.0], vec![0.0, 0.5, 1.0]).unwrap();
        assert!((d.quantile(0.75) - 3.0).abs() < 1e-15 && (d.cdf(3.0) - 0.75).abs() < 1e-15);
    }
}
