//! Rigid bodies, ropes, constraints and servo walls against closed forms.

mod common;
use common::material;
use dem::prelude::*;
use dem::{AxisConstraint, Body, Rope, Servo, ServoTarget, WallRef};
use dem_integrator::RigidBody;
use glam::{DQuat, DVec3};

/// The ledger closes within `bound` at the coarse step and at least 0.35 times better at a
/// quarter of it (first order in dt: 0.25, with room for the scene's own noise).
fn assert_first_order_closure(coarse: &EnergyLedger, fine: &EnergyLedger, bound: f64) {
    assert!(
        coarse.closure_error < bound,
        "closure {:e}",
        coarse.closure_error
    );
    assert!(
        fine.closure_error < 0.35 * coarse.closure_error,
        "closure {:e} -> {:e}",
        coarse.closure_error,
        fine.closure_error
    );
}

fn empty<D: Dim>() -> World<D, LinearSpringDashpot> {
    let mut mats = MaterialTable::new();
    mats.add(material(1e5, 0.0, 1.0)).unwrap();
    let mut w = World::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
    w.set_dt(1e-3).unwrap();
    w
}

/// Free fall of a body: velocity Verlet integrates a constant force exactly, so
/// z = z0 - g t^2 / 2 to round-off (1e-12 m) after 1 s.
fn free_fall<D: Dim>(inertia: D::AngVector, q: D::Rotation) {
    let mut w = empty::<D>();
    let b = RigidBody::new(2.0, inertia, D::up(), q).unwrap();
    w.add_body(Body::new(b), &[]).unwrap();
    w.run(1000).unwrap();
    let z = w.bodies()[0].state.position.dot(D::up());
    assert!((z - (1.0 - 0.5 * 9.81)).abs() < 1e-12, "{}D: z = {z}", D::N);
}

#[test]
fn body_free_fall() {
    free_fall::<D2>(0.1, 0.3);
    free_fall::<D3>(DVec3::new(0.1, 0.2, 0.3), DQuat::from_rotation_x(0.3));
}

/// A constrained body: dragged at 10 mm/s along x (the 2D bucket of section 5.1), free
/// vertically, rotation locked, under gravity, a side force and a torque. It must move only
/// along its free axis: x = 0.01 t exactly, z = -g t^2 / 2 (1e-12 m), no rotation at all.
#[test]
fn constrained_body_moves_only_along_free_axes() {
    let mut w = empty::<D3>();
    let mut body =
        Body::new(RigidBody::new(1.0, DVec3::ONE, DVec3::ZERO, DQuat::IDENTITY).unwrap());
    body.axes = [
        AxisConstraint::Velocity(0.01),
        AxisConstraint::Fixed,
        AxisConstraint::Free,
    ];
    body.rotation_locked = true;
    body.external_force = DVec3::new(5.0, 3.0, 0.0);
    body.external_torque = DVec3::new(1.0, -2.0, 0.5);
    w.add_body(body, &[]).unwrap();
    w.run(1000).unwrap();
    let s = &w.bodies()[0].state;
    assert!((s.position.x - 0.01).abs() < 1e-12, "x {}", s.position.x);
    assert_eq!(s.position.y, 0.0);
    assert!(
        (s.position.z + 0.5 * 9.81).abs() < 1e-12,
        "z {}",
        s.position.z
    );
    assert_eq!(s.orientation, DQuat::IDENTITY);
    let mut w2 = empty::<D2>();
    let mut body = Body::new(RigidBody::new(1.0, 1.0, glam::DVec2::ZERO, 0.0).unwrap());
    body.axes[0] = AxisConstraint::Velocity(0.01);
    body.rotation_locked = true;
    body.external_torque = 3.0;
    w2.add_body(body, &[]).unwrap();
    w2.run(1000).unwrap();
    let s = &w2.bodies()[0].state;
    assert!((s.position.x - 0.01).abs() < 1e-12);
    assert!((s.position.y + 0.5 * 9.81).abs() < 1e-12);
    assert_eq!(s.orientation, 0.0);
}

/// A point-like body on a stiff rope is a pendulum: period
/// `T = 2 pi sqrt(l/g) (1 + theta0^2/16 + 11 theta0^4/3072)` (large-amplitude series), with
/// `l` the rope's static length. Tolerance 2e-4 relative on the mean of three periods.
#[test]
fn pendulum_on_a_rope_follows_the_analytic_period() {
    let mut w = empty::<D3>();
    w.set_dt(1e-4).unwrap();
    let (m, k, l0, th): (f64, f64, f64, f64) = (1.0, 1e6, 1.0, 0.05);
    let l = l0 + m * 9.81 / k;
    let anchor = DVec3::new(0.0, 0.0, 1.0);
    let x0 = anchor + DVec3::new(th.sin(), 0.0, -th.cos()) * l;
    let mut body = Body::new(RigidBody::new(m, DVec3::splat(1e-3), x0, DQuat::IDENTITY).unwrap());
    body.ropes
        .push(Rope::new(DVec3::ZERO, anchor, k, l0).unwrap());
    w.add_body(body, &[]).unwrap();
    let mut crossings = Vec::new();
    let mut prev = x0.x;
    for _ in 0..70_000 {
        w.step().unwrap();
        let x = w.bodies()[0].state.position.x;
        if prev > 0.0 && x <= 0.0 {
            crossings.push(w.time() - 1e-4 * x / (x - prev));
        }
        prev = x;
    }
    assert!(crossings.len() >= 4);
    let period = (crossings[3] - crossings[0]) / 3.0;
    let expect = std::f64::consts::TAU
        * (l / 9.81).sqrt()
        * (1.0 + th * th / 16.0 + 11.0 * th.powi(4) / 3072.0);
    assert!(
        ((period - expect) / expect).abs() < 2e-4,
        "period {period} vs {expect}"
    );
    assert!(w.bodies()[0].ropes[0].tension > 0.0);
}

/// A slack rope does not push, and a winch reeling in lifts the body: after the rope goes taut
/// the body rises at the winch speed (steady state: tension = weight, stretch constant).
#[test]
fn rope_is_tension_only_and_winch_lifts() {
    let mut w = empty::<D2>();
    w.set_dt(1e-4).unwrap();
    let anchor = glam::DVec2::new(0.0, 2.0);
    let mut body = Body::new(RigidBody::new(1.0, 1.0, glam::DVec2::ZERO, 0.0).unwrap());
    // rest length 2.5 > distance 2: slack, the body falls freely for a while
    body.ropes.push(
        Rope::new(glam::DVec2::ZERO, anchor, 1e5, 2.5)
            .unwrap()
            .with_damping(600.0)
            .unwrap()
            .with_winch(-0.2)
            .unwrap(),
    );
    w.add_body(body, &[]).unwrap();
    w.run(1000).unwrap();
    let y = w.bodies()[0].state.position.y;
    assert!(
        (y + 0.5 * 9.81 * 0.01).abs() < 1e-9,
        "slack: free fall, y {y}"
    );
    w.run(60_000).unwrap();
    let v = w.bodies()[0].state.velocity.y;
    assert!((v - 0.2).abs() < 1e-3, "rising at the winch speed: {v}");
    let t = w.bodies()[0].ropes[0].tension;
    assert!((t - 9.81).abs() < 1e-2 * 9.81, "tension {t}");
}

/// A PFC servo wall on a 4 x 4 square lattice of discs between a floor and two side walls
/// (no gravity): it must reach the target stress and hold it within 1 % (the floor then
/// carries the same force, checked too).
#[test]
fn servo_wall_holds_target_stress_on_a_bed() {
    use glam::DVec2;
    let (worst, _) = servo_bed(|w, m, _, y| {
        let top = w
            .add_wall(Wall::new(
                WallShape::plane(DVec2::new(0.0, y), -DVec2::Y).unwrap(),
                m,
            ))
            .unwrap();
        vec![WallRef::Plain(top)]
    });
    assert!(worst < 0.01, "servo error {worst:e}");
}

/// The 4 x 4 disc bed of `servo_wall_holds_target_stress_on_a_bed` with its top made of
/// `top`: (plain walls, mesh walls) returned by the closure, all moved by one servo. Returns
/// the largest relative error of the servo's measured force and of the floor's force over the
/// last 2000 steps, and the world.
fn servo_bed(
    top: impl Fn(&mut World<D2, LinearSpringDashpot>, MaterialId, f64, f64) -> Vec<WallRef>,
) -> (f64, World<D2, LinearSpringDashpot>) {
    use glam::DVec2;
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.3, 0.5)).unwrap();
    let cfg = WorldConfig::<D2> {
        depth: 0.01,
        local_damping: Some(LocalDamping::new(0.7).unwrap()),
        ..WorldConfig::zero_gravity()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let r = 0.005;
    let width = 8.0 * r;
    let floor = w
        .add_wall(Wall::new(
            WallShape::plane(DVec2::ZERO, DVec2::Y).unwrap(),
            m,
        ))
        .unwrap();
    w.add_wall(Wall::new(
        WallShape::plane(DVec2::ZERO, DVec2::X).unwrap(),
        m,
    ))
    .unwrap();
    w.add_wall(Wall::new(
        WallShape::plane(DVec2::new(width, 0.0), -DVec2::X).unwrap(),
        m,
    ))
    .unwrap();
    let walls = top(&mut w, m, width, 8.0 * r + 5e-4);
    for i in 0..4 {
        for j in 0..4 {
            let x = DVec2::new(r + 2.0 * r * i as f64, r + 2.0 * r * j as f64);
            w.add_ball(x, DVec2::ZERO, r, m).unwrap();
        }
    }
    let stress = 1e4;
    let area = width * 0.01;
    let servo = Servo::new(walls, -DVec2::Y, ServoTarget::Stress { stress, area }, 0.05).unwrap();
    w.add_servo(servo).unwrap();
    w.run(10_000).unwrap();
    let target = stress * area;
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        w.step().unwrap();
        let top_f = w.servos()[0].measured;
        let floor_f = -w.walls[floor].force.y;
        worst = worst
            .max(((top_f - target) / target).abs())
            .max(((floor_f - target) / target).abs());
    }
    (worst, w)
}

/// A servo moving a mesh wall (a 2D polyline top platen of 3 segments): the same bed and
/// target as the plain-wall servo test, held within 1 % (top and floor).
#[test]
fn servo_holds_target_stress_with_a_mesh_wall() {
    use dem::dem_walls::{MeshGeometry, MeshWall};
    use glam::DVec2;
    let (worst, w) = servo_bed(|w, m, width, y| {
        let pts: Vec<DVec2> = (0..4)
            .map(|k| DVec2::new(-0.01 + (width + 0.02) * k as f64 / 3.0, y))
            .collect();
        let g = MeshGeometry::polyline_path(&pts, false).unwrap();
        let k = w
            .add_mesh_wall(MeshWall::new(std::sync::Arc::new(g), m).unwrap())
            .unwrap();
        vec![WallRef::Mesh(k)]
    });
    assert!(worst < 0.01, "mesh servo error {worst:e}");
    assert_eq!(
        w.mesh_walls()[0].contacts,
        4,
        "the four top discs touch the platen"
    );
    eprintln!("mesh servo: largest error {worst:e}");
}

/// A group: the top platen is a plain segment over the left half and a mesh polyline over the
/// right half, moved by one servo on their summed load. The target is held within 1 % and the
/// two walls move together (the same displacement to 1e-12 m).
#[test]
fn servo_moves_a_group_of_plain_and_mesh_walls_together() {
    use dem::dem_walls::{MeshGeometry, MeshWall};
    use glam::DVec2;
    let (worst, w) = servo_bed(|w, m, width, y| {
        let p = w
            .add_wall(Wall::new(
                WallShape::segment(DVec2::new(-0.01, y), DVec2::new(0.5 * width, y)).unwrap(),
                m,
            ))
            .unwrap();
        let g = MeshGeometry::polyline_path(
            &[DVec2::new(0.5 * width, y), DVec2::new(width + 0.01, y)],
            false,
        )
        .unwrap();
        let k = w
            .add_mesh_wall(MeshWall::new(std::sync::Arc::new(g), m).unwrap())
            .unwrap();
        vec![WallRef::Plain(p), WallRef::Mesh(k)]
    });
    assert!(worst < 0.01, "group servo error {worst:e}");
    let y0 = 8.0 * 0.005 + 5e-4;
    // the segment's height from its distance to a point above it; the mesh's from its pose
    let probe = DVec2::new(0.01, 1.0);
    let plain_y = probe.y - w.walls[3].shape.distance(probe).0;
    let mesh_dy = w.mesh_walls()[0].position().y;
    assert!(
        ((plain_y - y0) - mesh_dy).abs() < 1e-12,
        "plain moved {:e}, mesh {mesh_dy:e}",
        plain_y - y0
    );
    assert!(
        mesh_dy < -1e-5,
        "the platen must have moved down: {mesh_dy:e}"
    );
    assert!(w.walls[3].contacts == 2 && w.mesh_walls()[0].contacts == 2);
    eprintln!("group servo: largest error {worst:e}");
}

/// Payload in a box fixed to a rotated body: particles at known body-frame points, some just
/// inside the box corners and faces, some 1 mm outside; the mass must be exactly the sum of the
/// inside particles' masses (same summation order). The same for a body given by a
/// non-diagonal inertia tensor (box in its given frame, not its principal frame).
#[test]
fn payload_in_a_rotated_body_box_is_exact() {
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 1.0, 0.3).normalize(), 0.7);
    let c = DVec3::new(0.3, -0.2, 0.5);
    let (lo, hi) = (
        DVec3::new(-0.05, -0.03, -0.02),
        DVec3::new(0.05, 0.03, 0.02),
    );
    let pts = [
        (DVec3::ZERO, 0.002, true),
        (DVec3::new(0.04, -0.02, 0.01), 0.003, true),
        (DVec3::new(-0.049, 0.029, -0.019), 0.001, true),
        (DVec3::new(0.049, -0.029, 0.019), 0.0015, true),
        (DVec3::new(0.051, 0.0, 0.0), 0.002, false),
        (DVec3::new(0.0, 0.031, 0.0), 0.002, false),
        (DVec3::new(0.0, 0.0, -0.021), 0.002, false),
        (DVec3::new(-0.06, 0.04, 0.03), 0.002, false),
    ];
    let tensor = {
        let r = glam::DMat3::from_quat(DQuat::from_rotation_y(0.4));
        let d = glam::DMat3::from_diagonal(DVec3::new(0.02, 0.03, 0.04));
        (r * d * r.transpose()).transpose().to_cols_array_2d()
    };
    for given in [false, true] {
        let mut w = empty::<D3>();
        let body = if given {
            Body::<D3>::from_inertia_tensor(2.0, tensor, c, q).unwrap()
        } else {
            Body::new(RigidBody::new(2.0, DVec3::ONE, c, q).unwrap())
        };
        w.add_body(body, &[]).unwrap();
        let mut expect = 0.0;
        for (p, r, inside) in pts {
            let i = w
                .add_ball(c + q * p, DVec3::ZERO, r, MaterialId(0))
                .unwrap();
            if inside {
                expect += w.particles.mass[i];
            }
        }
        let got = w.mass_in_body_box(0, lo, hi);
        assert!(
            (got - expect).abs() <= 1e-15 * expect,
            "tensor body {given}: {got} vs {expect}"
        );
        assert_eq!(w.mass_in_body_box(1, lo, hi), 0.0, "no such body");
    }
}

/// Displacement ratio (section 5.2): reset, move the body on by a known amount, and every
/// particle's displacement over the body's: a particle moving with the body gives 1, a still
/// one 0, one at twice the body's velocity 2, one moving across at half its speed 0.5 (no
/// gravity, no contacts: each moves at constant velocity). Tolerance 1e-9: the round-off of
/// 300 position updates at |x| <= 0.5 m (300 x 0.5 x 1.1e-16 = 2e-14 m) over a displacement of
/// 9e-5 m is 2e-10; before the body moves the ratios are empty.
#[test]
fn displacement_ratio_is_as_defined() {
    let mut w = empty::<D3>();
    w.set_gravity(DVec3::ZERO).unwrap();
    w.set_dt(1e-5).unwrap();
    let vb = DVec3::new(0.02, 0.0, 0.01);
    let mut body =
        Body::new(RigidBody::new(1.0, DVec3::ONE, DVec3::ZERO, DQuat::IDENTITY).unwrap());
    body.motion = dem::BodyMotion::Prescribed(
        dem::dem_walls::MotionSchedule::new(vec![(0.0, vb, DVec3::ZERO)]).unwrap(),
    );
    w.add_body(body, &[]).unwrap();
    let cases = [
        (vb, 1.0),
        (DVec3::ZERO, 0.0),
        (vb * 2.0, 2.0),
        (DVec3::new(0.0, 0.5 * vb.length(), 0.0), 0.5),
    ];
    for (k, (v, _)) in cases.iter().enumerate() {
        w.add_ball(
            DVec3::new(0.1 * k as f64, 0.5, 0.0),
            *v,
            0.002,
            MaterialId(0),
        )
        .unwrap();
    }
    w.run(100).unwrap();
    let reference = |w: &World<D3, LinearSpringDashpot>| w.bodies()[0].state.position;
    let dr = dem::DisplacementRatio::reset(&w, reference(&w));
    assert!(dr.ratios(&w, reference(&w)).is_empty());
    w.run(300).unwrap();
    let ratios = dr.ratios(&w, reference(&w));
    assert_eq!(ratios.len(), cases.len());
    for ((id, ratio), (_, expect)) in ratios.iter().zip(cases) {
        assert!(
            (ratio - expect).abs() < 1e-9,
            "particle {id:?}: {ratio} vs {expect}"
        );
    }
    let moved = (reference(&w) - DVec3::ZERO).length();
    assert!((moved - 400.0 * 1e-5 * vb.length()).abs() < 1e-15);
}

/// An inertia tensor as input (full, symmetric, non-diagonal, in the body's given frame): it
/// is refused by name when asymmetric, not positive definite, violating the triangle
/// inequality of the principal moments, or not finite.
#[test]
fn inertia_tensor_input_is_validated_by_name() {
    let ok = [
        [0.03, 0.004, 0.0],
        [0.004, 0.02, 0.001],
        [0.0, 0.001, 0.025],
    ];
    assert!(Body::<D3>::from_inertia_tensor(1.0, ok, DVec3::ZERO, DQuat::IDENTITY).is_ok());
    let check = |t: [[f64; 3]; 3], what: &str| {
        let e = Body::<D3>::from_inertia_tensor(1.0, t, DVec3::ZERO, DQuat::IDENTITY)
            .unwrap_err()
            .to_string();
        assert!(e.contains(what), "{e} should name {what}");
    };
    let mut asym = ok;
    asym[1][0] = 0.005;
    check(asym, "[1][0]");
    check(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -0.5]],
        "smallest principal moment",
    );
    check(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.5]],
        "largest principal moment",
    );
    let mut nan = ok;
    nan[2][1] = f64::NAN;
    check(nan, "[2][1]");
    let e = Body::<D3>::from_inertia_tensor(0.0, ok, DVec3::ZERO, DQuat::IDENTITY).unwrap_err();
    assert!(e.to_string().contains("mass"), "{e}");
}

/// A torque-free body given by a non-diagonal tensor `T = R0 diag(1, 2, 3) 1e-2 R0^T` in a
/// frame at orientation `qg`: its angular momentum at the start is `I_w w0` with
/// `I_w = Rg T Rg^T` from the input (1e-12 relative: the diagonalisation is right), stays
/// constant (1e-12), its kinetic energy is conserved to 1e-6 relative over 2 s (the NO_SQUISH
/// splitting's bounded error at w dt = 4e-4), and it moves exactly as the same body built from
/// its principal moments and axes `qg R0` by hand (world position of a body point, 1e-9 m).
#[test]
fn tensor_body_conserves_momentum_and_matches_the_principal_body() {
    let r0 = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.9);
    let qg = DQuat::from_rotation_x(0.4);
    let m0 = glam::DMat3::from_quat(r0);
    let tm = m0 * glam::DMat3::from_diagonal(DVec3::new(1.0, 2.0, 3.0) * 1e-2) * m0.transpose();
    let tensor = tm.transpose().to_cols_array_2d(); // row-major
    let c = DVec3::new(0.1, 0.2, 0.3);
    let w0 = DVec3::new(3.0, -1.0, 2.0);
    let mut a = Body::<D3>::from_inertia_tensor(2.0, tensor, c, qg).unwrap();
    a.state.set_omega(w0);
    let mut b =
        Body::new(RigidBody::new(2.0, DVec3::new(1.0, 2.0, 3.0) * 1e-2, c, qg * r0).unwrap());
    b.state.set_omega(w0);
    let rg = glam::DMat3::from_quat(qg);
    let l0 = rg * tm * rg.transpose() * w0;
    assert!(
        (a.state.angular_momentum - l0).length() < 1e-12 * l0.length(),
        "L {} vs I_w w0 {l0}",
        a.state.angular_momentum
    );
    let mut w = empty::<D3>();
    w.set_gravity(DVec3::ZERO).unwrap();
    w.set_dt(1e-4).unwrap();
    w.add_body(a, &[]).unwrap();
    w.add_body(b, &[]).unwrap();
    let e0 = w.bodies()[0].state.kinetic_energy();
    let p = DVec3::new(0.05, -0.02, 0.03); // a point of the given frame
    let mut worst_e: f64 = 0.0;
    let mut worst_x: f64 = 0.0;
    for _ in 0..20_000 {
        w.step().unwrap();
        let (a, b) = (&w.bodies()[0], &w.bodies()[1]);
        worst_e = worst_e.max((a.state.kinetic_energy() - e0).abs() / e0);
        let xb = b.state.position + b.state.orientation * (r0.inverse() * p);
        worst_x = worst_x.max((a.world_point(p) - xb).length());
        assert!((a.state.angular_momentum - l0).length() < 1e-12 * l0.length());
    }
    assert!(worst_e < 1e-6, "energy drift {worst_e:e}");
    assert!(
        worst_x < 1e-9,
        "tensor body vs principal body {worst_x:e} m"
    );
    eprintln!("tensor body: energy {worst_e:e}, vs principal body {worst_x:e} m");
}

/// The opt-in load recorder: a ball bouncing off a plain floor and another off a mesh wall (no
/// gravity). Each series has one sample per step equal to the wall's load read after that
/// step, and its impulse `sum F dt` is the ball's momentum change `-m dv` (velocity Verlet:
/// exact when the force is zero at both ends), 1e-12 relative. A body records its resultant
/// force each step. Off by default.
#[test]
fn load_series_match_the_per_step_loads_and_the_impulse() {
    use dem::dem_walls::{bucket::rectangle_mesh, MeshWall};
    let mut w = empty::<D3>();
    w.set_gravity(DVec3::ZERO).unwrap();
    let dt = 5e-5;
    w.set_dt(dt).unwrap();
    assert!(w.load_series().is_none());
    w.add_wall(Wall::new(
        WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(),
        MaterialId(0),
    ))
    .unwrap();
    let g = rectangle_mesh(
        DVec3::new(0.5, 0.2, 0.2),
        DVec3::Y * 0.2,
        DVec3::Z * 0.2,
        4,
        4,
    )
    .unwrap();
    w.add_mesh_wall(MeshWall::new(std::sync::Arc::new(g), MaterialId(0)).unwrap())
        .unwrap();
    let v = 0.1;
    w.add_ball(
        DVec3::new(0.0, 0.0, 0.0102),
        DVec3::Z * -v,
        0.01,
        MaterialId(0),
    )
    .unwrap();
    w.add_ball(
        DVec3::new(0.4898, 0.3, 0.3),
        DVec3::X * v,
        0.01,
        MaterialId(0),
    )
    .unwrap();
    let mut body = Body::new(
        RigidBody::new(1.0, DVec3::ONE, DVec3::new(5.0, 5.0, 5.0), DQuat::IDENTITY).unwrap(),
    );
    body.external_force = DVec3::new(0.5, 0.0, -0.25);
    body.record = true;
    w.add_body(body, &[]).unwrap();
    w.record_loads(true);
    let n = 2000;
    let mut seen = Vec::new();
    for _ in 0..n {
        w.step().unwrap();
        seen.push((w.walls[0].force, w.mesh_walls()[0].force));
    }
    let s = w.load_series().unwrap();
    assert_eq!((s.walls.len(), s.meshes.len()), (1, 1));
    assert_eq!((s.walls[0].len(), s.meshes[0].len()), (n, n));
    for (k, (fp, fm)) in seen.iter().enumerate() {
        assert_eq!(s.walls[0][k].force, *fp);
        assert_eq!(s.meshes[0][k].force, *fm);
    }
    let impulse =
        |series: &[dem::LoadSample<D3>]| series.iter().map(|x| x.force * dt).sum::<DVec3>();
    let p = &w.particles;
    // storage may be reordered: find the balls by id
    let ball = |id: u64| (0..p.len()).find(|&i| p.id[i].0 == id).unwrap();
    let (a, b) = (ball(0), ball(1));
    let dpa = (p.velocity[a] - DVec3::Z * -v) * p.mass[a];
    let dpb = (p.velocity[b] - DVec3::X * v) * p.mass[b];
    assert!(
        p.velocity[a].z > 0.0 && p.velocity[b].x < 0.0,
        "both balls bounced"
    );
    let (ia, ib) = (impulse(&s.walls[0]), impulse(&s.meshes[0]));
    assert!(
        (ia + dpa).length() < 1e-12 * dpa.length(),
        "floor {ia} vs {dpa}"
    );
    assert!(
        (ib + dpb).length() < 1e-12 * dpb.length(),
        "mesh {ib} vs {dpb}"
    );
    let series = &w.bodies()[0].series;
    assert_eq!(series.len(), n);
    assert!(series
        .iter()
        .all(|x| x.force == DVec3::new(0.5, 0.0, -0.25)));
}

fn tracked<D: Dim>() -> World<D, LinearSpringDashpot> {
    let mut mats = MaterialTable::new();
    mats.add(material(1e5, 0.3, 0.5)).unwrap();
    let cfg = WorldConfig::<D> {
        track_energy: true,
        ..WorldConfig::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    w.set_dt(1e-4).unwrap();
    w
}

/// A pendulum (1 kg) on a damped rope (k = 1e4 N/m, damping ratio 0.1 on the stretch rate)
/// started 10 mm beyond its static stretch, swinging from `th` (rad); 2 s at `dt`. Returns the
/// ledger.
fn damped_rope_pendulum(th: f64, dt: f64) -> dem::EnergyLedger {
    let mut w = tracked::<D3>();
    w.set_dt(dt).unwrap();
    let (m, k, l0): (f64, f64, f64) = (1.0, 1e4, 1.0);
    let c = 0.1 * 2.0 * (k * m).sqrt();
    let l = l0 + m * 9.81 * th.cos() / k + 0.01;
    let anchor = DVec3::new(0.0, 0.0, 1.0);
    let x0 = anchor + DVec3::new(th.sin(), 0.0, -th.cos()) * l;
    let mut body = Body::new(RigidBody::new(m, DVec3::splat(1e-3), x0, DQuat::IDENTITY).unwrap());
    body.ropes.push(
        Rope::new(DVec3::ZERO, anchor, k, l0)
            .unwrap()
            .with_damping(c)
            .unwrap(),
    );
    w.add_body(body, &[]).unwrap();
    w.run((2.0 / dt).round() as u64).unwrap();
    *w.ledger()
}

/// Body and rope energy in the ledger. Hanging still (th = 0) the axial mode rings down
/// (damping ratio 0.1 at 100 rad/s: e^-40 of its energy left after 2 s) and its energy
/// `k d^2 / 2 = 0.5 J` (d = 10 mm) must all be booked as rope dissipation, 1e-3 relative.
/// Swinging from 0.3 rad, the ledger (body kinetic and potential, rope elastic, rope
/// dissipation) must close to 1e-3 of its scale at dt = 1e-4 s (w dt = 0.01 for the axial
/// mode), and the error must fall as dt (first-order booking of the dashpot, as for the
/// contact dashpots): at dt / 4 below 0.35 of it.
#[test]
fn pendulum_on_a_damped_rope_closes_the_ledger() {
    let still = damped_rope_pendulum(0.0, 1e-4);
    let d = still.dissipated_ropes;
    assert!(
        (d - 0.5).abs() < 1e-3 * 0.5,
        "rope dissipation {d} J vs 0.5 J"
    );
    let coarse = damped_rope_pendulum(0.3, 1e-4);
    let fine = damped_rope_pendulum(0.3, 2.5e-5);
    assert!(
        coarse.kinetic_bodies + coarse.potential.abs() > 0.01,
        "still swinging"
    );
    assert_first_order_closure(&coarse, &fine, 1e-3);
    eprintln!(
        "damped rope pendulum: still: dissipated {d} J; swinging: closure {:e} -> {:e}",
        coarse.closure_error, fine.closure_error
    );
}

/// A body dragged at 10 mm/s along x (prescribed), fixed in y, free in z, rotation locked,
/// with a side force and a torque, falling onto a slack damped rope whose winch reels in at
/// 0.1 m/s (the rope snaps taut, then lifts it): the constraint, external-load and winch
/// work close the ledger to 5e-3 at dt = 1e-4 s, falling as dt (below 0.35 of that at dt / 4).
#[test]
fn constrained_body_winch_and_loads_close_the_ledger() {
    let run = |dt: f64| {
        let mut w = tracked::<D3>();
        w.set_dt(dt).unwrap();
        let anchor = DVec3::new(0.0, 0.0, 2.0);
        let mut body =
            Body::new(RigidBody::new(2.0, DVec3::ONE, DVec3::ZERO, DQuat::IDENTITY).unwrap());
        body.axes = [
            AxisConstraint::Velocity(0.01),
            AxisConstraint::Fixed,
            AxisConstraint::Free,
        ];
        body.rotation_locked = true;
        body.external_force = DVec3::new(5.0, 3.0, -4.0);
        body.external_torque = DVec3::new(1.0, -2.0, 0.5);
        body.ropes.push(
            Rope::new(DVec3::new(0.05, 0.0, 0.1), anchor, 1e4, 1.99)
                .unwrap()
                .with_damping(100.0)
                .unwrap()
                .with_winch(-0.1)
                .unwrap(),
        );
        w.add_body(body, &[]).unwrap();
        w.run((2.0 / dt).round() as u64).unwrap();
        let b = &w.bodies()[0];
        assert!(b.state.velocity.z > 0.05, "lifted: {}", b.state.velocity.z);
        assert!((b.state.position.x - 0.02).abs() < 1e-9 && b.state.position.y == 0.0);
        *w.ledger()
    };
    let (coarse, fine) = (run(1e-4), run(2.5e-5));
    assert!(
        coarse.work_external > 1.0,
        "winch work {}",
        coarse.work_external
    );
    assert_first_order_closure(&coarse, &fine, 5e-3);
    eprintln!(
        "winch + constraints: external work {:.3} J, closure {:e} -> {:e}",
        coarse.work_external, coarse.closure_error, fine.closure_error
    );
}

/// A ball (restitution 0.5, friction 0.3) dropped on a plate mesh carried by a dynamic body
/// that hangs on a damped rope: the contact work goes into the body's kinetic energy (no wall
/// work is booked), and particles, contacts, body and rope close the ledger as well as the
/// same ball on a fixed plate does (the particle ledger's first-order dashpot booking sets
/// both: measured 1.2e-2 fixed, 8e-3 carried at 72 steps per contact): below 1.5e-2 at
/// dt = 2e-5 s and below 0.35 of that at dt / 4.
#[test]
fn body_with_a_mesh_hit_by_a_ball_closes_the_ledger() {
    use dem::dem_walls::{bucket::rectangle_mesh, MeshWall};
    let run = |dt: f64| {
        let mut w = tracked::<D3>();
        w.set_dt(dt).unwrap();
        let g = rectangle_mesh(
            DVec3::new(-0.1, -0.1, 0.0),
            DVec3::X * 0.2,
            DVec3::Y * 0.2,
            6,
            6,
        )
        .unwrap();
        let k = w
            .add_mesh_wall(MeshWall::new(std::sync::Arc::new(g), MaterialId(0)).unwrap())
            .unwrap();
        let mass = 0.05;
        let mut body = Body::new(
            RigidBody::new(
                mass,
                DVec3::new(2e-4, 2e-4, 4e-4),
                DVec3::ZERO,
                DQuat::IDENTITY,
            )
            .unwrap(),
        );
        let anchor = DVec3::new(0.0, 0.0, 0.5);
        let kr = 50.0;
        body.ropes.push(
            Rope::new(DVec3::ZERO, anchor, kr, 0.5 - mass * 9.81 / kr)
                .unwrap()
                .with_damping(0.2)
                .unwrap(),
        );
        w.add_body(body, &[k]).unwrap();
        w.add_ball(
            DVec3::new(0.02, 0.01, 0.03),
            DVec3::new(0.1, 0.0, -0.5),
            0.01,
            MaterialId(0),
        )
        .unwrap();
        w.run((0.2 / dt).round() as u64).unwrap();
        *w.ledger()
    };
    let (coarse, fine) = (run(2e-5), run(5e-6));
    assert!(coarse.dissipated_dashpot > 0.0 && coarse.kinetic_bodies > 0.0);
    assert_eq!(
        coarse.work_walls, 0.0,
        "the walls of a dynamic body do no external work"
    );
    assert_first_order_closure(&coarse, &fine, 1.5e-2);
    eprintln!(
        "ball on a hanging body: closure {:e} -> {:e}",
        coarse.closure_error, fine.closure_error
    );
}
