//! Every bad scene input of `docs/bad-input.md`, with the exact message it gives. The table in
//! the docs is this file's table: a change of wording fails here first.

mod common;
use common::material;
use dem::dem_contact::{DashpotSpec, LinearParams};
use dem::prelude::*;

fn err<T, E: std::fmt::Display>(r: Result<T, E>) -> String {
    match r {
        Ok(_) => "accepted".into(),
        Err(e) => e.to_string(),
    }
}

fn world() -> (World<D3, LinearSpringDashpot>, MaterialId) {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.5)).unwrap();
    let w = World::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
    (w, m)
}

fn add(x: DVec3, v: DVec3, r: f64) -> String {
    let (mut w, m) = world();
    err(w.add_ball(x, v, r, m))
}

fn config(f: impl FnOnce(&mut WorldConfig<D3>)) -> String {
    let mut cfg = WorldConfig::<D3>::default();
    f(&mut cfg);
    err(World::<D3, _>::new(
        LinearSpringDashpot::new(),
        MaterialTable::new(),
        cfg,
    ))
}

fn mat() -> Material {
    Material::new("m", 2500.0).unwrap()
}

#[test]
fn bad_scene_inputs_give_the_documented_messages() {
    let nan = f64::NAN;
    let cases: Vec<(&str, String, &str)> =
        vec![
        (
            "negative radius",
            add(DVec3::ZERO, DVec3::ZERO, -0.01),
            "invalid radius = -0.01: must be finite and > 0",
        ),
        (
            "zero radius",
            add(DVec3::ZERO, DVec3::ZERO, 0.0),
            "invalid radius = 0: must be finite and > 0",
        ),
        (
            "NaN radius",
            add(DVec3::ZERO, DVec3::ZERO, nan),
            "invalid radius = NaN: must be finite and > 0",
        ),
        (
            "NaN position",
            add(DVec3::new(nan, 0.0, 0.0), DVec3::ZERO, 0.01),
            "invalid position = [NaN, 0.0, 0.0]: every component must be finite",
        ),
        (
            "infinite velocity",
            add(DVec3::ZERO, DVec3::new(0.0, f64::INFINITY, 0.0), 0.01),
            "invalid velocity = [0.0, inf, 0.0]: every component must be finite",
        ),
        (
            "zero density",
            err(Material::new("m", 0.0)),
            "invalid density = 0: must be finite and > 0",
        ),
        (
            "negative density",
            err(Material::new("m", -2500.0)),
            "invalid density = -2500: must be finite and > 0",
        ),
        (
            "negative normal stiffness",
            err(mat().with_stiffness(-1e5, 1e5)),
            "invalid normal_stiffness = -100000: must be finite and > 0",
        ),
        (
            "zero shear stiffness",
            err(mat().with_stiffness(1e5, 0.0)),
            "invalid shear_stiffness = 0: must be finite and > 0",
        ),
        (
            "zero Young's modulus",
            err(mat().with_elastic(0.0, 0.3)),
            "invalid youngs_modulus = 0: must be finite and > 0",
        ),
        (
            "Poisson's ratio 0.5",
            err(mat().with_elastic(1e7, 0.5)),
            "invalid poisson_ratio = 0.5: must be in (-1, 0.5)",
        ),
        (
            "Poisson's ratio -1",
            err(mat().with_elastic(1e7, -1.0)),
            "invalid poisson_ratio = -1: must be in (-1, 0.5)",
        ),
        (
            "friction below 0",
            err(mat().with_friction(-0.1)),
            "invalid friction = -0.1: must be finite and >= 0",
        ),
        (
            "restitution 0",
            err(mat().with_restitution(0.0)),
            "invalid restitution = 0: must be in (0, 1]",
        ),
        (
            "restitution above 1",
            err(mat().with_restitution(1.01)),
            "invalid restitution = 1.01: must be in (0, 1]",
        ),
        (
            "NaN restitution",
            err(mat().with_restitution(nan)),
            "invalid restitution = NaN: must be in (0, 1]",
        ),
        (
            "negative rolling friction",
            err(mat().with_rolling_friction(-1.0)),
            "invalid rolling_friction = -1: must be finite and >= 0",
        ),
        (
            "pair restitution above 1",
            err(PairProperties::new(0.3, 2.0, 0.0)),
            "invalid restitution = 2: must be in (0, 1]",
        ),
        (
            "direct contact stiffness 0",
            err(LinearParams::direct(0.0, 1e5, 0.3, DashpotSpec::None)),
            "invalid kn = 0: must be finite and > 0",
        ),
        (
            "direct params with pair restitution",
            err(LinearParams::direct(
                1e5,
                1e5,
                0.3,
                DashpotSpec::PairRestitution,
            )),
            "invalid damping = DashpotSpec::PairRestitution: no material pair here, use \
             DashpotSpec::Restitution(e) with directly given parameters",
        ),
        (
            "unknown material",
            {
                let (mut w, _) = world();
                err(w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, MaterialId(3)))
            },
            "unknown material id 3 (the table holds 1 materials)",
        ),
        (
            "NaN gravity",
            config(|c| c.gravity = DVec3::new(0.0, 0.0, nan)),
            "invalid gravity = [0.0, 0.0, NaN]: every component must be finite",
        ),
        (
            "NaN gravity set later",
            {
                let (mut w, _) = world();
                err(w.set_gravity(DVec3::new(nan, 0.0, -9.81)))
            },
            "invalid gravity = [NaN, 0.0, -9.81]: every component must be finite",
        ),
        (
            "zero skin",
            config(|c| c.skin = Some(0.0)),
            "invalid skin = 0: must be finite and > 0",
        ),
        (
            "safety factor above 1",
            config(|c| c.safety_factor = 1.5),
            "invalid safety_factor = 1.5: must be in (0, 1]",
        ),
        (
            "zero 2D depth",
            config(|c| c.depth = 0.0),
            "invalid depth = 0: must be finite and > 0",
        ),
        (
            "local damping 1",
            err(LocalDamping::new(1.0)),
            "invalid local_damping_alpha = 1: must be in [0, 1)",
        ),
        (
            "negative time step",
            {
                let (mut w, _) = world();
                err(w.set_dt(-1.0))
            },
            "invalid dt = -1: must be finite and > 0",
        ),
        (
            "zero-length plane normal",
            err(WallShape::<D3>::plane(DVec3::ZERO, DVec3::ZERO)),
            "invalid plane normal: a zero-length vector has no direction",
        ),
        (
            "NaN plane point",
            err(WallShape::<D3>::plane(DVec3::splat(nan), DVec3::Z)),
            "invalid plane point = [NaN, NaN, NaN]: every component must be finite",
        ),
        (
            "degenerate segment",
            err(WallShape::<D2>::segment(DVec2::ONE, DVec2::ONE)),
            "degenerate segment: a = b = [1.0, 1.0]",
        ),
        (
            "NaN wall velocity",
            err(
                Wall::new(WallShape::<D3>::plane(DVec3::ZERO, DVec3::Z).unwrap(), MaterialId(0))
                    .with_velocity(DVec3::new(0.0, nan, 0.0)),
            ),
            "invalid wall velocity = [0.0, NaN, 0.0]: every component must be finite",
        ),
        (
            "wall of an unknown material",
            {
                let (mut w, _) = world();
                err(w.add_wall(Wall::new(
                    WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(),
                    MaterialId(9),
                )))
            },
            "unknown material id 9 (the table holds 1 materials)",
        ),
        (
            "time step above the stable limit",
            {
                let (mut w, m) = world();
                w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
                w.add_ball(DVec3::X, DVec3::ZERO, 0.01, m).unwrap();
                w.set_dt(1e-3).unwrap();
                err(w.step())
            },
            "time step dt = 1e-3 s is above the stable limit 6.472086375185664e-4 s (contact of \
             materials 0 and 0, m* = 5.235987755982988e-3 kg)",
        ),
        (
            "particles placed overlapping by more than half a radius",
            {
                let (mut w, m) = world();
                w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
                w.add_ball(DVec3::new(0.009, 0.0, 0.0), DVec3::ZERO, 0.01, m)
                    .unwrap();
                err(w.step())
            },
            "overlap 1.1000000000000001e-2 m at step 0 between particle ParticleId(0) and particle 1 exceeds 0.5 \
             x the radius 1e-2 m",
        ),
        (
            "a particle placed behind a plane wall",
            {
                let (mut w, m) = world();
                w.add_wall(Wall::new(WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(), m))
                    .unwrap();
                w.add_ball(DVec3::new(0.0, 0.0, -0.02), DVec3::ZERO, 0.01, m)
                    .unwrap();
                err(w.step())
            },
            "overlap 3e-2 m at step 0 between particle ParticleId(0) and wall 0 exceeds 0.5 x \
             the radius 1e-2 m",
        ),
        (
            "a velocity set to NaN between steps",
            {
                let (mut w, m) = world();
                w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
                w.run(3).unwrap();
                w.particles.velocity[0] = DVec3::new(nan, 0.0, 0.0);
                err(w.step())
            },
            "non-finite position at step 3 on particle ParticleId(0)",
        ),
    ];
    let wrong: Vec<String> = cases
        .iter()
        .filter(|(_, got, want)| got != want)
        .map(|(what, got, want)| format!("{what}:\n   got  {got}\n   want {want}"))
        .collect();
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

/// Generated particles: a container too small for the requested count is refused by the generator
/// (`ContainerTooSmall`, naming placed and requested counts and both volumes); a generated sample added
/// where grains already lie (the same sample twice) overlaps and is refused at step 0 (`ExcessiveOverlap`,
/// naming the overlap, the particles and the limit), not relaxed by an explosion.
#[test]
fn generated_particles_too_many_or_overlapping_are_refused() {
    use dem::dem_clump::builtin;
    use dem::dem_clump::generate::{
        generate, Container, SampleSettings, SampleTarget, ShapeDistribution,
    };
    let shapes = ShapeDistribution::single(builtin::corn(), builtin::corn_size());
    let mut set = SampleSettings::new(1200.0);
    set.seed = 3;
    let tiny = Container::<D2>::Box {
        min: DVec2::ZERO,
        max: DVec2::splat(0.03),
    };
    let e = err(generate(&shapes, &tiny, SampleTarget::Count(50), &set));
    eprintln!("container too small: {e}");
    assert!(
        e.starts_with("container too small: placed ") && e.contains(" of 50 clumps after "),
        "{e}"
    );
    assert!(
        e.ends_with("enlarge the container or lower the count or mass"),
        "{e}"
    );

    let region = Container::<D2>::Box {
        min: DVec2::ZERO,
        max: DVec2::new(0.1, 0.1),
    };
    let sample = generate(&shapes, &region, SampleTarget::Count(5), &set).unwrap();
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.5)).unwrap();
    let mut w =
        World::<D2, _>::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
    w.add_sample(&sample, m).unwrap();
    assert_eq!(
        err(w.step()),
        "accepted",
        "one sample alone does not overlap"
    );
    w.add_sample(&sample, m).unwrap();
    let e = err(w.step());
    eprintln!("overlapping sample: {e}");
    assert!(
        e.starts_with("overlap ")
            && e.contains(" between particle ")
            && e.contains("exceeds 0.5 x the radius"),
        "{e}"
    );
    assert!(w.particles.position.iter().all(|p| p.is_finite()));
}
