//! The world of the `direct_shear` and `oedometer` programs, corn in 2D and gravel in 3D
//! ([`lab_world`]): the contact law and the pair parameters of [`BulkMaterial`], and a
//! self-contained fill ([`fill_local`]; [`fill_corn_local`] for the 2D box).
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
use crate::lab::{place_loose, LabDim};
use crate::materials::BulkMaterial;
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{Container, SampleSettings, SampleTarget};
use dem::dem_contact::{DashpotSpec, LinearParams, LinearSpringDashpot};
use dem::prelude::*;
use dem_core::{DVec2, DVec3};

/// The world of the lab scenes: linear spring (no dashpot), gravity, local damping.
pub type LabWorld<D> = World<D, LinearSpringDashpot>;

/// The corn world: 2D.
pub type CornWorld = LabWorld<D2>;

/// The materials of a [`CornWorld`] (the name before the 3D scenes).
pub type CornMaterials = LabMaterials;

/// Materials of a [`LabWorld`].
#[derive(Copy, Clone, Debug)]
pub struct LabMaterials {
    /// The grains.
    pub grain: MaterialId,
    /// Steel walls (friction `steel_friction`).
    pub steel: MaterialId,
    /// Glass walls (friction `glass_friction`).
    pub glass: MaterialId,
    /// Frictionless walls (a smooth loading platen).
    pub smooth: MaterialId,
}

/// A 2D corn world: [`lab_world`] in [`D2`].
pub fn corn_world(
    material: &BulkMaterial,
    safety: f64,
    max_overlap: f64,
) -> Result<(CornWorld, CornMaterials)> {
    lab_world::<D2>(material, safety, max_overlap)
}

/// A world of `material` in `D` (corn: 2D of depth `material.depth`; gravel: 3D) with gravity
/// -9.81 m/s^2 along "up" (y in 2D, z in 3D), local damping `material.local_damping`, time step
/// `safety` x the stable limit, and the four materials of [`LabMaterials`] with their contact
/// parameters (see the module docs). A contact overlapping more than `max_overlap` x the smaller
/// radius stops the run. A material of the other dimension is refused (`--material`).
pub fn lab_world<D: LabDim>(
    material: &BulkMaterial,
    safety: f64,
    max_overlap: f64,
) -> Result<(LabWorld<D>, LabMaterials)> {
    if material.dim != D::N {
        return Err(ExperimentError::bad_flag(
            "--material",
            material.name,
            format!("this scene is {}D; corn runs in 2D, gravel in 3D", D::N),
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
    let cfg = WorldConfig::<D> {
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
    w.set_pair_params(
        grain,
        grain,
        grain_pair_params(material, material.friction)?,
    );
    w.set_wall_params(grain, steel, p(1.0, material.steel_friction)?);
    w.set_wall_params(grain, glass, p(1.0, material.glass_friction)?);
    w.set_wall_params(grain, smooth, p(1.0, 0.0)?);
    Ok((
        w,
        LabMaterials {
            grain,
            steel,
            glass,
            smooth,
        },
    ))
}

/// The grain-grain contact parameters of `material` with the particle friction `mu`: half the
/// particle stiffnesses (two in series, module docs), no dashpot.
pub fn grain_pair_params(material: &BulkMaterial, mu: f64) -> Result<LinearParams> {
    LinearParams::direct(
        0.5 * material.normal_stiffness,
        0.5 * material.shear_stiffness,
        mu,
        DashpotSpec::None,
    )
    .run_failed("contact parameters")
}

/// Sets the particle friction of the grain-grain contacts of a [`lab_world`] of `material` to `mu`
/// (the stiffnesses stay the material's), from the next step on: the contacts' tangential springs
/// are kept, and one longer than `mu` x its normal force slips to that limit in the next step.
pub fn set_grain_friction<D: Dim>(
    world: &mut LabWorld<D>,
    mats: &LabMaterials,
    material: &BulkMaterial,
    mu: f64,
) -> Result<()> {
    world.set_pair_params(mats.grain, mats.grain, grain_pair_params(material, mu)?);
    Ok(())
}

/// Height of the loose sample of the shear box and the oedometer before it settles, as a multiple
/// of the settled fill height: 3 (2.4 left the random placement in the smallest boxes, 60 mm wide,
/// one grain short for some seeds).
pub const LOOSE_HEIGHT_FACTOR: f64 = 3.0;

/// The bulk density the shear box and the oedometer are filled at, kg/m^3: the material's measured
/// one (778 for corn); without one (gravel: Table 3 gives none), a solid fraction of 0.6 (a random
/// loose packing of spheres is 0.55-0.60) of the particle density (911 for gravel). Only the mass
/// of the fill follows from it: the specimen height is measured after settling.
pub fn fill_bulk_density(material: &BulkMaterial) -> f64 {
    material
        .target("bulk_density_kg_per_m3")
        .map_or(0.6 * material.particle_density, |t| t.value)
}

/// A dimension of the lab scenes, with the grain width of its material.
pub trait SceneDim: LabDim {
    /// The width of a grain, m, the `d` of the inertial number: corn 8 mm ([`builtin::CORN_WIDTH`]),
    /// gravel 19 mm (the middle sieve, [`builtin::GRAVEL_SIEVES`]).
    const GRAIN_WIDTH: f64;
    /// Height of the loose sample before it settles, as a multiple of the settled fill height:
    /// 2D [`LOOSE_HEIGHT_FACTOR`]; 3D 4: the random placement of the gravel grains jams at about
    /// 19 % solids (the largest grains, up to 82 mm long, find no free place in 100 000 draws:
    /// measured in the 250 mm cylinder at 3 x, 20 % solids), so the loose sample is kept at 15 %.
    const LOOSE_FACTOR: f64;
    /// The longest the fill of the shear box and the oedometer may take to settle
    /// ([`fill_local`]), simulated s: 2D 3; 3D 5. A 3D gravel pack creeps for seconds after the
    /// grains have landed (the 187.5 mm shear box against the material, seed 1: 2.37 s until
    /// every sphere was below 5 mm/s; 3 s left some fills unsettled, and the run failed). A
    /// cap, not a duration: a fill that settles sooner stops sooner.
    const FILL_MAX_TIME: f64;
}

impl SceneDim for D2 {
    const GRAIN_WIDTH: f64 = builtin::CORN_WIDTH;
    const LOOSE_FACTOR: f64 = LOOSE_HEIGHT_FACTOR;
    const FILL_MAX_TIME: f64 = 3.0;
}

impl SceneDim for D3 {
    const GRAIN_WIDTH: f64 = builtin::GRAVEL_SIEVES[2];
    const LOOSE_FACTOR: f64 = 4.0;
    const FILL_MAX_TIME: f64 = 5.0;
}

/// [`SceneDim::GRAIN_WIDTH`] of the material's dimension, m.
pub fn grain_width(material: &BulkMaterial) -> f64 {
    if material.dim == 3 {
        D3::GRAIN_WIDTH
    } else {
        D2::GRAIN_WIDTH
    }
}

/// What [`fill_local`] did.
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

/// The local fill of the 2D programs: [`fill_local`] in the box `[x0, x1] x [y0, y0 +
/// loose_height]`.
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
    let container = Container::<D2>::Box {
        min: DVec2::new(x.0, y0),
        max: DVec2::new(x.1, y0 + loose_height),
    };
    fill_local(world, grain, material, &container, mass, seed, max_time)
}

/// Why a settle did not end: how many grains (clumps by their centre of mass, free particles)
/// move faster than `speed` m/s, and the fastest one's id (its first member's for a clump),
/// speed (m/s) and position (m), as one line for a message (the fill warnings of `direct_shear`
/// and `oedometer`).
pub fn unsettled_grains<D: LabDim>(world: &LabWorld<D>, speed: f64) -> String {
    let mut fast = 0usize;
    let mut worst: Option<(f64, dem::dem_core::ParticleId, DVec3)> = None;
    let mut note = |v: f64, id, x: DVec3| {
        if v > speed {
            fast += 1;
        }
        if worst.is_none_or(|(w, _, _)| v > w) {
            worst = Some((v, id, x));
        }
    };
    let p = &world.particles;
    for i in 0..p.len() {
        if p.body[i] == dem::dem_core::NO_BODY {
            note(p.velocity[i].length(), p.id[i], D::to_3d(p.position[i]));
        }
    }
    for (b, body) in world.clumps().bodies().iter().enumerate() {
        let id = world.clumps().first_member_id(b);
        note(body.velocity.length(), id, D::to_3d(body.position));
    }
    match worst {
        None => "no grains".to_string(),
        Some((v, id, x)) => format!(
            "{fast} grains faster than {speed} m/s; the fastest, particle {}, at {v:.3e} m/s at ({:.4}, {:.4}, {:.4}) m",
            id.0, x.x, x.y, x.z
        ),
    }
}

/// Where `fill` did not settle (it ran to its `max_time` s cap), says so on stderr with
/// [`unsettled_grains`]: the programs go on from such a fill to the consolidation under the platen
/// (reported as `fill_settled` 0), since at paper size a few rattlers keep a large fill from the
/// every-grain criterion (gravel, 375 mm shear box: 2 of 1981 grains above 5 mm/s at 5 s, the
/// fastest at 44 mm/s). `program` names the program in the message.
pub fn warn_unsettled_fill<D: LabDim>(
    program: &str,
    world: &LabWorld<D>,
    fill: &FillOutcome,
    max_time: f64,
) {
    if !fill.settled {
        eprintln!(
            "{program}: the fill did not settle (every grain below 5 mm/s) within {max_time} s ({}); the test goes on from it",
            unsettled_grains(world, 5e-3)
        );
    }
}

/// The local fill of these programs (to be replaced by the shared laboratory primitive):
/// grains of the material's dimension ([`LabDim::shapes`]: corn clumps in 2D, the four gravel
/// shapes in 3D) of `mass` kg, seeded by `seed`, placed loose in `container`, added to `world`
/// and settled under gravity (until every grain is slower than 5 mm/s, at least 0.3 s, at most
/// `max_time` s). The container walls must already be in the world.
pub fn fill_local<D: LabDim>(
    world: &mut LabWorld<D>,
    grain: MaterialId,
    material: &BulkMaterial,
    container: &Container<D>,
    mass: f64,
    seed: u64,
    max_time: f64,
) -> Result<FillOutcome> {
    let shapes = D::shapes()?;
    let mut set = SampleSettings::new(material.particle_density);
    set.depth = material.depth;
    set.seed = seed;
    // the largest gravel grains (up to 82 mm long) find no free place in 1000 draws once the loose
    // sample is at about 15 % solids
    set.max_attempts = crate::lab::LOOSE_MAX_ATTEMPTS;
    let sample = place_loose(&shapes, container, SampleTarget::Mass(mass), &set)?;
    world
        .add_sample(&sample, grain)
        .run_failed("adding the sample")?;
    let t0 = world.time();
    let settled = world
        .run_until_settled(5e-3, 0.3, max_time)
        .run_failed("settling")?;
    Ok(FillOutcome {
        clumps: sample.clumps.len(),
        mass: sample.report.mass_kg,
        settled,
        time: world.time() - t0,
        top: top_of_grains(world),
    })
}

/// Height of the highest grain surface, m (the "up" coordinate plus the radius; -inf for none).
pub fn top_of_grains<D: Dim>(world: &LabWorld<D>) -> f64 {
    let p = &world.particles;
    let up = D::N - 1;
    (0..p.len())
        .map(|i| p.position[i].get(up) + p.radius[i])
        .fold(f64::NEG_INFINITY, f64::max)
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

#[cfg(test)]
mod tests {
    use super::*;
    use dem::dem_clump::generate::generate;

    /// Where the random placement of a loose sample jams, [`place_loose`] places it in a taller
    /// region instead (every grain's centre inside that one), and where it fits it is the same sample:
    /// the corn in a 60 x 40 mm 2D box, the mass raised until the box alone refuses it.
    #[test]
    fn a_jammed_loose_placement_is_retried_taller() {
        let shapes = D2::shapes().unwrap();
        let mut set = SampleSettings::new(855.0);
        set.seed = 7;
        set.max_attempts = 2000;
        let (min, max) = (DVec2::ZERO, DVec2::new(0.06, 0.04));
        let c = Container::Box { min, max };
        let solid = 0.06 * 0.04 * 855.0;
        let jam = (1..40)
            .map(|k| 0.02 * k as f64 * solid)
            .find(|&m| generate(&shapes, &c, SampleTarget::Mass(m), &set).is_err())
            .expect("the box jams below 80 % of its volume");
        let below = jam - 0.02 * solid;
        let a = place_loose(&shapes, &c, SampleTarget::Mass(below), &set).unwrap();
        let b = generate(&shapes, &c, SampleTarget::Mass(below), &set).unwrap();
        assert_eq!(a.clumps.len(), b.clumps.len());
        let s = place_loose(&shapes, &c, SampleTarget::Mass(jam), &set)
            .expect("placed in a taller box");
        let top = 0.04 * crate::lab::LOOSE_RETRY[crate::lab::LOOSE_RETRY.len() - 1];
        assert!(s.clumps.iter().all(|k| (0.0..=top).contains(&k.position.y)));
        assert!(
            s.clumps.iter().any(|k| k.position.y > 0.04),
            "none above the first box"
        );
    }
}
