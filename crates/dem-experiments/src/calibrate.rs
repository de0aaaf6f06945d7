//! The `calibrate` program (issue 5, item 5; Coetzee & Els 2009, section 3): the inverse
//! calibration of the corn's micro parameters (2D) from its measured macro properties, by the
//! paper's logic, with the laboratory tests of this crate as the numerical twins.
//!
//! ## Algorithm
//! Every macro property is measured over the seeds `seed, seed + 1, ...` (`--seeds N`, run in
//! parallel): the function inverted is the seeds' median, so the calibration is deterministic given
//! the seeds. The median, not the mean: small shear boxes now and then jam between their side walls
//! and shear at a fraction of the angle (measured at the 60 mm box against steel: one fill in six at
//! 1 to 6 deg where the others give 9 to 16 deg), which drags the mean of a few fills; with two seeds
//! the median is the mean. The seeds' standard deviation is carried into an uncertainty of each
//! parameter through the local slope, `u(param) = (std(macro) / sqrt(n)) / |d macro / d param|` (the
//! standard error of the mean; the median's is about 1.25 x larger for normal scatter). Table 1 and
//! the report give the median and the standard deviation.
//! 1. **Density** (section 3.2): the ratio iteration of [`crate::bulk_density`] for each seed
//!    (`rho <- rho x target / measured`, until within 0.1 %); the particle density is the seeds'
//!    mean, its uncertainty the standard error of the seeds' values.
//! 2. **Stiffness** (section 3.4): the confined modulus is linear in `k_n = k_s` and independent of
//!    friction (the paper's Figure 7), so `E_c(k)` is measured at the start stiffness and at the
//!    stiffness the proportional model `E_c ~ k` predicts for the target, a straight line
//!    `E_c = a + b k` is fitted through the points and inverted for the target; the modulus is
//!    measured there, the point added and the line refitted through all points (our moduli grow a
//!    little less than linearly; the points gather near the target), until it is within
//!    `--modulus-tolerance` (default 2 %) of the target or within its standard error over the seeds,
//!    or 6 measurements were made ([`calibrate_stiffness`]).
//! 3. **Friction** (section 3.3): at that stiffness, the particle friction whose internal friction
//!    angle is the target's: a root find on `mu` (the angle grows with `mu`, Figure 4), bracketed by
//!    stepping from the start value (doubling steps, within [0, 1.5]), then Brent's method until the
//!    angle is within 0.2 deg or the bracket narrower than 0.005. The shear box fills at the friction
//!    tested, unless [`Sizes::shear_fill_friction`] fixes the fill's (the program does not).
//! 4. **Wall frictions**: the same root find on the particle-steel and particle-glass friction
//!    coefficients, with the shear box's lower half replaced by a steel or a glass plate.
//! 5. **Check**: the calibrated material's bulk density (one fill, no iteration), confined modulus
//!    (at the calibrated friction: a check of the independence of friction) and angle of repose.
//!
//! The order is the paper's: the density first (the other tests fill at the measured bulk density),
//! the stiffness before the friction (the angle depends on both, the modulus on the stiffness only).
//! The oedometer's walls carry the steel friction of the start material (the measured angle's
//! tangent): the wall step comes after, as in the paper.

use crate::angle_of_repose::{run_angle_of_repose_with, Method, ReposeParams};
use crate::bulk_density::{run_bulk_density_with, BulkDensityParams};
use crate::calibration_journal::{DensityRun, Journal, Outcome, StepClock};
use crate::cli::CommonArgs;
use crate::direct_shear::{shear_test, Against, ShearParams};
use crate::error::{ExperimentError, Result};
use crate::experiment::Experiment;
use crate::fidelity::Fidelity;
use crate::lab::{LabMaterial, SettleCriteria};
use crate::materials::BulkMaterial;
use crate::oedometer::{oedometer_test, OedometerParams};
use crate::output::LinePlot;
use crate::report::Report;
use crate::validate::{parse_count, parse_positive, vector};
use dem_core::D2;
use rayon::prelude::*;
use std::io::Write;
use std::time::Instant;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "calibrate";

/// The sizes of the laboratory twins one calibration runs.
#[derive(Clone, PartialEq)]
pub struct Sizes {
    /// Bulk-density container, m: width, height.
    pub container: Vec<f64>,
    /// Shear box length, m.
    pub shear_length: f64,
    /// Shear speed, m/s.
    pub shear_speed: f64,
    /// Normal stress of the shear tests, Pa.
    pub normal_stress: f64,
    /// The oedometer.
    pub oedometer: OedometerParams,
    /// Grains of the repose heap.
    pub repose_grains: usize,
    /// The particle friction the shear box is filled at ([`ShearParams::fill_friction`]); `None`
    /// (every fidelity's default, the program's): the friction being tested.
    pub shear_fill_friction: Option<f64>,
}

/// `Debug` as derived, except that `shear_fill_friction` is left out when it is `None`: the
/// calibration journals of the default protocol keep the keys of the earlier sessions.
impl std::fmt::Debug for Sizes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Sizes");
        d.field("container", &self.container)
            .field("shear_length", &self.shear_length)
            .field("shear_speed", &self.shear_speed)
            .field("normal_stress", &self.normal_stress)
            .field("oedometer", &self.oedometer)
            .field("repose_grains", &self.repose_grains);
        if let Some(ff) = self.shear_fill_friction {
            d.field("shear_fill_friction", &ff);
        }
        d.finish()
    }
}

impl Sizes {
    /// The sizes at fidelity `f`. `paper` and `standard` are the single programs' paper and quick
    /// sizes; `quick` is smaller still (a 90 mm shear box, a 100 x 40 mm oedometer of two cycles, a
    /// 80 mm container, a heap of 60 grains), so that the whole calibration fits the minute.
    pub fn for_fidelity(f: Fidelity) -> Self {
        let o = OedometerParams::for_fidelity(f);
        match f {
            Fidelity::Quick => Self {
                container: vec![0.08, 0.08],
                shear_length: 0.09,
                shear_speed: 0.01,
                normal_stress: 2000.0,
                oedometer: OedometerParams {
                    width: 0.1,
                    height: 0.04,
                    cycles: 2,
                    ..o
                },
                repose_grains: 60,
                shear_fill_friction: None,
            },
            Fidelity::Standard => Self {
                container: vec![0.12, 0.12],
                shear_length: 0.1875,
                shear_speed: 0.01,
                normal_stress: 2000.0,
                oedometer: OedometerParams::for_fidelity(Fidelity::Quick),
                repose_grains: 200,
                shear_fill_friction: None,
            },
            Fidelity::Paper => Self {
                container: vec![0.3, 0.3],
                shear_length: 0.375,
                shear_speed: 0.0025,
                normal_stress: 2000.0,
                oedometer: o,
                repose_grains: 1000,
                shear_fill_friction: None,
            },
        }
    }

    /// The smallest sizes that still give every measurement, for tests: a 60 mm shear box, a 60 x
    /// 25 mm oedometer of two cycles, a 50 mm container, 40 grains.
    pub fn tiny() -> Self {
        Self {
            container: vec![0.05, 0.05],
            shear_length: 0.06,
            shear_speed: 0.01,
            normal_stress: 2000.0,
            oedometer: OedometerParams {
                width: 0.06,
                height: 0.025,
                peak_stress: 80e3,
                cycles: 2,
                speed: 0.02,
            },
            repose_grains: 40,
            shear_fill_friction: None,
        }
    }

    fn shear(&self, against: Against) -> ShearParams {
        ShearParams {
            against,
            normal_stress: self.normal_stress,
            length: self.shear_length,
            speed: self.shear_speed,
            fill_friction: self.shear_fill_friction,
        }
    }
}

/// The macro properties calibrated against (Table 1's measured values for corn).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Targets {
    /// Bulk density, kg/m^3.
    pub bulk_density: f64,
    /// Internal friction angle, deg.
    pub friction_angle_deg: f64,
    /// Confined modulus, Pa.
    pub confined_modulus: f64,
    /// Material-steel friction angle, deg.
    pub steel_angle_deg: f64,
    /// Material-glass friction angle, deg.
    pub glass_angle_deg: f64,
    /// Angle of repose (the check), deg.
    pub repose_angle_deg: f64,
}

impl Targets {
    /// Corn, Table 1, measured: 778 kg/m^3, 23 deg, 1.60 MPa, 14.9 deg, 12 deg, 25 deg.
    pub fn corn() -> Self {
        Self {
            bulk_density: 778.0,
            friction_angle_deg: 23.0,
            confined_modulus: 1.60e6,
            steel_angle_deg: 14.9,
            glass_angle_deg: 12.0,
            repose_angle_deg: 25.0,
        }
    }
}

/// A macro property over seeds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Median over the seeds: the value the calibration matches (module docs).
    pub median: f64,
    /// Mean over the seeds.
    pub mean: f64,
    /// Sample standard deviation (n - 1); 0 for one seed.
    pub std: f64,
    /// Each seed's value, in seed order.
    pub values: Vec<f64>,
    /// Wall time of the measurement (all seeds), s.
    pub wall_seconds: f64,
}

impl Stats {
    /// The statistics of `values`, measured in `wall_seconds`.
    pub fn of(values: Vec<f64>, wall_seconds: f64) -> Self {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std = if values.len() > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        let h = sorted.len() / 2;
        let median = if sorted.len() % 2 == 1 {
            sorted[h]
        } else {
            0.5 * (sorted[h - 1] + sorted[h])
        };
        Self {
            median,
            mean,
            std,
            values,
            wall_seconds,
        }
    }

    /// Standard error of the mean, `std / sqrt(n)`; `None` for one seed.
    pub fn sem(&self) -> Option<f64> {
        (self.values.len() > 1).then(|| self.std / (self.values.len() as f64).sqrt())
    }
}

/// Runs `f` for every seed (in parallel; the values in seed order, so the result does not depend on
/// the thread count) and returns their statistics.
pub fn over_seeds<F>(seeds: &[u64], f: F) -> Result<Stats>
where
    F: Fn(u64) -> Result<f64> + Sync,
{
    Ok(over_seeds_sim(seeds, |s| f(s).map(|v| (v, 0.0)))?.0)
}

/// [`over_seeds`] of an `f` that also gives the simulated time of its test (s): the statistics and
/// the simulated time summed over the seeds.
pub fn over_seeds_sim<F>(seeds: &[u64], f: F) -> Result<(Stats, f64)>
where
    F: Fn(u64) -> Result<(f64, f64)> + Sync,
{
    if seeds.is_empty() {
        return Err(ExperimentError::bad_flag("--seeds", 0, "must be >= 1"));
    }
    let t = Instant::now();
    let v: Vec<(f64, f64)> = seeds.par_iter().map(|&s| f(s)).collect::<Result<_>>()?;
    let simulated = v.iter().map(|x| x.1).sum();
    Ok((
        Stats::of(
            v.into_iter().map(|x| x.0).collect(),
            t.elapsed().as_secs_f64(),
        ),
        simulated,
    ))
}

/// Confined modulus of `m` (Pa) over `seeds`: [`oedometer_test`].
pub fn confined_modulus(m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> Result<Stats> {
    Ok(confined_modulus_sim(m, s, seeds)?.0)
}

/// [`confined_modulus`] and the tests' simulated time summed over the seeds, s.
pub fn confined_modulus_sim(m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> Result<(Stats, f64)> {
    over_seeds_sim(seeds, |seed| {
        let o = oedometer_test(m, &s.oedometer, seed, None)?;
        Ok((
            finite_or("confined modulus", o.confined_modulus)?,
            o.steps as f64 * o.dt,
        ))
    })
}

/// Shear-box friction angle of `m` against `against` (deg) over `seeds`: [`shear_test`].
pub fn shear_angle(m: &BulkMaterial, s: &Sizes, against: Against, seeds: &[u64]) -> Result<Stats> {
    Ok(shear_angle_sim(m, s, against, seeds)?.0)
}

/// [`shear_angle`] and the tests' simulated time summed over the seeds, s.
pub fn shear_angle_sim(
    m: &BulkMaterial,
    s: &Sizes,
    against: Against,
    seeds: &[u64],
) -> Result<(Stats, f64)> {
    over_seeds_sim(seeds, |seed| {
        let o = shear_test(m, &s.shear(against), seed, None)?;
        Ok((o.friction_angle_deg, o.steps as f64 * o.dt))
    })
}

/// Angle of repose of `m` (deg, drop method) over `seeds`.
pub fn repose_angle(m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> Result<Stats> {
    Ok(repose_angle_sim(m, s, seeds)?.0)
}

/// [`repose_angle`] and the heaps' simulated time summed over the seeds, s.
pub fn repose_angle_sim(m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> Result<(Stats, f64)> {
    over_seeds_sim(seeds, |seed| {
        let p = ReposeParams {
            material: LabMaterial::Corn,
            method: Method::Drop,
            grains: s.repose_grains,
            drop_height: 0.1,
            outlet: 0.0,
            seed,
        };
        let o = run_angle_of_repose_with::<D2, _>(m, &p, |_| Ok(()))?.0;
        Ok((o.fit.angle_deg, o.simulated))
    })
}

fn bulk_params(m: &BulkMaterial, s: &Sizes, target: Option<f64>, seed: u64) -> BulkDensityParams {
    BulkDensityParams {
        material: LabMaterial::Corn,
        container: s.container.clone(),
        target,
        start_density: m.particle_density,
        tolerance: 1e-3,
        max_iterations: 8,
        seed,
        settle: SettleCriteria::default(),
        fill_fraction: None,
    }
}

/// Bulk density of one settled fill of `m` (kg/m^3, no iteration) over `seeds`.
pub fn bulk_density(m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> Result<Stats> {
    Ok(bulk_density_sim(m, s, seeds)?.0)
}

/// [`bulk_density`] and the fills' simulated time summed over the seeds, s.
pub fn bulk_density_sim(m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> Result<(Stats, f64)> {
    over_seeds_sim(seeds, |seed| {
        let (o, _) =
            run_bulk_density_with::<D2, _>(m, &bulk_params(m, s, None, seed), |_, _| Ok(()))?;
        Ok((o.last().bulk_density, o.simulated))
    })
}

/// The journal key of evaluation `kind` of material `m` at sizes `s` over `seeds`.
fn key(kind: &str, m: &BulkMaterial, s: &Sizes, seeds: &[u64]) -> String {
    format!("{kind}: {m:?}; {s:?}; seeds {seeds:?}")
}

/// The density step's fills of `m`, one per seed (`params` gives each seed's inputs), through
/// `journal` under `key`: per seed (particle density, bulk density, measurements, converged).
pub(crate) fn density_runs<D: crate::lab::LabDim, P>(
    m: &BulkMaterial,
    seeds: &[u64],
    journal: &mut Journal,
    key: String,
    params: P,
) -> Result<Vec<DensityRun>>
where
    P: Fn(u64) -> BulkDensityParams + Sync,
{
    let outcome = journal.measure(key, || {
        let runs: Vec<(DensityRun, f64)> = seeds
            .par_iter()
            .map(|&seed| {
                let (o, _) = run_bulk_density_with::<D, _>(m, &params(seed), |_, _| Ok(()))?;
                let l = o.last();
                Ok((
                    (
                        l.particle_density,
                        l.bulk_density,
                        o.history.len(),
                        o.converged,
                    ),
                    o.simulated,
                ))
            })
            .collect::<Result<_>>()?;
        let simulated = runs.iter().map(|r| r.1).sum();
        Ok((
            Outcome::Density(runs.into_iter().map(|r| r.0).collect()),
            simulated,
        ))
    })?;
    match outcome {
        Outcome::Density(runs) => Ok(runs),
        _ => Err(ExperimentError::run_failed(
            "--resume: the density step's saved evaluation holds no density runs",
        )),
    }
}

fn finite_or(what: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ExperimentError::run_failed(format!("{what} is {v}")))
    }
}

/// Where a root find ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Root {
    /// The parameter.
    pub x: f64,
    /// The macro property there (the evaluation at `x`).
    pub at: Stats,
    /// Whether the target was bracketed (false: `x` is the evaluated point whose median came
    /// nearest to the target: for an increasing property, the bound or the last point).
    pub bracketed: bool,
    /// Slope of the macro property with the parameter, from the last bracket's secant.
    pub slope: f64,
    /// Every evaluation: (parameter, macro median, macro std).
    pub history: Vec<(f64, f64, f64)>,
}

/// Options of [`find_root`].
#[derive(Copy, Clone, PartialEq)]
pub struct RootOptions {
    /// Smallest parameter allowed.
    pub lo: f64,
    /// Largest parameter allowed.
    pub hi: f64,
    /// First bracketing step.
    pub step: f64,
    /// Stop when the bracket is narrower than `2 x_tol`.
    pub x_tol: f64,
    /// Stop when the macro property is within `f_tol` of the target.
    pub f_tol: f64,
    /// Largest number of evaluations.
    pub max_evals: usize,
    /// Whether the bracketing evaluates two of its points at once ([`find_root_batch`]): from
    /// `a`, both `a + step` and `a + 3 step` (the next point if the first does not bracket), so
    /// that two tests run side by side on two cores. The points, and so the result, are those of
    /// the one-at-a-time search, except that the second point is spent even when the first
    /// brackets the target (it then counts against `max_evals` and is not used). Off: one point
    /// at a time.
    pub lookahead: bool,
}

impl std::fmt::Debug for RootOptions {
    /// The derived layout, with `lookahead` only when on: a calibration journal's key holds the
    /// options, and journals written before the field existed must still resume.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("RootOptions");
        d.field("lo", &self.lo)
            .field("hi", &self.hi)
            .field("step", &self.step)
            .field("x_tol", &self.x_tol)
            .field("f_tol", &self.f_tol)
            .field("max_evals", &self.max_evals);
        if self.lookahead {
            d.field("lookahead", &self.lookahead);
        }
        d.finish()
    }
}

/// The parameter `x` in `[lo, hi]` where `g(x) = target`, for `g` increasing: bracketing from `x0`
/// with doubling steps, then Brent's method (inverse quadratic interpolation, secant and bisection,
/// always keeping a bracket). `g` returns the macro property's statistics over the seeds; their
/// median is matched.
pub fn find_root<G>(mut g: G, x0: f64, target: f64, o: &RootOptions) -> Result<Root>
where
    G: FnMut(f64) -> Result<Stats>,
{
    find_root_batch(|xs| xs.iter().map(|&x| g(x)).collect(), x0, target, o)
}

/// [`find_root`] with `g` measuring several parameters at once (in order, one result each), so
/// that it may run them in parallel: with [`RootOptions::lookahead`] the bracketing asks for two
/// points at a time; otherwise every call has one.
pub fn find_root_batch<G>(mut g: G, x0: f64, target: f64, o: &RootOptions) -> Result<Root>
where
    G: FnMut(&[f64]) -> Result<Vec<Stats>>,
{
    let mut history = Vec::new();
    let mut many = |xs: &[f64], history: &mut Vec<(f64, f64, f64)>| -> Result<Vec<(f64, Stats)>> {
        let v = g(xs)?;
        if v.len() != xs.len() {
            return Err(ExperimentError::impossible(format!(
                "find_root_batch: {} results for {} parameters",
                v.len(),
                xs.len()
            )));
        }
        Ok(xs
            .iter()
            .zip(v)
            .map(|(&x, s)| {
                history.push((x, s.median, s.std));
                (s.median - target, s)
            })
            .collect())
    };
    let x0 = x0.clamp(o.lo, o.hi);
    let (fa0, sa0) = many(&[x0], &mut history)?.remove(0);
    if fa0.abs() <= o.f_tol {
        return Ok(Root {
            x: x0,
            at: sa0,
            bracketed: true,
            slope: f64::NAN,
            history,
        });
    }
    // bracket: step towards the target, doubling
    let dir = if fa0 < 0.0 { 1.0 } else { -1.0 };
    // the evaluation nearest to the target so far (a noisy property need not be monotone)
    let mut nearest = (x0, fa0.abs(), sa0.clone());
    let (mut a, mut fa, mut sa) = (x0, fa0, sa0);
    let mut step = o.step;
    let (mut b, mut fb, mut sb);
    // a lookahead point measured with the one before it: (parameter, f, statistics)
    let mut ahead: Option<(f64, f64, Stats)> = None;
    loop {
        b = (a + dir * step).clamp(o.lo, o.hi);
        let (f, s) = match ahead.take() {
            Some((x, f, s)) if x == b => (f, s),
            Some(_) => {
                return Err(ExperimentError::impossible(
                    "find_root_batch: the lookahead point is not the next one",
                ))
            }
            None => {
                let b2 = (b + dir * 2.0 * step).clamp(o.lo, o.hi);
                let inside = b > o.lo && b < o.hi;
                if o.lookahead && inside && history.len() + 2 <= o.max_evals {
                    let mut v = many(&[b, b2], &mut history)?;
                    let (f2, s2) = v.pop().expect("two results");
                    ahead = Some((b2, f2, s2));
                    v.pop().expect("two results")
                } else {
                    many(&[b], &mut history)?.remove(0)
                }
            }
        };
        (fb, sb) = (f, s);
        if fa * fb <= 0.0 {
            break;
        }
        if fb.abs() < nearest.1 {
            nearest = (b, fb.abs(), sb.clone());
        }
        let at_bound = b <= o.lo || b >= o.hi;
        // a lookahead point not looked at yet is still to come
        let used = history.len() - usize::from(ahead.is_some());
        if at_bound || used >= o.max_evals {
            let slope = (fb - fa) / (b - a);
            return Ok(Root {
                x: nearest.0,
                at: nearest.2,
                bracketed: false,
                slope,
                history,
            });
        }
        (a, fa, sa) = (b, fb, sb.clone());
        step *= 2.0;
    }
    // Brent (Numerical Recipes' zbrent), b the best estimate
    let (mut c, mut fc, mut sc) = (a, fa, sa.clone());
    let (mut d, mut e) = (b - a, b - a);
    loop {
        if fb * fc > 0.0 {
            (c, fc, sc) = (a, fa, sa.clone());
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa, sa) = (b, fb, sb.clone());
            (b, fb, sb) = (c, fc, sc.clone());
            (c, fc, sc) = (a, fa, sa.clone());
        }
        let xm = 0.5 * (c - b);
        if fb.abs() <= o.f_tol || xm.abs() <= o.x_tol || history.len() >= o.max_evals {
            let slope = (fc - fb) / (c - b);
            return Ok(Root {
                x: b,
                at: sb,
                bracketed: true,
                slope,
                history,
            });
        }
        if e.abs() >= o.x_tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (o.x_tol * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        (a, fa, sa) = (b, fb, sb.clone());
        b += if d.abs() > o.x_tol {
            d
        } else {
            o.x_tol.copysign(xm)
        };
        let (f, s) = many(&[b], &mut history)?.remove(0);
        (fb, sb) = (f, s);
    }
}

/// Least-squares line `y = a + b x` through `pts`: `(a, b)`.
pub fn fit_line(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| {
        let b = sxy / sxx;
        (my - b * mx, b)
    })
}

/// The stiffness step's result.
#[derive(Clone, Debug, PartialEq)]
pub struct StiffnessFit {
    /// Calibrated stiffness `k_n = k_s`, N/m.
    pub stiffness: f64,
    /// The local line `E_c = a + b k` at the result (through it and the measurement nearest in
    /// `k`): `(a` Pa, `b` Pa per N/m`)`.
    pub line: (f64, f64),
    /// The modulus measured at the calibrated stiffness.
    pub at: Stats,
    /// Every measurement: (k, E_c median, E_c std).
    pub history: Vec<(f64, f64, f64)>,
}

/// Step 2: the stiffness whose confined modulus is `target` (Pa), from the start material `m`
/// (module docs). `rel_tol`: the relative modulus error accepted.
///
/// A stiffness at which the test stops on a runaway overlap (the grains interpenetrate by more than
/// 0.9 of a radius under 80 kPa: the modulus is undefined there) is doubled and measured again, at
/// most four times. Each line is the least-squares fit through every point so far (robust to the
/// seeds' scatter; the points gather near the target, so a modulus not quite linear in the stiffness
/// still converges). The step ends when the modulus is within `rel_tol` of the target, or within its
/// standard error over the seeds (closer is chasing the scatter), or after 6 measurements.
pub fn calibrate_stiffness(
    m: &BulkMaterial,
    s: &Sizes,
    target: f64,
    seeds: &[u64],
    rel_tol: f64,
) -> Result<StiffnessFit> {
    calibrate_stiffness_with(m, s, target, seeds, rel_tol, &mut Journal::default())
}

/// [`calibrate_stiffness`] with its evaluations through `journal` (replayed from a checkpoint, or run
/// and recorded: [`crate::calibration_journal`]).
pub fn calibrate_stiffness_with(
    m: &BulkMaterial,
    s: &Sizes,
    target: f64,
    seeds: &[u64],
    rel_tol: f64,
    journal: &mut Journal,
) -> Result<StiffnessFit> {
    let mut at_k = |k: f64| -> Result<Stats> {
        let mut mk = m.clone();
        mk.normal_stiffness = k;
        mk.shear_stiffness = k;
        journal.stats(key("oedometer", &mk, s, seeds), || {
            confined_modulus_sim(&mk, s, seeds)
        })
    };
    let mut k0 = m.normal_stiffness;
    let mut first = None;
    for _ in 0..5 {
        match at_k(k0) {
            Ok(e) => {
                first = Some(e);
                break;
            }
            Err(ExperimentError::RunFailed(msg)) if msg.contains("overlap") => k0 *= 2.0,
            Err(e) => return Err(e),
        }
    }
    let first = first.ok_or_else(|| {
        ExperimentError::run_failed(format!(
            "the oedometer overlaps up to k = {:.3e} N/m",
            k0 / 2.0
        ))
    })?;
    let mut pts: Vec<(f64, Stats)> = vec![(k0, first)];
    let mut k1 = (k0 * target / pts[0].1.median).clamp(0.1 * k0, 10.0 * k0);
    if (k1 / k0 - 1.0).abs() < 0.1 {
        k1 = if k1 > k0 { 1.1 * k0 } else { 0.9 * k0 };
    }
    pts.push((k1, at_k(k1)?));
    loop {
        let xy: Vec<(f64, f64)> = pts.iter().map(|(k, e)| (*k, e.median)).collect();
        let (a, b) = fit_line(&xy).ok_or_else(|| ExperimentError::run_failed("no line fit"))?;
        if b <= 0.0 {
            return Err(ExperimentError::run_failed(format!(
                "the confined modulus does not grow with the stiffness: {xy:?}"
            )));
        }
        let k = (target - a) / b;
        if k <= 0.0 {
            return Err(ExperimentError::run_failed(format!(
                "the fitted line E_c = {a:.4e} + {b:.4e} k reaches {target:.4e} Pa at k = {k:.4e} N/m"
            )));
        }
        let e = at_k(k)?;
        let miss = (e.median - target).abs();
        let done = miss <= rel_tol * target || e.sem().is_some_and(|u| miss <= u) || pts.len() >= 5;
        pts.push((k, e.clone()));
        if done {
            // the local slope at the result: the line through it and its nearest neighbour in k
            let near = pts[..pts.len() - 1]
                .iter()
                .min_by(|x, y| (x.0 - k).abs().total_cmp(&(y.0 - k).abs()))
                .map(|(kk, ee)| (*kk, ee.median));
            let line = near
                .and_then(|n| fit_line(&[n, (k, e.median)]))
                .unwrap_or((a, b));
            return Ok(StiffnessFit {
                stiffness: k,
                line,
                at: e,
                history: pts.iter().map(|(k, e)| (*k, e.median, e.std)).collect(),
            });
        }
    }
}

/// Which steps to run.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Steps {
    /// Step 1, the density iteration.
    pub density: bool,
    /// Step 2, the stiffness.
    pub stiffness: bool,
    /// Step 3, the particle friction.
    pub friction: bool,
    /// Step 4, the particle-steel friction.
    pub steel: bool,
    /// Step 4, the particle-glass friction.
    pub glass: bool,
    /// Step 5, the check (bulk density, modulus, repose at the calibrated material).
    pub check: bool,
}

impl Steps {
    /// Every step.
    pub const ALL: Steps = Steps {
        density: true,
        stiffness: true,
        friction: true,
        steel: true,
        glass: true,
        check: true,
    };

    /// No step.
    pub const NONE: Steps = Steps {
        density: false,
        stiffness: false,
        friction: false,
        steel: false,
        glass: false,
        check: false,
    };
}

/// What one calibrated parameter came to.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord {
    /// `density`, `stiffness`, `friction`, `wall_friction_steel`, `wall_friction_glass`, `check`.
    pub name: &'static str,
    /// The calibrated value (SI; friction dimensionless), NaN for the check.
    pub value: f64,
    /// Its uncertainty (module docs), `None` with one seed.
    pub uncertainty: Option<f64>,
    /// The macro property matched at the calibrated value (metric name, statistics).
    pub reached: Vec<(&'static str, Stats)>,
    /// Measurements made (each over every seed).
    pub evaluations: usize,
    /// Whether the step met its criterion (bracketed, converged).
    pub converged: bool,
    /// Wall time of the step, s.
    pub wall_seconds: f64,
    /// Every evaluation: (parameter, macro median, macro std).
    pub history: Vec<(f64, f64, f64)>,
}

/// The result of [`calibrate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The calibrated material.
    pub material: BulkMaterial,
    /// The steps run, in order.
    pub steps: Vec<StepRecord>,
}

impl Calibration {
    /// The step named `name`.
    pub fn step(&self, name: &str) -> Option<&StepRecord> {
        self.steps.iter().find(|s| s.name == name)
    }

    /// The latest statistics of macro property `metric` reached by the calibrated material.
    pub fn reached(&self, metric: &str) -> Option<&Stats> {
        self.steps
            .iter()
            .rev()
            .flat_map(|s| s.reached.iter())
            .find(|(m, _)| *m == metric)
            .map(|(_, s)| s)
    }
}

pub(crate) fn sem_over_slope(at: &Stats, slope: f64) -> Option<f64> {
    at.sem()
        .filter(|_| slope.is_finite() && slope != 0.0)
        .map(|u| u / slope.abs())
}

/// The friction root find's options: mu in [0, 1.5], first step 0.1, bracket 0.005, 0.2 deg, 10
/// measurements.
pub const FRICTION_ROOT: RootOptions = RootOptions {
    lo: 0.0,
    hi: 1.5,
    step: 0.1,
    x_tol: 0.005,
    f_tol: 0.2,
    max_evals: 10,
    lookahead: false,
};

/// Runs the calibration (module docs) of the start material `start` against `t`, with the tests at
/// sizes `s` over `seeds`. `progress` is called with a line at each measurement.
pub fn calibrate(
    start: &BulkMaterial,
    t: &Targets,
    s: &Sizes,
    seeds: &[u64],
    steps: Steps,
    modulus_tol: f64,
    progress: impl FnMut(&str),
) -> Result<Calibration> {
    let mut journal = Journal::default();
    calibrate_with(
        start,
        t,
        s,
        seeds,
        steps,
        modulus_tol,
        progress,
        &mut journal,
    )
}

/// [`calibrate`] with every evaluation through `journal`: replayed from a checkpoint, or run and
/// recorded ([`crate::calibration_journal`]), so that a calibration can be checkpointed and resumed
/// with the same bits.
#[allow(clippy::too_many_arguments)]
pub fn calibrate_with(
    start: &BulkMaterial,
    t: &Targets,
    s: &Sizes,
    seeds: &[u64],
    steps: Steps,
    modulus_tol: f64,
    mut progress: impl FnMut(&str),
    journal: &mut Journal,
) -> Result<Calibration> {
    if start.dim != 2 {
        return Err(ExperimentError::impossible(
            "calibrate: only the 2D corn calibration (Table 1) so far; gravel (3D, Table 3) is left for later",
        ));
    }
    let mut m = start.clone();
    let mut out = Vec::new();
    if steps.density {
        progress("density: ratio iteration");
        let clock = StepClock::start(journal);
        let k = key(&format!("density to {:?}", t.bulk_density), &m, s, seeds);
        let runs = density_runs::<D2, _>(&m, seeds, journal, k, |seed| {
            bulk_params(&m, s, Some(t.bulk_density), seed)
        })?;
        let wall = clock.seconds(journal);
        let rho = Stats::of(runs.iter().map(|r| r.0).collect(), wall);
        let bulk = Stats::of(runs.iter().map(|r| r.1).collect(), wall);
        m.particle_density = rho.median;
        out.push(StepRecord {
            name: "density",
            value: rho.median,
            uncertainty: rho.sem(),
            reached: vec![("bulk_density_kg_per_m3", bulk)],
            evaluations: runs.iter().map(|r| r.2).max().unwrap_or(0),
            converged: runs.iter().all(|r| r.3),
            wall_seconds: wall,
            history: runs.iter().map(|r| (r.0, r.1, r.2 as f64)).collect(),
        });
    }
    if steps.stiffness {
        progress("stiffness: confined modulus, line fit");
        let clock = StepClock::start(journal);
        let f = calibrate_stiffness_with(&m, s, t.confined_modulus, seeds, modulus_tol, journal)?;
        m.normal_stiffness = f.stiffness;
        m.shear_stiffness = f.stiffness;
        let conv = ((f.at.median - t.confined_modulus) / t.confined_modulus).abs() <= modulus_tol;
        out.push(StepRecord {
            name: "stiffness",
            value: f.stiffness,
            uncertainty: sem_over_slope(&f.at, f.line.1),
            reached: vec![("confined_modulus_pa", f.at.clone())],
            evaluations: f.history.len(),
            converged: conv,
            wall_seconds: clock.seconds(journal),
            history: f.history,
        });
    }
    if steps.friction {
        progress("friction: root find on the internal friction angle");
        let clock = StepClock::start(journal);
        let base = m.clone();
        let r = find_root(
            |mu| {
                let mut mm = base.clone();
                mm.friction = mu;
                journal.stats(key("shear material", &mm, s, seeds), || {
                    shear_angle_sim(&mm, s, Against::Material, seeds)
                })
            },
            base.friction,
            t.friction_angle_deg,
            &FRICTION_ROOT,
        )?;
        m.friction = r.x;
        out.push(StepRecord {
            name: "friction",
            value: r.x,
            uncertainty: sem_over_slope(&r.at, r.slope),
            reached: vec![("friction_angle_deg", r.at.clone())],
            evaluations: r.history.len(),
            converged: r.bracketed,
            wall_seconds: clock.seconds(journal),
            history: r.history,
        });
    }
    {
        for (name, metric, against, target) in [
            (
                "wall_friction_steel",
                "steel_friction_angle_deg",
                Against::Steel,
                t.steel_angle_deg,
            ),
            (
                "wall_friction_glass",
                "glass_friction_angle_deg",
                Against::Glass,
                t.glass_angle_deg,
            ),
        ] {
            let on = match against {
                Against::Steel => steps.steel,
                _ => steps.glass,
            };
            if !on {
                continue;
            }
            progress(&format!("{name}: root find on the {metric}"));
            let clock = StepClock::start(journal);
            let base = m.clone();
            let x0 = match against {
                Against::Steel => base.steel_friction,
                _ => base.glass_friction,
            };
            let r = find_root(
                |mu| {
                    let mut mm = base.clone();
                    match against {
                        Against::Steel => mm.steel_friction = mu,
                        _ => mm.glass_friction = mu,
                    }
                    journal.stats(key(name, &mm, s, seeds), || {
                        shear_angle_sim(&mm, s, against, seeds)
                    })
                },
                x0,
                target,
                &FRICTION_ROOT,
            )?;
            match against {
                Against::Steel => m.steel_friction = r.x,
                _ => m.glass_friction = r.x,
            }
            out.push(StepRecord {
                name,
                value: r.x,
                uncertainty: sem_over_slope(&r.at, r.slope),
                reached: vec![(metric, r.at.clone())],
                evaluations: r.history.len(),
                converged: r.bracketed,
                wall_seconds: clock.seconds(journal),
                history: r.history,
            });
        }
    }
    if steps.check {
        progress("check: bulk density, confined modulus, angle of repose");
        let clock = StepClock::start(journal);
        let bulk = journal.stats(key("check bulk density", &m, s, seeds), || {
            bulk_density_sim(&m, s, seeds)
        })?;
        let ec = journal.stats(key("oedometer", &m, s, seeds), || {
            confined_modulus_sim(&m, s, seeds)
        })?;
        let rep = journal.stats(key("check repose", &m, s, seeds), || {
            repose_angle_sim(&m, s, seeds)
        })?;
        out.push(StepRecord {
            name: "check",
            value: f64::NAN,
            uncertainty: None,
            reached: vec![
                ("bulk_density_kg_per_m3", bulk),
                ("confined_modulus_pa", ec),
                ("angle_of_repose_deg", rep),
            ],
            evaluations: 3,
            converged: true,
            wall_seconds: clock.seconds(journal),
            history: Vec::new(),
        });
    }
    Ok(Calibration {
        material: m,
        steps: out,
    })
}

/// One row of Table 1.
#[derive(Clone, Debug, PartialEq)]
pub struct TableRow {
    /// What it is.
    pub property: &'static str,
    /// Its metric name in `report.json`.
    pub metric: &'static str,
    /// Unit, as printed.
    pub unit: &'static str,
    /// Measured (the target), where there is one.
    pub measured: Option<f64>,
    /// The paper's DEM value.
    pub paper: Option<f64>,
    /// Ours: mean.
    pub ours: Option<f64>,
    /// Ours: the seeds' standard deviation (macro) or the uncertainty (micro).
    pub spread: Option<f64>,
    /// The step that produced it.
    pub step: &'static str,
    /// That step's wall time, s.
    pub step_seconds: Option<f64>,
}

impl TableRow {
    /// `(ours - measured) / measured`.
    pub fn error_measured(&self) -> Option<f64> {
        Some((self.ours? - self.measured?) / self.measured?)
    }
    /// `(ours - paper) / paper`.
    pub fn error_paper(&self) -> Option<f64> {
        Some((self.ours? - self.paper?) / self.paper?)
    }
}

/// Table 1 (measured / paper DEM / ours) of a calibration against `t`.
pub fn table1(c: &Calibration, t: &Targets) -> Vec<TableRow> {
    let step_s = |n: &str| c.step(n).map(|s| s.wall_seconds);
    let micro = |n: &'static str| c.step(n).map(|s| (s.value, s.uncertainty));
    let macro_row = |property, metric, unit, measured, paper, step: &'static str| {
        let r = c.reached(metric);
        let who = c
            .steps
            .iter()
            .rev()
            .find(|s| s.reached.iter().any(|(m, _)| *m == metric))
            .map_or(step, |s| s.name);
        TableRow {
            property,
            metric,
            unit,
            measured: Some(measured),
            paper: Some(paper),
            ours: r.map(|s| s.median),
            spread: r.map(|s| s.std),
            step: who,
            step_seconds: step_s(who),
        }
    };
    let micro_row = |property, metric, unit, paper: Option<f64>, step: &'static str| {
        let v = micro(step);
        TableRow {
            property,
            metric,
            unit,
            measured: None,
            paper,
            ours: v.map(|x| x.0),
            spread: v.and_then(|x| x.1),
            step,
            step_seconds: step_s(step),
        }
    };
    vec![
        macro_row(
            "Internal friction angle",
            "friction_angle_deg",
            "deg",
            t.friction_angle_deg,
            24.0,
            "friction",
        ),
        macro_row(
            "Angle of repose",
            "angle_of_repose_deg",
            "deg",
            t.repose_angle_deg,
            24.0,
            "check",
        ),
        macro_row(
            "Average (bulk) density",
            "bulk_density_kg_per_m3",
            "kg/m^3",
            t.bulk_density,
            778.0,
            "density",
        ),
        macro_row(
            "Confined modulus",
            "confined_modulus_pa",
            "Pa",
            t.confined_modulus,
            1.52e6,
            "stiffness",
        ),
        macro_row(
            "Material-steel friction angle",
            "steel_friction_angle_deg",
            "deg",
            t.steel_angle_deg,
            14.0,
            "wall_friction_steel",
        ),
        macro_row(
            "Material-glass friction angle",
            "glass_friction_angle_deg",
            "deg",
            t.glass_angle_deg,
            12.0,
            "wall_friction_glass",
        ),
        micro_row(
            "Particle stiffness k_n = k_s",
            "stiffness_n_per_m",
            "N/m",
            Some(450e3),
            "stiffness",
        ),
        micro_row(
            "Particle density",
            "particle_density_kg_per_m3",
            "kg/m^3",
            Some(855.0),
            "density",
        ),
        micro_row(
            "Particle friction coefficient",
            "friction",
            "-",
            Some(0.12),
            "friction",
        ),
        micro_row(
            "Particle-steel friction coefficient",
            "wall_friction_steel",
            "-",
            None,
            "wall_friction_steel",
        ),
        micro_row(
            "Particle-glass friction coefficient",
            "wall_friction_glass",
            "-",
            None,
            "wall_friction_glass",
        ),
    ]
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:.6e}"))
}

fn short(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(x) if x.abs() >= 1e4 => format!("{x:.4e}"),
        Some(x) => format!("{x:.4}"),
    }
}

/// Table 1 as CSV: `property,metric,unit,measured,paper_dem,ours,ours_spread,rel_error_measured,
/// rel_error_paper,step,step_wall_seconds` (empty where there is none).
pub fn table_csv(rows: &[TableRow]) -> String {
    let mut s = String::from(
        "property,metric,unit,measured,paper_dem,ours,ours_spread,rel_error_measured,rel_error_paper,step,step_wall_seconds\n",
    );
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            r.property,
            r.metric,
            r.unit,
            num(r.measured),
            num(r.paper),
            num(r.ours),
            num(r.spread),
            num(r.error_measured()),
            num(r.error_paper()),
            r.step,
            num(r.step_seconds)
        );
    }
    s
}

/// Table 1 as a Markdown table.
pub fn table_markdown(rows: &[TableRow], header: &str) -> String {
    let mut s = format!(
        "{header}\n\n| property | unit | measured | paper DEM | ours (± spread) | error vs measured | error vs paper | step | step wall (s) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    let pct = |v: Option<f64>| v.map_or("-".into(), |x| format!("{:+.1} %", 100.0 * x));
    for r in rows {
        let ours = match (r.ours, r.spread) {
            (Some(o), Some(sp)) => format!("{} ± {}", short(Some(o)), short(Some(sp))),
            (o, _) => short(o),
        };
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.property,
            r.unit,
            short(r.measured),
            short(r.paper),
            ours,
            pct(r.error_measured()),
            pct(r.error_paper()),
            r.step,
            r.step_seconds.map_or("-".into(), |x| format!("{x:.1}"))
        );
    }
    s
}

/// One point of the `--sweep` (Figures 4 and 7).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// Particle friction.
    pub friction: f64,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Internal friction angle, deg (`Err`: the run failed, with why).
    pub angle: std::result::Result<Stats, String>,
    /// Confined modulus, Pa.
    pub modulus: std::result::Result<Stats, String>,
}

/// Figure 4's frictions.
pub const SWEEP_FRICTIONS: [f64; 4] = [0.10, 0.12, 0.20, 0.30];
/// Figure 7's stiffnesses, N/m.
pub const SWEEP_STIFFNESSES: [f64; 6] = [10e3, 50e3, 100e3, 300e3, 450e3, 500e3];

/// The sweep of Figures 4 and 7: every (friction, stiffness) pair of `m` (every point in
/// parallel; the results in the order of the pairs, so independent of the thread count). A failed
/// run (say, a runaway overlap at a low stiffness) is kept as its message, not an error.
pub fn sweep(
    m: &BulkMaterial,
    s: &Sizes,
    seeds: &[u64],
    mus: &[f64],
    ks: &[f64],
) -> Vec<SweepPoint> {
    let pairs: Vec<(f64, f64)> = mus
        .iter()
        .flat_map(|&mu| ks.iter().map(move |&k| (mu, k)))
        .collect();
    pairs
        .par_iter()
        .map(|&(mu, k)| {
            let mut mm = m.clone();
            mm.friction = mu;
            mm.normal_stiffness = k;
            mm.shear_stiffness = k;
            SweepPoint {
                friction: mu,
                stiffness: k,
                angle: shear_angle(&mm, s, Against::Material, seeds).map_err(|e| e.to_string()),
                modulus: confined_modulus(&mm, s, seeds).map_err(|e| e.to_string()),
            }
        })
        .collect()
}

/// The flags of `calibrate`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "calibrate",
    version,
    about = "Inverse calibration of the corn's micro parameters (Coetzee & Els 2009, section 3, Table 1)",
    after_help = "Checkpoints: the granularity is one evaluation (one macro property over the seeds). \
        --checkpoint-every S saves the evaluations done (checkpoint_evalNNNNNN.ckpt) after an evaluation once \
        S s of the sub-tests' simulated time, summed, have passed; --resume FILE replays them and runs the \
        rest, with the same results (wall times aside). A kill inside an evaluation loses that evaluation. \
        Neither flag goes with --sweep or --sweep-only."
)]
pub struct CalibrateCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// The material: corn (2D, Table 1) or gravel (3D, Table 3: density and the funnel angle of
    /// repose only; see the module `calibrate_gravel`).
    #[arg(long, value_enum, default_value_t = LabMaterial::Corn)]
    pub material: LabMaterial,
    /// Seeds each macro property is measured over [default: 2 quick, 3 standard, 5 paper].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub seeds: Option<usize>,
    /// Also run the sweep of Figures 4 and 7 (friction angle and confined modulus against
    /// stiffness for mu = 0.10, 0.12, 0.20, 0.30).
    #[arg(long)]
    pub sweep: bool,
    /// Only the sweep, no calibration.
    #[arg(long)]
    pub sweep_only: bool,
    /// Steps to run, comma-separated among density, stiffness, friction, walls (steel and glass;
    /// or one of steel, glass), check.
    #[arg(long, default_value = "density,stiffness,friction,walls,check")]
    pub steps: String,
    /// Start particle density, kg/m^3 [default: Table 1's 855].
    #[arg(long, value_name = "KG_PER_M3", value_parser = parse_positive)]
    pub start_density: Option<f64>,
    /// Start stiffness k_n = k_s, N/m [default: Table 1's 450e3].
    #[arg(long, value_name = "N_PER_M", value_parser = parse_positive)]
    pub start_stiffness: Option<f64>,
    /// Start particle friction [default: Table 1's 0.12].
    #[arg(long, value_name = "MU", value_parser = parse_positive)]
    pub start_friction: Option<f64>,
    /// Target bulk density, kg/m^3 [default: 778].
    #[arg(long, value_name = "KG_PER_M3", value_parser = parse_positive)]
    pub target_bulk_density: Option<f64>,
    /// Target internal friction angle, deg [default: 23].
    #[arg(long, value_name = "DEG", value_parser = parse_positive)]
    pub target_friction_angle: Option<f64>,
    /// Target confined modulus, Pa [default: 1.60e6].
    #[arg(long, value_name = "PA", value_parser = parse_positive)]
    pub target_confined_modulus: Option<f64>,
    /// Target material-steel friction angle, deg [default: 14.9].
    #[arg(long, value_name = "DEG", value_parser = parse_positive)]
    pub target_steel_angle: Option<f64>,
    /// Target material-glass friction angle, deg [default: 12].
    #[arg(long, value_name = "DEG", value_parser = parse_positive)]
    pub target_glass_angle: Option<f64>,
    /// Target angle of repose, deg (gravel only: the friction is calibrated to it) [default:
    /// Table 3's 41].
    #[arg(long, value_name = "DEG", value_parser = parse_positive)]
    pub target_repose_angle: Option<f64>,
    /// Relative tolerance of the stiffness step on the modulus.
    #[arg(long, default_value_t = 0.02, value_parser = parse_positive)]
    pub modulus_tolerance: f64,
    /// Bulk-density container, m: W,H [default: by fidelity].
    #[arg(long, value_name = "W,H")]
    pub container: Option<String>,
    /// Shear box length, m [default: by fidelity].
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub shear_length: Option<f64>,
    /// Oedometer width and height, m: W,H [default: by fidelity].
    #[arg(long, value_name = "W,H")]
    pub oedometer_size: Option<String>,
    /// Oedometer load-unload cycles [default: by fidelity].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub cycles: Option<usize>,
    /// Grains of the repose heap [default: by fidelity].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub repose_grains: Option<usize>,
}

fn positive_pair(flag: &str, s: &str) -> Result<Vec<f64>> {
    let v = vector(flag, s, 2)?;
    if v.iter().any(|&x| x <= 0.0) {
        return Err(ExperimentError::bad_flag(flag, s, "every size must be > 0"));
    }
    Ok(v)
}

impl CalibrateCli {
    /// The sizes at fidelity `f` with the flags' overrides; bad values exit 2.
    pub fn sizes(&self, f: Fidelity) -> Result<Sizes> {
        let mut s = Sizes::for_fidelity(f);
        if let Some(c) = &self.container {
            s.container = positive_pair("--container", c)?;
        }
        if let Some(l) = self.shear_length {
            s.shear_length = l;
        }
        if let Some(o) = &self.oedometer_size {
            let v = positive_pair("--oedometer-size", o)?;
            s.oedometer.width = v[0];
            s.oedometer.height = v[1];
        }
        if let Some(c) = self.cycles {
            s.oedometer.cycles = c;
        }
        if let Some(n) = self.repose_grains {
            s.repose_grains = n;
        }
        Ok(s)
    }

    /// The steps of `--steps`; an unknown name exits 2.
    pub fn steps(&self) -> Result<Steps> {
        let mut st = Steps::NONE;
        for w in self
            .steps
            .split(',')
            .map(str::trim)
            .filter(|w| !w.is_empty())
        {
            match w {
                "density" => st.density = true,
                "stiffness" => st.stiffness = true,
                "friction" => st.friction = true,
                "walls" => (st.steel, st.glass) = (true, true),
                "steel" => st.steel = true,
                "glass" => st.glass = true,
                "check" => st.check = true,
                _ => {
                    return Err(ExperimentError::bad_flag(
                        "--steps",
                        &self.steps,
                        "steps are density, stiffness, friction, walls (or steel, glass), check",
                    ))
                }
            }
        }
        Ok(st)
    }

    /// The targets: Table 1's, with the flags' overrides.
    pub fn targets(&self) -> Targets {
        let mut t = Targets::corn();
        t.bulk_density = self.target_bulk_density.unwrap_or(t.bulk_density);
        t.friction_angle_deg = self.target_friction_angle.unwrap_or(t.friction_angle_deg);
        t.confined_modulus = self.target_confined_modulus.unwrap_or(t.confined_modulus);
        t.steel_angle_deg = self.target_steel_angle.unwrap_or(t.steel_angle_deg);
        t.glass_angle_deg = self.target_glass_angle.unwrap_or(t.glass_angle_deg);
        t.repose_angle_deg = self.target_repose_angle.unwrap_or(t.repose_angle_deg);
        t
    }

    /// The start material: Table 1's, with the flags' overrides.
    pub fn start(&self) -> BulkMaterial {
        let mut m = self.material.bulk();
        m.particle_density = self.start_density.unwrap_or(m.particle_density);
        let k = self.start_stiffness.unwrap_or(m.normal_stiffness);
        m.normal_stiffness = k;
        m.shear_stiffness = k;
        m.friction = self.start_friction.unwrap_or(m.friction);
        m
    }
}

pub(crate) fn write_text(exp: &mut Experiment, file: &str, text: &str) -> Result<()> {
    crate::output::write_atomic(&exp.path(file), |w| w.write_all(text.as_bytes()))?;
    exp.record_file(file);
    Ok(())
}

/// Runs the program: the body of `main`.
pub fn run_calibrate(exp: &mut Experiment, cli: &CalibrateCli) -> Result<Report> {
    exp.common()
        .dim_among(cli.material.dim(), &[cli.material.dim()])?;
    if cli.material == LabMaterial::Gravel {
        return crate::calibrate_gravel::run_calibrate_gravel(exp, cli);
    }
    if cli.sweep || cli.sweep_only {
        for (flag, given) in [
            (
                "--checkpoint-every",
                exp.common().checkpoint_every.is_some(),
            ),
            ("--resume", exp.common().resume.is_some()),
        ] {
            if given {
                return Err(ExperimentError::bad_flag(
                    flag,
                    "given",
                    "not with --sweep or --sweep-only (checkpoints cover the calibration's evaluations, not the sweep)",
                ));
            }
        }
    }
    // the checkpoint key: every flag but the common ones that do not change the results
    let inputs = {
        let mut key = cli.clone();
        key.common = CommonArgs::default();
        crate::experiment::run_inputs(exp.common(), &key)
    };
    let saved = match exp.common().resume.clone() {
        Some(path) => crate::calibration_journal::read_checkpoint(&path, &inputs)?,
        None => Vec::new(),
    };
    let fid = exp.fidelity();
    let sizes = cli.sizes(fid)?;
    let steps = cli.steps()?;
    let n = cli.seeds.unwrap_or(fid.choose(2, 3, 5));
    let seeds: Vec<u64> = (0..n as u64).map(|i| exp.seed().wrapping_add(i)).collect();
    let targets = cli.targets();
    let start = cli.start();
    let quiet = exp.quiet();
    let mut r = exp.report(2);
    if !cli.sweep_only {
        let replay = saved.len();
        let every = exp.common().checkpoint_every;
        // the schedule counts the evaluations' simulated seconds, summed
        let done_s: f64 = saved.iter().map(|e| e.simulated_s).sum();
        let mut checkpoints = crate::experiment::CheckpointSchedule::new(every, 0.0, done_s);
        let ex = &mut *exp;
        let key = inputs.clone();
        let mut journal = Journal::new(
            saved,
            Some(Box::new(
                move |evals: &[crate::calibration_journal::Evaluation], t: f64| {
                    if checkpoints.due(t) {
                        crate::calibration_journal::write_checkpoint(ex, &key, evals)?;
                    }
                    Ok(())
                },
            )),
        );
        let c = calibrate_with(
            &start,
            &targets,
            &sizes,
            &seeds,
            steps,
            cli.modulus_tolerance,
            |msg| {
                if !quiet {
                    eprintln!("calibrate: {msg}");
                }
            },
            &mut journal,
        )?;
        let evaluations = journal.evaluations().len();
        let simulated = journal.simulated_s();
        drop(journal);
        r.simulated_s = simulated;
        r.metric("evaluations", evaluations as f64);
        if exp.common().resume.is_some() && !quiet {
            eprintln!("calibrate: {replay} evaluations replayed from the checkpoint");
        }
        record_calibration(exp, &mut r, &c, &targets)?;
    }
    if cli.sweep || cli.sweep_only {
        let clock = Instant::now();
        let pts = sweep(&start, &sizes, &seeds, &SWEEP_FRICTIONS, &SWEEP_STIFFNESSES);
        write_sweep(exp, &pts)?;
        r.metric("sweep_wall_s", clock.elapsed().as_secs_f64());
        r.metric(
            "sweep_failed_points",
            pts.iter()
                .filter(|p| p.angle.is_err() || p.modulus.is_err())
                .count() as f64,
        );
    }
    r.parameter("material", cli.material.as_str())
        .parameter_serialized("seeds", &seeds)?
        .parameter("steps", cli.steps.as_str())
        .parameter("sweep", cli.sweep || cli.sweep_only)
        .parameter("start_density_kg_per_m3", start.particle_density)
        .parameter("start_stiffness_n_per_m", start.normal_stiffness)
        .parameter("start_friction", start.friction)
        .parameter("start_wall_friction_steel", start.steel_friction)
        .parameter("start_wall_friction_glass", start.glass_friction)
        .parameter("local_damping", start.local_damping)
        .parameter("target_bulk_density_kg_per_m3", targets.bulk_density)
        .parameter("target_friction_angle_deg", targets.friction_angle_deg)
        .parameter("target_confined_modulus_pa", targets.confined_modulus)
        .parameter("target_steel_friction_angle_deg", targets.steel_angle_deg)
        .parameter("target_glass_friction_angle_deg", targets.glass_angle_deg)
        .parameter("modulus_tolerance", cli.modulus_tolerance)
        .parameter_serialized("container_m", &sizes.container)?
        .parameter("shear_length_m", sizes.shear_length)
        .parameter("shear_speed_m_per_s", sizes.shear_speed)
        .parameter("shear_normal_stress_pa", sizes.normal_stress)
        .parameter("oedometer_width_m", sizes.oedometer.width)
        .parameter("oedometer_height_m", sizes.oedometer.height)
        .parameter("oedometer_cycles", sizes.oedometer.cycles as f64)
        .parameter("oedometer_speed_m_per_s", sizes.oedometer.speed)
        .parameter("repose_grains", sizes.repose_grains as f64)
        .parameter("friction_root_x_tol", FRICTION_ROOT.x_tol)
        .parameter("friction_root_f_tol_deg", FRICTION_ROOT.f_tol);
    Ok(r)
}

fn record_calibration(
    exp: &mut Experiment,
    r: &mut Report,
    c: &Calibration,
    t: &Targets,
) -> Result<()> {
    let m = &c.material;
    r.metric("particle_density_kg_per_m3", m.particle_density)
        .metric("stiffness_n_per_m", m.normal_stiffness)
        .metric("friction", m.friction)
        .metric("wall_friction_steel", m.steel_friction)
        .metric("wall_friction_glass", m.glass_friction);
    for (step, metric) in [
        ("density", "particle_density_uncertainty_kg_per_m3"),
        ("stiffness", "stiffness_uncertainty_n_per_m"),
        ("friction", "friction_uncertainty"),
        ("wall_friction_steel", "wall_friction_steel_uncertainty"),
        ("wall_friction_glass", "wall_friction_glass_uncertainty"),
    ] {
        if let Some(s) = c.step(step) {
            r.metric_opt(metric, s.uncertainty);
        }
    }
    let macros = [
        ("bulk_density_kg_per_m3", "bulk_density_std_kg_per_m3"),
        ("friction_angle_deg", "friction_angle_std_deg"),
        ("confined_modulus_pa", "confined_modulus_std_pa"),
        ("angle_of_repose_deg", "angle_of_repose_std_deg"),
        ("steel_friction_angle_deg", "steel_friction_angle_std_deg"),
        ("glass_friction_angle_deg", "glass_friction_angle_std_deg"),
    ];
    for (metric, std) in macros {
        if let Some(s) = c.reached(metric) {
            r.metric(metric, s.median).metric(std, s.std);
        }
    }
    record_steps(r, c);
    let rows = table1(c, t);
    add_table_references(
        r,
        &rows,
        "Coetzee & Els 2009, Table 1, measured (the target)",
        "Coetzee & Els 2009, Table 1, DEM / calibrated",
    )?;
    let header = format!(
        "Table 1 (corn, 2D): measured, Coetzee & Els 2009 DEM, ours ({} fidelity, {} seeds); ours ± the seeds' standard deviation (macro) or the parameter's uncertainty (micro)",
        exp.fidelity(),
        c.steps.first().map_or(0, |s| s.reached.first().map_or(0, |x| x.1.values.len()))
    );
    write_text(exp, "table1.md", &table_markdown(&rows, &header))?;
    write_text(exp, "table1.csv", &table_csv(&rows))?;
    write_history(exp, c)
}

/// Each step's wall time, evaluations and convergence as metrics `<step>_step_wall_s`,
/// `<step>_evaluations`, `<step>_converged`.
pub(crate) fn record_steps(r: &mut Report, c: &Calibration) {
    for s in &c.steps {
        r.metric(&format!("{}_step_wall_s", s.name), s.wall_seconds)
            .metric(&format!("{}_evaluations", s.name), s.evaluations as f64)
            .metric(&format!("{}_converged", s.name), s.converged as u8 as f64);
    }
}

/// The measured and paper values of the table's rows whose metric the report holds, as references.
pub(crate) fn add_table_references(
    r: &mut Report,
    rows: &[TableRow],
    measured_source: &str,
    paper_source: &str,
) -> Result<()> {
    for row in rows {
        if r.metric_number(row.metric).is_none() {
            continue;
        }
        if let Some(v) = row.measured {
            r.add_reference(row.metric, v, measured_source)?;
        }
        if let Some(v) = row.paper {
            r.add_reference(row.metric, v, paper_source)?;
        }
    }
    Ok(())
}

/// `calibration_history.csv`: every evaluation of every step (`step,parameter,macro_median,macro_std`).
pub(crate) fn write_history(exp: &mut Experiment, c: &Calibration) -> Result<()> {
    let mut h = String::from("step,parameter,macro_median,macro_std\n");
    for s in &c.steps {
        for (x, y, z) in &s.history {
            h += &format!("{},{x:.9e},{y:.9e},{z:.9e}\n", s.name);
        }
    }
    write_text(exp, "calibration_history.csv", &h)
}

fn write_sweep(exp: &mut Experiment, pts: &[SweepPoint]) -> Result<()> {
    let mut rows = Vec::new();
    let mut csv = String::from(
        "friction,stiffness_n_per_m,friction_angle_deg,friction_angle_std_deg,confined_modulus_pa,confined_modulus_std_pa,error\n",
    );
    for p in pts {
        let (a, sa) = p
            .angle
            .as_ref()
            .map_or((f64::NAN, f64::NAN), |s| (s.median, s.std));
        let (e, se) = p
            .modulus
            .as_ref()
            .map_or((f64::NAN, f64::NAN), |s| (s.median, s.std));
        let err: Vec<String> = [p.angle.as_ref().err(), p.modulus.as_ref().err()]
            .into_iter()
            .flatten()
            .map(|m| m.replace([',', '\n'], ";"))
            .collect();
        csv += &format!(
            "{},{},{a:.6e},{sa:.6e},{e:.6e},{se:.6e},{}\n",
            p.friction,
            p.stiffness,
            err.join(" | ")
        );
        rows.push((p.friction, p.stiffness, a, e));
    }
    write_text(exp, "sweep.csv", &csv)?;
    let mut f4 = LinePlot::new(
        "Figure 4: internal friction angle against particle stiffness",
        "particle stiffness (kN/m)",
        "internal friction angle (deg)",
    );
    let mut f7 = LinePlot::new(
        "Figure 7: confined modulus against particle stiffness",
        "particle stiffness (kN/m)",
        "confined modulus (MPa)",
    );
    for mu in SWEEP_FRICTIONS {
        let sel: Vec<&(f64, f64, f64, f64)> = rows.iter().filter(|r| r.0 == mu).collect();
        f4 = f4.series(
            format!("mu = {mu:.2}"),
            sel.iter().map(|r| (r.1 * 1e-3, r.2)),
        );
        f7 = f7.series(
            format!("mu = {mu:.2}"),
            sel.iter().map(|r| (r.1 * 1e-3, r.3 * 1e-6)),
        );
    }
    exp.write_plot("figure4_friction_angle.png", &f4)?;
    exp.write_plot("figure7_confined_modulus.png", &f7)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(v: f64) -> Stats {
        Stats::of(vec![v], 0.0)
    }

    /// Brent's root find on a known increasing function, `g(x) = x^3 + x` with target 10 (root
    /// x = 2 exactly): bracketed from x0 = 0.1, found to 1e-6 within 30 evaluations; a target above
    /// the function's value at the upper bound gives the bound, not bracketed.
    #[test]
    fn root_find_on_a_closed_form() {
        let o = RootOptions {
            lo: 0.0,
            hi: 5.0,
            step: 0.1,
            x_tol: 1e-7,
            f_tol: 1e-9,
            max_evals: 30,
            lookahead: false,
        };
        let r = find_root(|x| Ok(stats(x * x * x + x)), 0.1, 10.0, &o).unwrap();
        assert!(r.bracketed && (r.x - 2.0).abs() < 1e-6, "{r:?}");
        assert!(r.history.len() <= 30);
        // slope of the last bracket's secant near the root: g'(2) = 13
        assert!((r.slope - 13.0).abs() < 0.5, "slope {}", r.slope);
        let r = find_root(|x| Ok(stats(x)), 1.0, 100.0, &o).unwrap();
        assert!(!r.bracketed && r.x == 5.0);
        // a noisy, non-monotone property that never reaches the target (the session 8 quick
        // gravel heaps: mu 0.53, 0.73, 1.13 gave 32.2, 39.2, 33.7 deg against 41): the nearest
        // evaluation, not the last, is returned, with its statistics
        let heaps = |x: f64| {
            Ok(stats(if x < 0.6 {
                32.2
            } else if x < 1.0 {
                39.2
            } else {
                33.7
            }))
        };
        let o3 = RootOptions {
            lo: 0.0,
            hi: 1.5,
            step: 0.2,
            max_evals: 3,
            ..o
        };
        let r = find_root(heaps, 0.53, 41.0, &o3).unwrap();
        assert!(!r.bracketed && (r.x - 0.73).abs() < 1e-12, "{r:?}");
        assert_eq!((r.at.median, r.history.len()), (39.2, 3));
        // a decreasing start side: target below g(x0)
        let r = find_root(|x| Ok(stats(2.0 * x)), 4.0, 1.0, &o).unwrap();
        assert!((r.x - 0.5).abs() < 1e-6, "{r:?}");
    }

    /// With the lookahead the bracketing asks for its points two at a time and reaches the same
    /// points and result as one at a time: the quick gravel heaps above (mu 0.53, then 0.73 and
    /// 1.13 together: 3 measurements in 2 calls), and the closed form (same root to the bits when
    /// the first point of a pair does not bracket; when it does, the pair's second point is spent).
    #[test]
    fn root_find_lookahead_batches_the_same_points() {
        let o3 = RootOptions {
            lookahead: false,
            ..crate::calibrate_gravel::GRAVEL_ROOT_QUICK
        };
        let heaps = |x: f64| {
            if x < 0.6 {
                32.2
            } else if x < 1.0 {
                39.2
            } else {
                33.7
            }
        };
        let serial = find_root(|x| Ok(stats(heaps(x))), 0.53, 41.0, &o3).unwrap();
        let mut calls = Vec::new();
        let on = RootOptions {
            lookahead: true,
            ..o3
        };
        let batched = find_root_batch(
            |xs| {
                calls.push(xs.to_vec());
                Ok(xs.iter().map(|&x| stats(heaps(x))).collect())
            },
            0.53,
            41.0,
            &on,
        )
        .unwrap();
        assert_eq!(serial, batched);
        assert_eq!(calls, vec![vec![0.53], vec![0.73, 0.53 + 0.2 + 0.4]]);
        // g(x) = x^3 + x to 10 from 0.1, step 0.1: 0.2, 0.4, 0.8, 1.6 do not bracket, 3.2 does
        let o = RootOptions {
            lo: 0.0,
            hi: 5.0,
            step: 0.1,
            x_tol: 1e-7,
            f_tol: 1e-9,
            max_evals: 30,
            lookahead: false,
        };
        let g = |x: f64| stats(x * x * x + x);
        let one = find_root(|x| Ok(g(x)), 0.1, 10.0, &o).unwrap();
        let mut sizes = Vec::new();
        let two = find_root_batch(
            |xs| {
                sizes.push(xs.len());
                Ok(xs.iter().map(|&x| g(x)).collect())
            },
            0.1,
            10.0,
            &RootOptions {
                lookahead: true,
                ..o
            },
        )
        .unwrap();
        assert!(sizes.iter().filter(|&&n| n == 2).count() >= 2, "{sizes:?}");
        assert!(two.bracketed && (two.x - 2.0).abs() < 1e-6, "{two:?}");
        // the pairs' points are the serial search's (to the bits), in its order
        let k = one.history.iter().position(|h| h.0 > 2.0).unwrap();
        assert_eq!(one.history[..=k], two.history[..=k]);
        // the journal keys of calibrations without the lookahead are those of the derived Debug
        assert_eq!(
            format!("{FRICTION_ROOT:?}"),
            "RootOptions { lo: 0.0, hi: 1.5, step: 0.1, x_tol: 0.005, f_tol: 0.2, max_evals: 10 }"
        );
        assert!(format!("{on:?}").ends_with("max_evals: 3, lookahead: true }"));
        // a batch that answers with the wrong count is an error, not a panic
        let e = find_root_batch(|_| Ok(Vec::new()), 0.1, 10.0, &o);
        assert!(e.is_err());
    }

    /// The least-squares line through exact points of y = 3 + 2 x is (3, 2) to round-off; one
    /// point, or points with one x, give none.
    #[test]
    fn line_fit() {
        let (a, b) = fit_line(&[(1.0, 5.0), (2.0, 7.0), (4.0, 11.0)]).unwrap();
        assert!((a - 3.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(fit_line(&[(1.0, 5.0)]).is_none());
        assert!(fit_line(&[(1.0, 5.0), (1.0, 6.0)]).is_none());
    }

    /// Sample statistics: mean 2, std 1, median 2 of (1, 2, 3); median 2.5 of (9, 1, 2, 3); standard
    /// error 1/sqrt 3; one value: std 0, no
    /// standard error.
    #[test]
    fn seed_statistics() {
        let s = Stats::of(vec![1.0, 2.0, 3.0], 0.0);
        assert_eq!((s.mean, s.std, s.median), (2.0, 1.0, 2.0));
        assert_eq!(Stats::of(vec![9.0, 1.0, 2.0, 3.0], 0.0).median, 2.5);
        assert!((s.sem().unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(Stats::of(vec![4.0], 0.0).sem(), None);
    }
}
