//! The `angle_of_repose` program (issue 5, item 4; Coetzee & Els 2009, sections 3.5 and 6.1):
//! grains poured onto a flat steel base form a heap; the angle is fitted to the heap's free
//! surface on both flanks ([`crate::heap`]).
//!
//! **`--method drop`** (corn, 2D, section 3.5: "approximately one thousand grains were dropped
//! from a fixed height of 100 mm"): the grains are released in batches from a source region one
//! grain layer wide... precisely: a box 5 grain sizes wide and 100 mm tall (3D: 400 mm, so that a
//! batch of gravel clumps fits), centred over the heap
//! axis, whose bottom lies `--drop-height` (100 mm) above the current top of the heap (a 2D heap
//! of 1000 corn grains is about 200 mm tall, higher than a release point fixed above the base,
//! so the height is kept above the heap). The heap's top is that of the landed grains: every
//! batch but the one still falling (session 10; before, the falling batch counted and the
//! release climbed about 100 mm a batch). The next batch is released when every sphere has fallen
//! below the last source box, and its box is never below that one.
//!
//! **`--method funnel`** (gravel, 3D, section 6.1: "dropped from a given height through a funnel
//! with a known diameter"): a steel cone (mesh wall; 2D: two segments) with outlet diameter
//! `--outlet` (default 5 gravel sieve sizes, 95 mm), walls 60 deg from the horizontal, 3 outlet
//! radii tall, its outlet `--drop-height` (default 150 mm) above the base; batches of 20 grains
//! are generated in a cylinder of the outlet radius from the funnel's mid-height up to 0.3 m above
//! its rim and flow out. The next batch is released as soon as every sphere is below that
//! generation region (as the drop method does), so the funnel is topped up while it discharges;
//! grains still in the region after 1 s, or a heap at the outlet with every grain below 5 cm/s,
//! end the pour (the funnel no longer discharges; the batches left are not released). The paper
//! gives neither the funnel's size nor its height: these are our choices.
//!
//! **Free fall at g (session 9).** The funnel pour damps grains in contact only
//! ([`dem::dem_integrator::LocalDamping::contacts_only`], [`crate::lab::Lab::damp_contacts_only`]): PFC's local
//! damping of 0.7 on every grain braked the batches' free fall to 0.3 g, and that, not the outlet,
//! set the pour's rate (the paragraph below). Quick, 100 grains, seed 1, one thread, the same
//! binary but for this: pour 2.71 s before and 1.60 s after, settle 2 s (cap) both, 41.4 and 35.5
//! s of CPU; angle two-flank 18.5 and 35.1 deg, radial 37.7 and 34.8 deg. The funnel's height now
//! depends on the fidelity ([`funnel_height`]), so that the 1000-grain paper heap does not reach
//! the outlet; and the 3D angle of repose is the radial fit ([`ReposeOutcome::angle_deg`],
//! [`crate::heap`]), the two-flank fit reported beside it.
//!
//! **The topped-up funnel (session 8).** Until session 8 the next batch waited until every grain
//! had left the funnel (or 1 s). Measured at quick (100 grains, seeds 1, 2, 3, release, one
//! thread, `nice`, the machine at load average 6-7): simulated time 5.87, 5.53, 5.14 s before and
//! 4.97, 4.70, 4.84 s after (pour 2.97, 2.70, 2.83 s, then the settle's 2 s cap every time), steps
//! -15, -14, -6 %, CPU 49.6, 49.6, 46.6 s before and 47.9, 47.5, 44.4 s after (more grains in
//! contact at once: more CPU a step). The angle: 27.3, 27.2, 31.5 deg before (28.7 ± 2.5), 34.6,
//! 12.4, 22.8 deg after (23.3 ± 11.1; Table 3: 41). The 12.4 deg heap has two crests 95 mm apart
//! and a hollow on the axis, so the two-flank fit runs one flank over the hollow; its pooled radial
//! angle ([`crate::heap::fit_radial`]) is 40.0 deg (the three: 36.0, 40.0, 22.3). No jam was seen
//! and no heap reached the outlet at 100 grains. The pour is not the outlet's rate (mass / Beverloo
//! flow, about 0.5 kg / 3 kg/s = 0.2 s for 100 grains): a batch takes about 0.55 s to fall out of
//! its 0.37 m tall generation region (free fall at the 0.3 g that local damping 0.7 leaves), so the
//! feed is 20 grains per 0.55 s (0.18 kg/s) and the funnel holds only the batch in flight. A
//! generation region as wide as the funnel at its mid-height (70-grain batches, the same loose
//! fraction) was tried: seeds 1 and 2 stopped after the first batch (still in the region after
//! 1 s), seed 1 with 6 grains arched in the outlet (95 mm, 5 grain sizes), and it was dropped.
//!
//! After the last batch the heap settles. Drop: speed < 5 mm/s (at most 5 s). Funnel: a 3D gravel
//! heap creeps at 1-2 cm/s for seconds (local damping does not act on a steady creep), and a
//! sphere that rolled off across the base rolls on, so only grains within the *reach* count (the
//! radius of a 20-degree cone of the charge's bulk volume, solid / 0.6, plus two grain sizes: well
//! outside a heap of the gravel's 41 deg) and the heap is settled at 1 cm/s or stopped after 2 s; grains beyond the
//! reach are not part of the heap. Surface points: every member's top
//! (centre height + radius) at signed distance `s` from the heap axis (2D `x`; 3D the radial
//! distance signed by `x`), binned by one grain size; flanks between 15 % and 85 % of the heap
//! height (toe and crest excluded).

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::experiment::{start_protocol, Experiment};
use crate::heap::{fit_flanks, surface_profile, FlankFit};
use crate::lab::{max_speed, Lab, LabDim, LabMaterial, SettleCriteria, SettleStart};
use crate::output::{vtk::VtkSeries, CirclePanel, CirclePlot, LinePlot};
use crate::report::Report;
use crate::validate::{parse_count, parse_positive};
use dem::dem_clump::generate::{Container, SampleTarget};
use dem::dem_walls::{MeshGeometry, MeshWall};
use dem_core::{DVec2, DVec3, Dim, VecOps, D2, D3};
use std::sync::Arc;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "angle_of_repose";

/// How the grains reach the base.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Dropped in batches from a height above the heap (corn, the paper's section 3.5).
    Drop,
    /// Poured through a funnel (gravel, section 6.1).
    Funnel,
}

/// Height of the drop method's source box (m), 2D and 3D: 100 mm, and 400 mm in 3D, where a
/// batch of 20 clumps does not place in a box 5 grain sizes wide and 100 mm tall (gravel: 3 of
/// 20; its three-sphere grains are up to 75 mm long).
const DROP_SOURCE_HEIGHT: [f64; 2] = [0.1, 0.4];

/// The flags of `angle_of_repose`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "angle_of_repose",
    version,
    about = "Angle of repose of a poured heap",
    after_help = "Checkpoints: --checkpoint-every S saves the pour (the batches, the falling batch) and the final settling, both methods; --resume FILE continues with the same bits."
)]
pub struct AngleOfReposeCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// The material: corn (2D) or gravel (3D) [default: corn for drop, gravel for funnel, corn
    /// when neither is given].
    #[arg(long, value_enum)]
    pub material: Option<LabMaterial>,
    /// How the grains are poured [default: drop for corn, funnel for gravel, as the paper did
    /// (sections 3.5 and 6.1)].
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Grains poured [default: quick 200 (corn) / 100 (gravel), standard and paper 1000].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub grains: Option<usize>,
    /// Drop height, m: drop, release above the heap top [default 0.1]; funnel, outlet above the
    /// base [default 0.15].
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub drop_height: Option<f64>,
    /// Funnel outlet diameter, m [default: 5 grain sizes].
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub outlet: Option<f64>,
}

/// The inputs of one heap.
#[derive(Clone, Debug, PartialEq)]
pub struct ReposeParams {
    /// The material.
    pub material: LabMaterial,
    /// The method.
    pub method: Method,
    /// Grains to pour.
    pub grains: usize,
    /// Drop height (module docs), m.
    pub drop_height: f64,
    /// Funnel outlet diameter, m.
    pub outlet: f64,
    /// Seed.
    pub seed: u64,
}

/// The heap and its fit.
#[derive(Clone, Debug, PartialEq)]
pub struct ReposeOutcome {
    /// The flank fit.
    pub fit: FlankFit,
    /// 3D: the flank of the pooled radial profile ([`crate::heap::fit_radial`]), the 3D angle
    /// of repose ([`ReposeOutcome::angle_deg`]); `None` in 2D or when it has too few points.
    pub radial: Option<crate::heap::FlankLine>,
    /// The surface profile `(s, height)`, m.
    pub profile: Vec<(f64, f64)>,
    /// Grains poured.
    pub grains: usize,
    /// Batches released.
    pub batches: usize,
    /// Whether the final settle met the speed criterion.
    pub settled: bool,
    /// Steps.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub simulated: f64,
    /// Simulated time at the end of the pour (the start of the final settle), s.
    pub pour_s: f64,
    /// Grains left in the funnel at the end (centre above the outlet; 0 for the drop method).
    pub in_funnel: usize,
}

fn funnel_wall<D: Dim>(
    outlet_r: f64,
    z0: f64,
    mat: dem_core::MaterialId,
) -> Result<(MeshWall<D>, f64)> {
    let h = 3.0 * outlet_r;
    let top_r = outlet_r + h / 60f64.to_radians().tan();
    let err = |e: dem::dem_walls::WallError| ExperimentError::impossible(e.to_string());
    let g = if D::N == 2 {
        MeshGeometry::polyline(
            vec![
                DVec2::new(-top_r, z0 + h),
                DVec2::new(-outlet_r, z0),
                DVec2::new(outlet_r, z0),
                DVec2::new(top_r, z0 + h),
            ],
            vec![[0, 1], [2, 3]],
        )
    } else {
        let n = 32u32;
        let mut v = Vec::new();
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            v.push(DVec3::new(outlet_r * a.cos(), outlet_r * a.sin(), z0));
            v.push(DVec3::new(top_r * a.cos(), top_r * a.sin(), z0 + h));
        }
        let mut t = Vec::new();
        for i in 0..n {
            let (b0, t0, b1, t1) = (2 * i, 2 * i + 1, 2 * ((i + 1) % n), 2 * ((i + 1) % n) + 1);
            t.push([b0, t0, b1]);
            t.push([b1, t0, t1]);
        }
        MeshGeometry::triangles(v, t)
    }
    .map_err(err)?;
    Ok((MeshWall::new(Arc::new(g), mat).map_err(err)?.rigid(), h))
}

/// The top of the heap without the last `in_flight` clumps (the batch still falling), m: the
/// drop method's release height is measured from it. (Until session 10 the falling batch was
/// counted: the next batch, released once the last had fallen out of its source box, started
/// 100 mm above that box, so the release point climbed 100 mm a batch: a 1000-grain corn heap
/// was dropped from up to 5 m, and its batch 20 fell at 3.3 m/s and overlapped past the limit.)
fn top_of_landed<D: LabDim>(lab: &Lab<D>, in_flight: usize) -> f64 {
    let c = lab.world.clumps();
    if c.is_empty() {
        return top_of_heap(lab);
    }
    let p = &lab.world.particles;
    (0..c.len().saturating_sub(in_flight))
        .flat_map(|b| c.members(b).iter())
        .map(|&i| p.position[i as usize].get(D::N - 1) + p.radius[i as usize])
        .fold(0.0, f64::max)
}

fn top_of_heap<D: LabDim>(lab: &Lab<D>) -> f64 {
    let p = &lab.world.particles;
    (0..p.len())
        .map(|i| p.position[i].get(D::N - 1) + p.radius[i])
        .fold(0.0, f64::max)
}

/// `(s, top)` of every particle (module docs).
pub fn surface_points<D: Dim>(p: &dem_core::ParticleSet<D>) -> Vec<(f64, f64)> {
    (0..p.len())
        .map(|i| {
            let x = D::to_3d(p.position[i]);
            let s = if D::N == 2 {
                x.x
            } else {
                x.x.signum() * (x.x * x.x + x.y * x.y).sqrt()
            };
            (s, x[D::N - 1] + p.radius[i])
        })
        .collect()
}

/// Pours and fits one heap in dimension `D`; `hook` runs after every chunk of steps with the
/// world and the steps so far (progress, checkpoints).
pub fn run_angle_of_repose<D: LabDim, F>(
    p: &ReposeParams,
    hook: F,
) -> Result<(ReposeOutcome, Lab<D>)>
where
    F: FnMut(&mut dem::World<D, dem::prelude::LinearSpringDashpot>) -> Result<()>,
{
    run_angle_of_repose_with(&p.material.bulk(), p, hook)
}

/// [`run_angle_of_repose`] of the material `bulk` (density, stiffness, frictions) instead of
/// the paper's: the library primitive of the calibration.
pub fn run_angle_of_repose_with<D: LabDim, F>(
    bulk: &crate::materials::BulkMaterial,
    p: &ReposeParams,
    mut hook: F,
) -> Result<(ReposeOutcome, Lab<D>)>
where
    F: FnMut(&mut dem::World<D, dem::prelude::LinearSpringDashpot>) -> Result<()>,
{
    run_angle_of_repose_resumable(bulk, p, None, |w, _| hook(w))
}

/// Where a heap is in its protocol: what a checkpoint holds beside the world.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct ReposeState<D: LabDim> {
    /// Grains generated so far.
    pub poured: usize,
    /// Batches generated so far.
    pub batches: usize,
    /// The phase.
    pub phase: ReposePhase,
    /// Height the last batch has to fall below before the next one, m.
    pub clear: f64,
    /// The clumps' mass properties ([`Lab::mass_properties`]).
    pub props: Vec<dem::dem_clump::MassProperties<D>>,
}

/// The phase of a heap's protocol.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ReposePhase {
    /// The last batch is falling since simulated time `t0`, s.
    Pouring {
        /// See the variant.
        t0: f64,
    },
    /// The final settling, since its start.
    Settling(SettleStart),
}

/// A checkpoint of [`run_angle_of_repose_resumable`]: the world's state and the protocol's.
pub type ReposeResume<D> = (
    dem::WorldState<
        D,
        <dem::prelude::LinearSpringDashpot as dem::dem_contact::ContactLaw<D>>::History,
    >,
    ReposeState<D>,
);

/// [`run_angle_of_repose_with`] that can continue from a checkpoint: `hook` runs after every chunk
/// of steps with the world and the protocol's state (with the world's, a checkpoint); `resume` is
/// such a checkpoint, from which the heap continues with the same bits as the run that saved it
/// (the scene, base and funnel, is rebuilt without simulating and the world's state restored).
pub fn run_angle_of_repose_resumable<D: LabDim, F>(
    bulk: &crate::materials::BulkMaterial,
    p: &ReposeParams,
    resume: Option<ReposeResume<D>>,
    mut hook: F,
) -> Result<(ReposeOutcome, Lab<D>)>
where
    F: FnMut(&mut dem::World<D, dem::prelude::LinearSpringDashpot>, &ReposeState<D>) -> Result<()>,
{
    let mut lab = Lab::<D>::new(bulk, bulk.particle_density)?;
    let steel = lab.steel;
    lab.add_plane(D::Vector::ZERO, D::up(), steel)?;
    let g = D::grain_size();
    let up = D::N - 1;
    let batch = 20;
    let funnel = match p.method {
        Method::Funnel => {
            // the batches fall at g (module docs)
            lab.damp_contacts_only();
            let (w, h) = funnel_wall::<D>(0.5 * p.outlet, p.drop_height, steel)?;
            lab.world
                .add_mesh_wall(w)
                .map_err(|e| ExperimentError::run_failed(e.to_string()))?;
            Some(h)
        }
        Method::Drop => None,
    };
    let mut st = match resume {
        Some((world, st)) => {
            lab.restore(world, st.props.clone())?;
            st
        }
        None => ReposeState {
            poured: 0,
            batches: 0,
            phase: ReposePhase::Pouring { t0: 0.0 },
            clear: 0.0,
            props: Vec::new(),
        },
    };
    // a resumed pour continues with the check after the chunk its checkpoint was taken at
    let mut resumed_pour = st.batches > 0 && matches!(st.phase, ReposePhase::Pouring { .. });
    let chunk = 200u64;
    while !matches!(st.phase, ReposePhase::Settling(_)) && (resumed_pour || st.poured < p.grains) {
        if !resumed_pour {
            let n = batch.min(p.grains - st.poured);
            let (region, clear) = match funnel {
                Some(h) => {
                    let base = D::up() * (p.drop_height + 0.5 * h);
                    let c = Container::Cylinder {
                        base,
                        radius: 0.5 * p.outlet,
                        height: 0.5 * h + 0.3,
                    };
                    // the next batch goes as soon as this one is below the generation region
                    // (module docs): the funnel stays topped up
                    (c, p.drop_height + 0.5 * h)
                }
                None => {
                    // the batch before this one (every batch but the last is full) may still fall
                    let in_flight = if st.batches == 0 {
                        0
                    } else {
                        st.poured - batch * (st.batches - 1)
                    };
                    // never below the last box: every sphere is below that one (the release
                    // waits for it), so the new batch overlaps nothing
                    let z = (top_of_landed(&lab, in_flight) + p.drop_height).max(st.clear);
                    let half = 2.5 * g;
                    let mut a = [-half; 3];
                    let mut b = [half; 3];
                    a[up] = z;
                    b[up] = z + DROP_SOURCE_HEIGHT[D::N - 2];
                    let lo = D::Vector::from_components(&a[..D::N]).expect("D::N components");
                    let hi = D::Vector::from_components(&b[..D::N]).expect("D::N components");
                    (Container::Box { min: lo, max: hi }, z)
                }
            };
            lab.rain(
                &region,
                SampleTarget::Count(n),
                p.seed.wrapping_add(st.batches as u64),
            )?;
            st.poured += n;
            st.batches += 1;
            st.phase = ReposePhase::Pouring {
                t0: lab.world.time(),
            };
            st.clear = clear;
            st.props = lab.mass_properties().to_vec();
        }
        let ReposePhase::Pouring { t0 } = st.phase else {
            unreachable!("pouring")
        };
        loop {
            if !resumed_pour {
                lab.world
                    .run(chunk)
                    .map_err(|e| ExperimentError::run_failed(e.to_string()))?;
                hook(&mut lab.world, &st)?;
            }
            resumed_pour = false;
            // the generation region must be clear of every sphere, not only of the clumps'
            // centres (the funnel is full below it; a drop batch starts right above the last)
            let above = {
                let pp = &lab.world.particles;
                (0..pp.len()).any(|i| pp.position[i].get(up) + pp.radius[i] > st.clear)
            };
            if !above || lab.world.time() - t0 > 1.0 {
                break;
            }
        }
        if funnel.is_some() {
            // grains still in the generation region after 1 s: the funnel does not discharge
            // (the heap reached the outlet, or the funnel jammed); a new batch would overlap them
            let pp = &lab.world.particles;
            let blocked = (0..pp.len()).any(|i| pp.position[i].get(up) + pp.radius[i] > st.clear);
            if blocked
                || (top_of_heap(&lab) > p.drop_height - 0.5 * g && max_speed(&lab.world) < 0.05)
            {
                break; // the heap reached the outlet
            }
        }
    }
    let crit = match funnel {
        // a 3D gravel heap creeps at 1-2 cm/s for seconds (local damping does not act on a
        // steady creep): settled at 1 cm/s, or stopped after 2 s
        Some(_) => SettleCriteria {
            speed: 0.01,
            min_time: 0.2,
            max_time: 2.0,
            ..SettleCriteria::default()
        },
        None => SettleCriteria {
            min_time: 0.2,
            ..SettleCriteria::default()
        },
    };
    let (start, resumed_settle) = match st.phase {
        ReposePhase::Settling(start) => (start, true),
        ReposePhase::Pouring { .. } => (
            SettleStart {
                time: lab.world.time(),
                steps: lab.world.steps(),
            },
            false,
        ),
    };
    st.phase = ReposePhase::Settling(start);
    let (out, pts) = if funnel.is_some() {
        // the heap's reach: the radius of a cone of the charge's bulk volume (solid / 0.6) at
        // 20 deg plus two grain sizes, well outside a heap of the gravel's 41 deg; grains beyond
        // it rolled away
        let solid: f64 = lab
            .world
            .clumps()
            .bodies()
            .iter()
            .map(|b| b.mass)
            .sum::<f64>()
            / lab.particle_density();
        let bulk_volume = solid / 0.6;
        let cone = if D::N == 2 {
            (bulk_volume / bulk.depth / 20f64.to_radians().tan()).sqrt()
        } else {
            (3.0 * bulk_volume / (std::f64::consts::PI * 20f64.to_radians().tan())).cbrt()
        };
        let reach = cone + 2.0 * g;
        let out =
            lab.settle_from_near_axis(&crit, start, resumed_settle, reach, |w| hook(w, &st))?;
        let mut pts = surface_points(&lab.world.particles);
        // grains still in the funnel and grains that rolled away are not part of the heap
        pts.retain(|&(s, top)| top < p.drop_height && s.abs() <= reach);
        (out, pts)
    } else {
        let out = lab.settle_from(&crit, start, resumed_settle, |w| hook(w, &st))?;
        (out, surface_points(&lab.world.particles))
    };
    let profile = surface_profile(&pts, g);
    let fit = fit_flanks(&profile, 0.15, 0.85)?;
    let radial = if D::N == 3 {
        crate::heap::fit_radial(&pts, g, 0.15, 0.85).ok()
    } else {
        None
    };
    let outcome = ReposeOutcome {
        fit,
        radial,
        profile,
        grains: lab.world.clumps().len(),
        batches: st.batches,
        settled: out.settled,
        steps: lab.world.steps(),
        // the step the world chose for the grains (constant: the same grains throughout)
        dt: lab
            .world
            .dt()
            .map_err(|e| ExperimentError::run_failed(e.to_string()))?,
        simulated: lab.world.time(),
        pour_s: start.time,
        in_funnel: match funnel {
            Some(_) => lab
                .world
                .clumps()
                .bodies()
                .iter()
                .filter(|b| b.position.get(up) > p.drop_height)
                .count(),
            None => 0,
        },
    };
    Ok((outcome, lab))
}

/// The funnel outlet's default height above the base at fidelity `f`, m: 150 mm at quick (60-100
/// grains), 250 mm at standard (300), 350 mm at paper (1000). The outlet stays above the heap: a
/// cone of 45 deg holding 1000 gravel grains (about 15-22 kg, bulk volume at a solid fraction of
/// 0.6) is 0.23-0.26 m tall. Until session 9 every fidelity had 150 mm, and the paper heap reached
/// the outlet after 200 grains (the pour then ends: 161 grains on the base, 39 in the funnel).
pub fn funnel_height(f: crate::Fidelity) -> f64 {
    f.choose(0.15, 0.25, 0.35)
}

impl ReposeOutcome {
    /// The angle of repose, degrees: in 3D the pooled radial fit (the whole conical surface,
    /// independent of a split plane) when it has its 3 points, else the two-flank fit; in 2D the
    /// two-flank fit ([`crate::heap`]).
    pub fn angle_deg(&self) -> f64 {
        self.radial.map_or(self.fit.angle_deg, |l| l.angle_deg)
    }
}

impl AngleOfReposeCli {
    /// The resolved inputs.
    pub fn params(&self, f: crate::Fidelity, seed: u64) -> ReposeParams {
        let material = self.material.unwrap_or(match self.method {
            Some(Method::Funnel) => LabMaterial::Gravel,
            Some(Method::Drop) | None => LabMaterial::Corn,
        });
        let method = self.method.unwrap_or(match material {
            LabMaterial::Corn => Method::Drop,
            LabMaterial::Gravel => Method::Funnel,
        });
        let g = match material {
            LabMaterial::Corn => D2::grain_size(),
            LabMaterial::Gravel => D3::grain_size(),
        };
        // gravel: the quick calibration's heap, which reaches the outlet (150 until session 7)
        let quick = if material == LabMaterial::Corn {
            200
        } else {
            100
        };
        ReposeParams {
            material,
            method,
            grains: self.grains.unwrap_or_else(|| f.choose(quick, 1000, 1000)),
            drop_height: self.drop_height.unwrap_or(match method {
                Method::Drop => 0.1,
                Method::Funnel => funnel_height(f),
            }),
            outlet: self.outlet.unwrap_or(5.0 * g),
            seed,
        }
    }
}

/// Runs the program: the body of `main`.
pub fn run_angle_of_repose_program(exp: &mut Experiment, cli: &AngleOfReposeCli) -> Result<Report> {
    let p = cli.params(exp.fidelity(), exp.seed());
    let dim = exp
        .common()
        .dim_among(p.material.dim(), &[p.material.dim()])?;
    match dim {
        2 => program::<D2>(exp, &p),
        _ => program::<D3>(exp, &p),
    }
}

fn program<D: LabDim>(exp: &mut Experiment, p: &ReposeParams) -> Result<Report> {
    let (inputs, resumed, progress) =
        start_protocol::<D, _, ReposeState<D>>(Some(exp), p, 300_000, "pouring")?;
    let mut checkpoints = exp.checkpoint_schedule(0.0, resumed.as_ref().map_or(0.0, |r| r.time_s));
    let resume = resumed.map(|r| (r.world, r.protocol));
    let (o, lab) =
        run_angle_of_repose_resumable::<D, _>(&p.material.bulk(), p, resume, |w, st| {
            progress.set_position(w.steps());
            if checkpoints.due(w.time()) {
                exp.save_checkpoint(w, &inputs, st)?;
            }
            Ok(())
        })?;
    progress.finish();
    let (s, h): (Vec<f64>, Vec<f64>) = o.profile.iter().copied().unzip();
    exp.write_csv_columns("profile.csv", &["s_m", "height_m"], &[&s, &h])?;
    let line = |l: &crate::heap::FlankLine| {
        let xs = [l.s_range.0, l.s_range.1];
        let ys = [l.intercept + l.slope * xs[0], l.intercept + l.slope * xs[1]];
        (xs, ys)
    };
    // the flanks fitted (a flank too short to fit is not drawn: crate::heap)
    let flanks: Vec<(&str, crate::heap::FlankLine)> =
        [("left", o.fit.left), ("right", o.fit.right)]
            .into_iter()
            .filter_map(|(side, l)| l.map(|l| (side, l)))
            .collect();
    let mut plot = LinePlot::new("Heap surface and flank fits", "s (m)", "height (m)").series_xy(
        "surface (highest per bin)",
        &s,
        &h,
    );
    for (side, l) in &flanks {
        let (x, y) = line(l);
        plot = plot.series_xy(format!("{side} {:.1} deg", l.angle_deg), &x, &y);
    }
    exp.write_plot("profile.png", &plot)?;
    // the heap with the fitted lines, drawn to scale
    let pp = &lab.world.particles;
    let mut panel = CirclePanel {
        title: format!("heap (mm), angle {:.1} deg", o.angle_deg()),
        ..Default::default()
    };
    for (i, (s, _)) in surface_points::<D>(pp).into_iter().enumerate() {
        let z = D::to_3d(pp.position[i])[D::N - 1];
        panel
            .circles
            .push((s * 1e3, z * 1e3, pp.radius[i] * 1e3, 0));
    }
    for (xs, ys) in flanks.iter().map(|(_, l)| line(l)) {
        for k in 0..=30 {
            let f = k as f64 / 30.0;
            panel.circles.push((
                (xs[0] + f * (xs[1] - xs[0])) * 1e3,
                (ys[0] + f * (ys[1] - ys[0])) * 1e3,
                1.0,
                3,
            ));
        }
    }
    CirclePlot {
        panels: vec![panel],
        panel_size: (900, 500),
    }
    .write_png(exp.path("heap.png"))?;
    exp.record_file("heap.png");
    let mut series = VtkSeries::new(exp.out_dir(), "heap")?;
    series.write_frame(lab.world.time(), &lab.world.particles, &lab.world.walls)?;
    for f in [
        "heap.pvd",
        "heap_000000.vtu",
        "heap_walls.pvd",
        "heap_walls_000000.vtp",
    ] {
        if exp.path(f).exists() {
            exp.record_file(f);
        }
    }

    let bulk = p.material.bulk();
    let mut r = exp.report(D::N as u8);
    r.particles(lab.world.particles.len())
        .stepping(o.steps, o.dt);
    r.simulated_s = o.simulated;
    r.metric("angle_of_repose_deg", o.angle_deg());
    if D::N == 3 {
        // the two-flank fit beside the radial one (module docs)
        r.metric("two_flank_angle_of_repose_deg", o.fit.angle_deg);
    }
    // a flank too short to fit has no angle: its metric is left out, `flanks_fitted` says so
    for (name, l) in [
        ("left_flank_angle_deg", o.fit.left),
        ("right_flank_angle_deg", o.fit.right),
    ] {
        if let Some(l) = l {
            r.metric(name, l.angle_deg);
        }
    }
    if let Some(l) = o.radial {
        r.metric("radial_angle_of_repose_deg", l.angle_deg);
    }
    if D::N == 3 {
        r.parameter(
            "angle_fit",
            if o.radial.is_some() {
                "radial"
            } else {
                "two flanks"
            },
        );
    }
    r.metric("flanks_fitted", o.fit.flanks_fitted() as f64)
        .metric("heap_height_m", o.fit.height)
        .metric("flank_points", o.fit.points_fitted() as f64)
        .metric("grains", o.grains as f64)
        .metric("pour_s", o.pour_s)
        .metric("settle_s", o.simulated - o.pour_s)
        .metric("grains_in_funnel", o.in_funnel as f64)
        .metric("batches", o.batches as f64)
        .metric("settled", o.settled as u8 as f64);
    if let Some(t) = bulk.target("angle_of_repose_deg") {
        r.add_reference(t.metric, t.value, &format!("{} ({})", t.source, bulk.name))?;
    }
    if p.material == LabMaterial::Corn {
        r.add_reference(
            "angle_of_repose_deg",
            24.0,
            "Coetzee & Els 2009, Table 1, DEM",
        )?;
    }
    r.parameter("material", p.material.as_str())
        .parameter("method", format!("{:?}", p.method).to_lowercase())
        .parameter("grains", p.grains as f64)
        .parameter("drop_height_m", p.drop_height)
        .parameter("outlet_m", p.outlet)
        .parameter("particle_density_kg_per_m3", bulk.particle_density)
        .parameter("normal_stiffness_n_per_m", bulk.normal_stiffness)
        .parameter("friction", bulk.friction)
        .parameter("base_friction", bulk.steel_friction)
        .parameter("local_damping", bulk.local_damping)
        .parameter("depth_m", bulk.depth)
        .parameter("bin_m", D::grain_size())
        .parameter("toe_fraction", 0.15)
        .parameter("crest_fraction", 0.85);
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem::prelude::D2;

    /// The drop method releases every batch `drop_height` above the heap's landed grains (the
    /// paper's fixed 100 mm), not above the batch still falling: over four 20-grain corn batches
    /// each new batch's lowest sphere starts between 100 and 200 mm (the source box's height)
    /// above the top of the grains released two batches or more before it. Until session 10
    /// the release climbed by about 100 mm a batch (batch 4 started about 400 mm up). The run is
    /// stopped by the hook after the fourth release (the settle is not needed).
    #[test]
    fn drop_batches_start_a_fixed_height_above_the_landed_heap() {
        let p = ReposeParams {
            material: LabMaterial::Corn,
            method: Method::Drop,
            grains: 100,
            drop_height: 0.1,
            outlet: 0.0,
            seed: 3,
        };
        let mut seen = vec![0usize];
        let mut gaps = Vec::new();
        let r =
            run_angle_of_repose_with::<D2, _>(&crate::materials::BulkMaterial::corn(), &p, |w| {
                let c = w.clumps();
                if c.len() > *seen.last().expect("one") {
                    let before = seen[seen.len().saturating_sub(2)];
                    let top_of = |b: usize| {
                        c.members(b)
                            .iter()
                            .map(|&i| {
                                w.particles.position[i as usize].y + w.particles.radius[i as usize]
                            })
                            .fold(f64::MIN, f64::max)
                    };
                    let low_of = |b: usize| {
                        c.members(b)
                            .iter()
                            .map(|&i| {
                                w.particles.position[i as usize].y - w.particles.radius[i as usize]
                            })
                            .fold(f64::MAX, f64::min)
                    };
                    let landed = (0..before).map(top_of).fold(0.0, f64::max);
                    let low = (*seen.last().expect("one")..c.len())
                        .map(low_of)
                        .fold(f64::MAX, f64::min);
                    gaps.push(low - landed);
                    seen.push(c.len());
                    if seen.len() > 4 {
                        return Err(ExperimentError::run_failed("enough batches"));
                    }
                }
                Ok(())
            });
        assert!(r.is_err(), "stopped by the hook");
        assert_eq!(gaps.len(), 4, "{gaps:?}");
        for (k, g) in gaps.iter().enumerate() {
            assert!(
                (0.095..0.2).contains(g),
                "batch {}: starts {g} m above the landed heap",
                k + 1
            );
        }
    }
}
