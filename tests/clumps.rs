//! Clumps in a world: a one-member clump against a free ball, a two-sphere clump settling on a
//! floor, a clump on a slope below and above its friction angle, clumps and balls mixed with
//! the energy ledger, and spatial reordering.

mod common;
use common::material;
use dem::dem_clump::ClumpDim;
use dem::prelude::*;

fn world<D: Dim>(
    mat: Material,
    cfg: WorldConfig<D>,
) -> (World<D, LinearSpringDashpot>, MaterialId) {
    let mut mats = MaterialTable::new();
    let m = mats.add(mat).unwrap();
    let w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    (w, m)
}

fn floor<D: Dim>(w: &mut World<D, LinearSpringDashpot>, m: MaterialId) {
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, D::up()).unwrap(), m).rigid())
        .unwrap();
}

/// A one-member clump follows the same trajectory as a free ball with the same start: drop,
/// frictional bounce with spin, 4000 steps. The two differ only by the rounding of the mass
/// and inertia formulas and of the rotation schemes (exact exponential map against exact
/// principal-axis rotation of an isotropic body): 1e-12 relative (m, m/s, rad/s); measured
/// 2e-16 in position and velocity, 2e-14 rad/s in spin.
fn one_member_clump_is_a_ball<D: ClumpDim>() {
    let run = |clump: bool| {
        let (mut w, m) = world::<D>(material(1e5, 0.4, 0.6), WorldConfig::default());
        floor(&mut w, m);
        let x0 = D::up() * 0.0125;
        let v0 = D::vector(0.3, -0.2, -0.1);
        let spin = D::AngVector::from_components(&vec![3.0; D::AngVector::COMPONENTS]).unwrap();
        if clump {
            let t = ClumpTemplate::<D>::single("ball", 0.01).unwrap();
            w.add_clump(&t, x0, D::Rotation::IDENTITY, v0, spin, m)
                .unwrap();
        } else {
            let i = w.add_ball(x0, v0, 0.01, m).unwrap();
            w.particles.omega[i] = spin;
        }
        w.set_dt(2e-5).unwrap();
        w.run(4000).unwrap();
        (
            w.particles.position[0],
            w.particles.velocity[0],
            w.particles.omega[0],
        )
    };
    let (xa, va, wa) = run(false);
    let (xb, vb, wb) = run(true);
    assert!(
        (xa - xb).length() < 1e-12 * xa.length(),
        "{}D x {xa:?} vs {xb:?}",
        D::N
    );
    assert!(
        (va - vb).length() < 1e-12 * va.length().max(1.0),
        "{}D v {va:?} vs {vb:?}",
        D::N
    );
    assert!(
        (wa - wb).length() < 1e-12 * wa.length().max(1.0),
        "{}D w {wa:?} vs {wb:?}",
        D::N
    );
    // and the floor's friction did act on the spin (the comparison is not of two free flights)
    let spin = D::AngVector::from_components(&vec![3.0; D::AngVector::COMPONENTS]).unwrap();
    assert!((wa - spin).length() > 0.1, "{}D spin {wa:?}", D::N);
}

#[test]
fn one_member_clump_moves_like_a_free_ball_3d() {
    one_member_clump_is_a_ball::<D3>();
}

#[test]
fn one_member_clump_moves_like_a_free_disc_2d() {
    one_member_clump_is_a_ball::<D2>();
}

/// Two spheres (r = 5 mm, centres 6 mm apart) dropped flat from 2 mm above a floor with
/// restitution 0.3 and friction 0.5 come to rest: after 0.4 s the speed is below 1e-4 m/s, the
/// centre of mass does not creep (it moves less than 1e-7 m over the last 0.1 s), the axis
/// stays horizontal (1e-6) and the height is r minus the static overlap M g / (2 k_wall) per
/// contact, two contacts in parallel (1e-7 m).
fn two_sphere_clump_comes_to_rest<D: ClumpDim>() {
    let k = 1e5;
    let (mut w, m) = world::<D>(material(k, 0.5, 0.3), WorldConfig::default());
    floor(&mut w, m);
    let r = 0.005;
    let t = ClumpTemplate::<D>::new(
        "pair",
        vec![D::vector(-0.003, 0.0, 0.0), D::vector(0.003, 0.0, 0.0)],
        vec![r, r],
    )
    .unwrap();
    let b = w
        .add_clump(
            &t,
            D::up() * (r + 0.002),
            D::Rotation::IDENTITY,
            D::Vector::ZERO,
            D::AngVector::ZERO,
            m,
        )
        .unwrap();
    let dt = w.dt().unwrap();
    w.run((0.3 / dt) as u64).unwrap();
    let x1 = w.clumps().bodies()[b].position;
    w.run((0.1 / dt) as u64).unwrap();
    let body = &w.clumps().bodies()[b];
    assert!(
        body.velocity.length() < 1e-4,
        "{}D speed {:e}",
        D::N,
        body.velocity.length()
    );
    assert!(
        (body.position - x1).length() < 1e-7,
        "{}D creep {:e}",
        D::N,
        (body.position - x1).length()
    );
    let axis = D::to_3d(w.particles.position[1] - w.particles.position[0]);
    assert!(axis.z.abs().max(if D::N == 2 { axis.y.abs() } else { 0.0 }) < 1e-6 * axis.length());
    // the wall spring is the particle's k (rigid wall), each member carries half the weight
    let sink = body.mass * 9.81 / (2.0 * k);
    let height = body.position.dot(D::up());
    assert!(
        (height - (r - sink)).abs() < 1e-7,
        "{}D height {height} vs {}",
        D::N,
        r - sink
    );
}

#[test]
fn two_sphere_clump_dropped_flat_comes_to_rest_3d() {
    two_sphere_clump_comes_to_rest::<D3>();
}

#[test]
fn two_disc_clump_dropped_flat_comes_to_rest_2d() {
    two_sphere_clump_comes_to_rest::<D2>();
}

/// A two-sphere clump lying on a plane with its axis along the fall line (it cannot roll),
/// gravity tilted by `theta` from the plane's normal, friction mu = 0.5 (friction angle
/// 26.57 deg): at 20 deg it stays put (moves < 1e-6 m in 0.2 s after settling); at 35 deg it
/// slides with the block-on-incline acceleration g (sin theta - mu cos theta) (2 %).
fn slope<D: ClumpDim>(theta_deg: f64) -> (f64, f64) {
    let mu = 0.5;
    let th = theta_deg.to_radians();
    let g = 9.81;
    let grav = D::vector(g * th.sin(), 0.0, 0.0) - D::up() * (g * th.cos());
    let cfg = WorldConfig::<D> {
        gravity: grav,
        ..WorldConfig::default()
    };
    let (mut w, m) = world::<D>(material(1e5, mu, 0.3), cfg);
    floor(&mut w, m);
    let r = 0.005;
    let t = ClumpTemplate::<D>::new(
        "pair",
        vec![D::vector(-0.003, 0.0, 0.0), D::vector(0.003, 0.0, 0.0)],
        vec![r, r],
    )
    .unwrap();
    let mass = t
        .mass_properties(2500.0, 1.0, MassMethod::Union)
        .unwrap()
        .mass;
    let sink = mass * g * th.cos() / (2.0 * 1e5);
    w.add_clump(
        &t,
        D::up() * (r - sink),
        D::Rotation::IDENTITY,
        D::Vector::ZERO,
        D::AngVector::ZERO,
        m,
    )
    .unwrap();
    let dt = w.dt().unwrap();
    let x = D::vector(1.0, 0.0, 0.0);
    w.run((0.05 / dt) as u64).unwrap();
    let (x0, v0, t0) = (
        w.clumps().bodies()[0].position.dot(x),
        w.clumps().bodies()[0].velocity.dot(x),
        w.time(),
    );
    w.run((0.2 / dt) as u64).unwrap();
    let (x1, v1, t1) = (
        w.clumps().bodies()[0].position.dot(x),
        w.clumps().bodies()[0].velocity.dot(x),
        w.time(),
    );
    let _ = (x0, x1);
    ((x1 - x0), (v1 - v0) / (t1 - t0))
}

fn slope_check<D: ClumpDim>() {
    let (moved, _) = slope::<D>(20.0);
    assert!(
        moved.abs() < 1e-6,
        "{}D moved {moved:e} m below the friction angle",
        D::N
    );
    let (_, a) = slope::<D>(35.0);
    let th = 35f64.to_radians();
    let expected = 9.81 * (th.sin() - 0.5 * th.cos());
    assert!(
        (a - expected).abs() < 0.02 * expected,
        "{}D slide acceleration {a} vs {expected}",
        D::N
    );
}

#[test]
fn clump_on_a_slope_holds_below_and_slides_above_its_friction_angle_3d() {
    slope_check::<D3>();
}

#[test]
fn clump_on_a_slope_holds_below_and_slides_above_its_friction_angle_2d() {
    slope_check::<D2>();
}

/// Clumps and balls bouncing together in a box without dissipation (restitution 1, no
/// friction): the ledger, which counts each clump once as a body, closes to 1e-3 (the O(dt^2)
/// bound at the default step; the particle-only test in energy.rs uses the same bound), and
/// with friction and local damping on it still closes to 1e-2 (slip and damping booked).
#[test]
fn energy_ledger_closes_with_clumps_and_balls() {
    for (mu, e, alpha, tol) in [(0.0, 1.0, None, 1e-3), (0.4, 0.5, Some(0.3), 1e-2)] {
        let cfg = WorldConfig::<D3> {
            track_energy: true,
            local_damping: alpha.map(|a| LocalDamping::new(a).unwrap()),
            spatial_sort: true,
            ..WorldConfig::default()
        };
        let (mut w, m) = world::<D3>(material(1e5, mu, e), cfg);
        floor(&mut w, m);
        let t = dem::dem_clump::builtin::gravel_pyramid();
        let q = DQuat::from_rotation_x(0.4);
        w.add_clump(
            &t,
            DVec3::new(0.0, 0.0, 0.03),
            q,
            DVec3::new(0.1, 0.0, 0.0),
            DVec3::new(0.0, 5.0, 1.0),
            m,
        )
        .unwrap();
        w.add_clump(
            &dem::dem_clump::builtin::gravel_elongated(),
            DVec3::new(0.005, 0.003, 0.06),
            DQuat::IDENTITY,
            DVec3::ZERO,
            DVec3::X,
            m,
        )
        .unwrap();
        w.add_ball(DVec3::new(-0.002, 0.0, 0.09), DVec3::ZERO, 0.006, m)
            .unwrap();
        let dt = w.dt().unwrap();
        w.run((0.15 / dt) as u64).unwrap();
        let l = w.ledger();
        assert!(
            l.closure_error < tol,
            "mu {mu}: closure {:e}",
            l.closure_error
        );
        if alpha.is_some() {
            assert!(l.dissipated_local_damping > 0.0);
        }
        // the members follow their bodies through the spatial reordering
        for b in 0..w.clumps().len() {
            let body = &w.clumps().bodies()[b];
            for (s, &i) in w.clumps().members(b).iter().enumerate() {
                let expect = body.position + body.orientation * w.clumps().member_offsets(b)[s];
                assert!((w.particles.position[i as usize] - expect).length() < 1e-15);
                assert_eq!(w.particles.body[i as usize], b as u32);
            }
        }
    }
}

/// The fill routine: 20 corn clumps (2D, depth 10 mm) generated loose in a box 60 x 200 mm, added to a world
/// with a floor and two side walls, rained under gravity and settled with local damping 0.7: every clump comes
/// to rest (speed < 5 mm/s) within 1.5 s, inside the container and below 100 mm (settled), and no member pair overlaps by more than 5 % of
/// its radius (a healthy packing at k = 1e5 N/m).
#[test]
fn corn_sample_rains_into_a_box_and_settles() {
    use dem::dem_clump::builtin;
    use dem::dem_clump::generate::{
        generate, Container, SampleSettings, SampleTarget, ShapeDistribution,
    };
    let shapes = ShapeDistribution::single(builtin::corn(), builtin::corn_size());
    let container = Container::<D2>::Box {
        min: DVec2::new(0.0, 0.0),
        max: DVec2::new(0.06, 0.2),
    };
    let mut set = SampleSettings::new(855.0);
    set.depth = 0.01;
    let sample = generate(&shapes, &container, SampleTarget::Count(20), &set).unwrap();
    let cfg = WorldConfig::<D2> {
        depth: 0.01,
        local_damping: Some(LocalDamping::new(0.7).unwrap()),
        ..WorldConfig::default()
    };
    let mat = Material::new("corn", 855.0)
        .unwrap()
        .with_stiffness(1e5, 1e5)
        .unwrap()
        .with_friction(0.12)
        .unwrap()
        .with_restitution(0.5)
        .unwrap();
    let (mut w, m) = world::<D2>(mat, cfg);
    for (p, n) in [
        (DVec2::ZERO, DVec2::Y),
        (DVec2::ZERO, DVec2::X),
        (DVec2::new(0.06, 0.0), -DVec2::X),
    ] {
        w.add_wall(Wall::new(WallShape::plane(p, n).unwrap(), m).rigid())
            .unwrap();
    }
    w.add_sample(&sample, m).unwrap();
    assert_eq!(w.clumps().len(), 20);
    assert!(
        w.run_until_settled(5e-3, 0.3, 1.5).unwrap(),
        "not settled after 1.5 s"
    );
    for b in w.clumps().bodies() {
        assert!(
            b.position.x > 0.0 && b.position.x < 0.06 && b.position.y > 0.0 && b.position.y < 0.1
        );
    }
    let p = &w.particles;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if p.body[i] != p.body[j] {
                let overlap = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).length();
                assert!(
                    overlap < 0.05 * p.radius[i].min(p.radius[j]),
                    "overlap {overlap:e}"
                );
            }
        }
    }
}

/// A bucket's payload counts a clump once, by its centre of mass, in the box of a rotated body's frame:
/// a two-disc corn clump whose centre of mass is inside counts its mass once (its two members each carry
/// the clump's whole mass); one whose centre of mass is outside counts nothing even with a disc poking
/// in; a free disc counts by its centre. Exact sums (1e-15 relative).
#[test]
fn payload_in_a_body_box_counts_each_clump_once_by_its_centre_of_mass() {
    use dem::dem_integrator::RigidBody;
    use dem::Body;
    let (mut w, m) = world::<D2>(material(1e5, 0.3, 0.5), WorldConfig::zero_gravity());
    let (centre, angle) = (DVec2::new(0.5, 0.4), 0.3);
    let body = Body::new(RigidBody::new(2.0, 0.01, centre, angle).unwrap());
    let b = w.add_body(body, &[]).unwrap();
    let to_world = |x: DVec2| centre + DVec2::from_angle(angle).rotate(x);
    let corn = dem::dem_clump::builtin::corn();
    // the box [-0.05, 0.05] x [-0.03, 0.03] of the body frame
    let (lo, hi) = (DVec2::new(-0.05, -0.03), DVec2::new(0.05, 0.03));
    w.add_clump(
        &corn,
        to_world(DVec2::new(0.0, 0.0)),
        angle,
        DVec2::ZERO,
        0.0,
        m,
    )
    .unwrap();
    // centre of mass 2 mm outside the right side, its 4 mm disc pointing back in
    w.add_clump(
        &corn,
        to_world(DVec2::new(0.052, 0.0)),
        angle + std::f64::consts::PI,
        DVec2::ZERO,
        0.0,
        m,
    )
    .unwrap();
    w.add_ball(to_world(DVec2::new(-0.03, 0.02)), DVec2::ZERO, 0.003, m)
        .unwrap();
    let clumps = w.clumps().bodies();
    let ball = w.particles.mass[w.particles.len() - 1];
    let expected = clumps[0].mass + ball;
    let got = w.mass_in_body_box(b, lo, hi);
    assert!((got / expected - 1.0).abs() < 1e-15, "{got} vs {expected}");
    // the second clump has a member inside the box
    let frame_x = |x: DVec2| DVec2::from_angle(-angle).rotate(x - centre);
    let poking = (0..w.particles.len())
        .filter(|&i| w.particles.body[i] == 1)
        .any(|i| frame_x(w.particles.position[i]).x < hi.x);
    assert!(poking, "the second clump should reach into the box");
}

/// `World::remove_where`: three discs and three corn clumps in free fall (2D, 0.2 m apart, touching
/// nothing, energy tracked, spatial sort on), of which one disc and two clumps are removed after 200
/// steps by their centre (free) or centre of mass (clump). What is checked, exactly unless stated:
/// the removal's counts (5 particles: 1 disc + 2 x 2 members; 2 clumps) and mass (the disc's + the two
/// bodies', 1e-15 relative); the remaining particles keep their global ids and, 200 steps later, the
/// same position bits as in a run without removal; the remaining clump is re-indexed (body 0, members
/// on its pose to 1e-15 m, its first member's id unchanged); the ledger books the removed energy and
/// still closes to 1e-9 (free fall is exact in velocity Verlet up to round-off); a new disc gets an id
/// above every id ever used.
#[test]
fn removal_keeps_ids_mass_and_the_ledger() {
    let build = || {
        let cfg = WorldConfig::<D2> {
            track_energy: true,
            spatial_sort: true,
            depth: 0.05,
            ..WorldConfig::default()
        };
        let (mut w, m) = world::<D2>(material(1e5, 0.3, 1.0), cfg);
        let corn = dem::dem_clump::builtin::corn();
        for k in 0..3 {
            let x = 0.2 * k as f64;
            w.add_ball(DVec2::new(x, k as f64), DVec2::new(0.1, 0.0), 0.004, m)
                .unwrap();
            w.add_clump(
                &corn,
                DVec2::new(x + 0.1, k as f64 - 0.5),
                0.3 * k as f64,
                DVec2::ZERO,
                2.0,
                m,
            )
            .unwrap();
        }
        w.set_dt(1e-4).unwrap();
        w
    };
    let positions = |w: &World<D2, LinearSpringDashpot>| {
        let mut v: Vec<_> = (0..w.particles.len())
            .map(|i| (w.particles.id[i], w.particles.position[i]))
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    let mut full = build();
    full.run(400).unwrap();
    let mut w = build();
    w.run(200).unwrap();
    let clump_mass: Vec<f64> = w.clumps().bodies().iter().map(|b| b.mass).collect();
    let disc0 = (0..w.particles.len())
        .find(|&i| w.particles.body[i] == dem_core::NO_BODY && w.particles.position[i].y < 0.5)
        .unwrap();
    let disc_mass = w.particles.mass[disc0];
    let kept_clump_first_id = w.clumps().first_member_id(2);
    // the clumps' centres start at y = -0.5, 0.5, 1.5 and the discs' at 0, 1, 2; after 0.02 s they
    // have fallen 2 mm
    let r = w.remove_where(|x| x.y < 0.7);
    assert_eq!((r.particles, r.clumps), (5, 2), "{r:?}");
    let expect = disc_mass + clump_mass[0] + clump_mass[1];
    assert!(
        (r.mass - expect).abs() < 1e-15 * expect,
        "{r:?} vs {expect}"
    );
    assert_eq!(w.particles.len(), 4);
    assert_eq!(w.clumps().len(), 1);
    assert_eq!(w.clumps().first_member_id(0), kept_clump_first_id);
    assert_eq!(w.ledger().removed, r.energy);
    w.run(200).unwrap();
    let kept = positions(&w);
    let all = positions(&full);
    for (id, x) in &kept {
        let (_, y) = all.iter().find(|e| e.0 == *id).expect("a known id");
        assert_eq!(x, y, "particle {id:?}");
    }
    let ids: Vec<u64> = kept.iter().map(|e| e.0 .0).collect();
    assert_eq!(
        ids,
        vec![3, 6, 7, 8],
        "the middle and upper discs, the upper clump"
    );
    let body = &w.clumps().bodies()[0];
    for (s, &i) in w.clumps().members(0).iter().enumerate() {
        let expect = body.position + D2::rotate(body.orientation, w.clumps().member_offsets(0)[s]);
        assert!((w.particles.position[i as usize] - expect).length() < 1e-15);
        assert_eq!(w.particles.body[i as usize], 0);
    }
    assert!(
        w.ledger().closure_error < 1e-9,
        "closure {:e}",
        w.ledger().closure_error
    );
    let m = MaterialId(0);
    let i = w
        .add_ball(DVec2::new(5.0, 5.0), DVec2::ZERO, 0.004, m)
        .unwrap();
    assert_eq!(w.particles.id[i].0, 9);
}

/// `World::scale_density(1.25)` on a spinning corn clump and a disc: every mass and moment of
/// inertia is 1.25 x (1e-15 relative), the clump's velocity and spin are unchanged (1e-15), and a
/// factor of 0 is refused naming the field.
#[test]
fn density_scaling_scales_masses_and_keeps_motion() {
    let (mut w, m) = world::<D2>(material(1e5, 0.3, 1.0), WorldConfig::default());
    let corn = dem::dem_clump::builtin::corn();
    w.add_clump(&corn, DVec2::ZERO, 0.2, DVec2::new(0.3, 0.1), 4.0, m)
        .unwrap();
    w.add_ball(DVec2::new(1.0, 0.0), DVec2::ZERO, 0.004, m)
        .unwrap();
    let (m0, i0) = (w.particles.mass.clone(), w.particles.inertia.clone());
    let b0 = w.clumps().bodies()[0].clone();
    w.scale_density(1.25).unwrap();
    let b1 = &w.clumps().bodies()[0];
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs().max(1e-300);
    assert!(close(b1.mass, 1.25 * b0.mass));
    assert!(close(b1.principal_inertia, 1.25 * b0.principal_inertia));
    assert!(close(b1.omega(), b0.omega()) && b1.velocity == b0.velocity);
    for i in 0..w.particles.len() {
        assert!(close(w.particles.mass[i], 1.25 * m0[i]));
        assert!(close(w.particles.inertia[i], 1.25 * i0[i]));
        assert!(close(w.particles.inv_mass[i], 1.0 / (1.25 * m0[i])));
    }
    let e = w.scale_density(0.0).unwrap_err();
    assert!(e.to_string().contains("density factor"), "{e}");
}
