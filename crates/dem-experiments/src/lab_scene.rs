//! The corn (2D) world of the `direct_shear` and `oedometer` programs: the contact law and the
//! pair parameters of [`BulkMaterial`], and a self-contained fill ([`fill_corn_local`]).
//!
//! The fill is local to these two programs until the shared laboratory primitives land; it is
//! kept in one function so that it can be swapped for the shared one.
//!
//! Contact parameters (Coetzee & Els 2009, Table 1), the convention of [`crate::lab::Lab`]:
//! the `k_n = k_s` of a [`BulkMaterial`] is PFC's *particle* stiffness (450 kN/m for corn). Two
//! grains in series make a grain-grain contact of `k_n / 2`; walls are rigid (PFC walls of
//! infinite stiffness, as [`crate::lab::Lab`]'s and `silo_2d`'s), so a grain-wall contact has the
//! grain's own `k_n`. Friction: the particle friction between grains, the material's wall
//! friction against walls. No viscous dashpot: the paper used PFC's local damping (0.7) only.

use crate::error::{ExperimentError, Result, ResultExt};
use crate::materials::BulkMaterial;
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{
    generate, Container, SampleSettings, SampleTarget, ShapeDistribution,
};
use dem::dem_contact::{DashpotSpec, LinearParams, LinearSpringDashpot};
use dem::prelude::*;
use dem_core::DVec2;

/// The corn world: 2D, linear spring (no dashpot), gravity, local damping.
pub type CornWorld = World<D2, LinearSpringDashpot>;

/// Materials of a [`CornWorld`].
#[derive(Copy, Clone, Debug)]
pub struct CornMaterials {
    /// The grains.
    pub grain: MaterialId,
    /// Steel walls (friction `steel_friction`).
    pub steel: MaterialId,
    /// Glass walls (friction `glass_friction`).
    pub glass: MaterialId,
    /// Frictionless walls (a smooth loading platen).
    pub smooth: MaterialId,
}

/// A 2D corn world of depth `material.depth` with gravity -9.81 m/s^2 along y, local damping
/// `material.local_damping`, time step `safety` x the stable limit, and the four materials of
/// [`CornMaterials`] with their contact parameters (see the module docs). A contact overlapping
/// more than `max_overlap` x the smaller radius stops the run.
pub fn corn_world(
    material: &BulkMaterial,
    safety: f64,
    max_overlap: f64,
) -> Result<(CornWorld, CornMaterials)> {
    if material.dim != 2 {
        return Err(ExperimentError::bad_flag(
            "--material",
            material.name,
            "this program has only the 2D corn scene so far (gravel needs the 3D box of mesh walls)",
        ));
    }
    let mut mats = MaterialTable::new();
    let (kn, ks) = (material.normal_stiffness, material.shear_stiffness);
    let grain = Material::new(material.name, material.particle_density)
        .and_then(|m| m.with_stiffness(kn, ks))
        .and_then(|m| m.with_friction(material.friction))
        .run_failed("grain material")?;
    let grain = mats.add(grain).run_failed("grain material")?;
    // wall materials: their stiffness is not used (the contact parameters are set below)
    let wall = |name: &str| -> Result<Material> {
        Material::new(name, 7850.0)
            .and_then(|m| m.with_stiffness(kn, ks))
            .run_failed("wall material")
    };
    let steel = mats.add(wall("steel")?).run_failed("wall material")?;
    let glass = mats.add(wall("glass")?).run_failed("wall material")?;
    let smooth = mats.add(wall("smooth")?).run_failed("wall material")?;
    let cfg = WorldConfig::<D2> {
        depth: material.depth,
        local_damping: Some(LocalDamping::new(material.local_damping).run_failed("damping")?),
        safety_factor: safety,
        max_overlap_fraction: max_overlap,
        ..WorldConfig::default()
    };
    let law = LinearSpringDashpot::new()
        .with_dashpot(DashpotSpec::None)
        .run_failed("law")?;
    let mut w = World::new(law, mats, cfg).run_failed("world")?;
    // PFC: particle stiffnesses in series between grains (k / 2), a rigid wall takes the grain's k
    let p = |share: f64, mu: f64| {
        LinearParams::direct(share * kn, share * ks, mu, DashpotSpec::None)
            .run_failed("contact parameters")
    };
    w.set_pair_params(grain, grain, p(0.5, material.friction)?);
    w.set_wall_params(grain, steel, p(1.0, material.steel_friction)?);
    w.set_wall_params(grain, glass, p(1.0, material.glass_friction)?);
    w.set_wall_params(grain, smooth, p(1.0, 0.0)?);
    Ok((
        w,
        CornMaterials {
            grain,
            steel,
            glass,
            smooth,
        },
    ))
}

/// Height of the loose sample of the shear box and the oedometer before it settles, as a multiple
/// of the settled fill height: 3 (2.4 left the random placement in the smallest boxes, 60 mm wide,
/// one grain short for some seeds).
pub const LOOSE_HEIGHT_FACTOR: f64 = 3.0;

/// The bulk density the shear box and the oedometer are filled at, kg/m^3: the material's measured
/// one (778 for corn).
pub fn fill_bulk_density(material: &BulkMaterial) -> f64 {
    material
        .target("bulk_density_kg_per_m3")
        .map_or(778.0, |t| t.value)
}

/// What [`fill_corn_local`] did.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FillOutcome {
    /// Clumps added.
    pub clumps: usize,
    /// Their mass, kg.
    pub mass: f64,
    /// Whether they came to rest within the time allowed.
    pub settled: bool,
    /// Simulated time of the fill, s.
    pub time: f64,
    /// Height of the highest grain surface after settling, m.
    pub top: f64,
}

/// The local fill of these programs (to be replaced by the shared laboratory primitive): corn
/// clumps of `mass` kg (the built-in corn template and size distribution, seeded by `seed`)
/// placed loose in the box `[x0, x1] x [y0, y0 + loose_height]`, added to `world` and settled
/// under gravity (until every grain is slower than 5 mm/s, at least 0.3 s, at most `max_time`
/// s). The container walls must already be in the world.
#[allow(clippy::too_many_arguments)]
pub fn fill_corn_local(
    world: &mut CornWorld,
    grain: MaterialId,
    material: &BulkMaterial,
    x: (f64, f64),
    y0: f64,
    loose_height: f64,
    mass: f64,
    seed: u64,
    max_time: f64,
) -> Result<FillOutcome> {
    let shapes = ShapeDistribution::single(builtin::corn(), builtin::corn_size());
    let container = Container::<D2>::Box {
        min: DVec2::new(x.0, y0),
        max: DVec2::new(x.1, y0 + loose_height),
    };
    let mut set = SampleSettings::new(material.particle_density);
    set.depth = material.depth;
    set.seed = seed;
    let sample = generate(&shapes, &container, SampleTarget::Mass(mass), &set)
        .impossible("placing the loose corn sample")?;
    world
        .add_sample(&sample, grain)
        .run_failed("adding the sample")?;
    let t0 = world.time();
    let settled = world
        .run_until_settled(5e-3, 0.3, max_time)
        .run_failed("settling")?;
    let p = &world.particles;
    let top = (0..p.len())
        .map(|i| p.position[i].y + p.radius[i])
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(FillOutcome {
        clumps: sample.clumps.len(),
        mass: sample.report.mass_kg,
        settled,
        time: world.time() - t0,
        top,
    })
}

/// Mean of `y` over the samples whose `x` lies in `[lo, hi]` (`None` when none does): the
/// window average of the friction-angle definition.
pub fn window_mean(x: &[f64], y: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let (s, n) = x
        .iter()
        .zip(y)
        .filter(|(a, _)| **a >= lo && **a <= hi)
        .fold((0.0, 0usize), |(s, n), (_, b)| (s + b, n + 1));
    (n > 0).then(|| s / n as f64)
}
