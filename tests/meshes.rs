//! Mesh walls against the analytic plane.
//!
//! A flat mesh is the plane: by the contact rule (one contact per flat region, the closest
//! point's distance and normal), a ball on any triangulation of a plane must feel exactly the
//! analytic plane's force, with its tangential history carried across every edge it crosses.
//! So a ball bouncing, then sliding and rolling with friction across many triangles (several
//! triangulations, long thin slivers among them) must follow the plane's trajectory to 1e-9
//! relative (round-off of the barycentric snap and of the local-frame transform only). Any
//! double-counted edge or history reset shows as an O(1) difference.

mod common;
use common::material;
use dem::dem_walls::bucket::{push_grid, rectangle_mesh};
use dem::dem_walls::{MeshGeometry, MeshWall, MotionSchedule};
use dem::prelude::*;
use glam::{DQuat, DVec2, DVec3};
use std::sync::Arc;

fn world<D: Dim>(m: Material) -> (World<D, LinearSpringDashpot>, MaterialId) {
    let mut mats = MaterialTable::new();
    let id = mats.add(m).unwrap();
    let cfg = WorldConfig::<D> {
        depth: 0.01,
        ..WorldConfig::default()
    };
    (
        World::new(LinearSpringDashpot::new(), mats, cfg).unwrap(),
        id,
    )
}

/// Runs a ball thrown obliquely at the floor z = 0 (y = 0 in 2D) with spin, once against the
/// plane and once against `mesh`; returns the largest relative difference of position, velocity,
/// spin and force over the run (scales: the radius, the impact speed, 30 rad/s, and the peak
/// contact force so far: the resting force mg is 1e-5 of the stiffness x radius, so a round-off
/// drift of 1e-15 m in the path alone is 1e-9 of mg).
fn compare<D: Dim>(mesh: MeshGeometry, steps: usize) -> (f64, usize) {
    let mat = material(1e5, 0.4, 0.6);
    let (mut a, ma) = world::<D>(mat.clone());
    let (mut b, mb) = world::<D>(mat);
    a.add_wall(Wall::new(
        WallShape::plane(D::Vector::ZERO, D::up()).unwrap(),
        ma,
    ))
    .unwrap();
    b.add_mesh_wall(MeshWall::new(Arc::new(mesh), mb).unwrap())
        .unwrap();
    let flat = |v: D::Vector| v - D::up() * v.dot(D::up());
    let x0 = flat(D::vector(0.013, 0.021, 0.021)) + D::up() * 0.0101;
    let v0 = flat(D::vector(0.35, 0.12, 0.12)) - D::up() * 0.1;
    for w in [&mut a, &mut b] {
        w.add_ball(x0, v0, 0.01, MaterialId(0)).unwrap();
        w.set_dt(2e-6).unwrap();
    }
    let mut worst: f64 = 0.0;
    let mut touching = 0;
    let mut peak = a.particles.mass[0] * 9.81;
    for _ in 0..steps {
        a.step().unwrap();
        b.step().unwrap();
        touching += a.touching_wall_contacts();
        assert_eq!(a.touching_wall_contacts(), b.touching_wall_contacts());
        let (p, q) = (&a.particles, &b.particles);
        let rel = |x: D::Vector, y: D::Vector, s: f64| (x - y).length() / s;
        peak = peak.max(p.force[0].length());
        let fs = peak;
        worst = worst
            .max(rel(p.position[0], q.position[0], 0.01))
            .max(rel(p.velocity[0], q.velocity[0], 0.3))
            .max(rel(p.force[0], q.force[0], fs))
            .max((p.omega[0] - q.omega[0]).length() / 30.0);
    }
    (worst, touching)
}

fn sliver_mesh() -> MeshGeometry {
    // strips 0.5 m long and 2 mm wide, each split along a diagonal: aspect ratio 250
    let (mut v, mut t) = (Vec::new(), Vec::new());
    push_grid(
        &mut v,
        &mut t,
        DVec3::new(-0.2, -0.05, 0.0),
        DVec3::new(0.5, 0.0, 0.0),
        DVec3::new(0.0, 0.1, 0.0),
        1,
        50,
    );
    MeshGeometry::triangles(v, t).unwrap()
}

fn fan_mesh() -> MeshGeometry {
    // a fan of 64 long thin triangles about a centre right under the ball's path
    let c = DVec3::new(0.03, 0.025, 0.0);
    let mut v = vec![c];
    let n = 64;
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        v.push(c + DVec3::new(a.cos(), a.sin(), 0.0) * 0.4);
    }
    let t = (0..n).map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
    MeshGeometry::triangles(v, t).unwrap()
}

#[test]
fn flat_meshes_give_the_plane_force_in_3d() {
    let meshes = [
        // one quad, two triangles
        rectangle_mesh(
            DVec3::new(-0.3, -0.3, 0.0),
            DVec3::X * 0.6,
            DVec3::Y * 0.6,
            1,
            1,
        )
        .unwrap(),
        // fine grid: 2.5 mm cells, the ball crosses dozens of edges and vertices
        rectangle_mesh(
            DVec3::new(-0.05, -0.05, 0.0),
            DVec3::X * 0.2,
            DVec3::Y * 0.2,
            80,
            80,
        )
        .unwrap(),
        sliver_mesh(),
        fan_mesh(),
    ];
    for (k, m) in meshes.into_iter().enumerate() {
        // 100 ms: bounces, then sliding and rolling over the triangles
        let (worst, touching) = compare::<D3>(m, 50_000);
        assert!(touching > 20_000, "mesh {k}: the ball must touch the floor");
        assert!(
            worst < 1e-9,
            "mesh {k}: relative difference {worst:e} to the plane"
        );
    }
}

#[test]
fn flat_polylines_give_the_plane_force_in_2d() {
    let pts: Vec<DVec2> = (0..=100)
        .map(|k| DVec2::new(-0.1 + 0.003 * k as f64, 0.0))
        .collect();
    let lines = [
        MeshGeometry::polyline_path(&[DVec2::new(-1.0, 0.0), DVec2::new(1.0, 0.0)], false).unwrap(),
        MeshGeometry::polyline_path(&pts, false).unwrap(),
    ];
    for (k, m) in lines.into_iter().enumerate() {
        let (worst, touching) = compare::<D2>(m, 50_000);
        assert!(touching > 20_000);
        assert!(
            worst < 1e-9,
            "polyline {k}: relative difference {worst:e} to the line"
        );
    }
}

/// A ball resting in a 90-degree concave corner (floor z = 0 and wall x = 0 of one mesh),
/// pushed into the corner by gravity and a horizontal force: both faces act, each with the
/// force the analytic plane would give (overlaps m g / k and F / k with k the series stiffness
/// of ball and wall springs, 1e5 / 2 N/m); tolerance 1e-6 relative after settling with damping.
#[test]
fn concave_corner_gives_both_faces() {
    let (mut w, m) = world::<D3>(material(1e5, 0.0, 0.3));
    let (mut v, mut t) = (Vec::new(), Vec::new());
    push_grid(
        &mut v,
        &mut t,
        DVec3::ZERO,
        DVec3::X * 0.1,
        DVec3::Y * 0.1,
        4,
        4,
    ); // floor, +z
    push_grid(
        &mut v,
        &mut t,
        DVec3::ZERO,
        DVec3::Y * 0.1,
        DVec3::Z * 0.1,
        4,
        4,
    ); // wall, +x
    let mesh = MeshGeometry::triangles(v, t).unwrap();
    w.add_mesh_wall(MeshWall::new(Arc::new(mesh), m).unwrap())
        .unwrap();
    w.set_local_damping(Some(LocalDamping::new(0.7).unwrap()));
    let i = w
        .add_ball(DVec3::new(0.01, 0.037, 0.01), DVec3::ZERO, 0.01, m)
        .unwrap();
    w.set_gravity(DVec3::new(-9.81, 0.0, -9.81)).unwrap();
    w.run(40_000).unwrap();
    assert_eq!(w.touching_wall_contacts(), 2);
    let mg = w.particles.mass[i] * 9.81;
    let k = 0.5e5;
    let x = w.particles.position[i];
    assert!(
        ((0.01 - x.z) - mg / k).abs() < 1e-6 * mg / k,
        "floor overlap {}",
        0.01 - x.z
    );
    assert!(
        ((0.01 - x.x) - mg / k).abs() < 1e-6 * mg / k,
        "wall overlap {}",
        0.01 - x.x
    );
    let f = w.mesh_walls()[0].force;
    assert!(
        (f - DVec3::new(-mg, 0.0, -mg)).length() < 1e-6 * mg,
        "load {f}"
    );
}

/// A ball on the outside of a convex box edge gets one contact, not one per face.
#[test]
fn convex_edge_gives_one_contact() {
    let (mut w, m) = world::<D3>(material(1e5, 0.0, 0.3));
    let b = dem::dem_walls::bucket::box_mesh(DVec3::splat(-0.1), DVec3::ZERO).unwrap();
    w.add_mesh_wall(MeshWall::new(Arc::new(b), m).unwrap())
        .unwrap();
    w.set_gravity(DVec3::ZERO).unwrap();
    // centre beyond the edge x = 0, z = 0, at distance 0.0099 along the diagonal
    let d = 0.0099 / 2f64.sqrt();
    w.add_ball(DVec3::new(d, -0.05, d), DVec3::ZERO, 0.01, m)
        .unwrap();
    w.prepare().unwrap();
    assert_eq!(w.touching_wall_contacts(), 1);
    let f = w.particles.force[0];
    // one contact along the diagonal, overlap 1e-4 m, spring in series k = 5e4 N/m
    let expect = DVec3::new(1.0, 0.0, 1.0).normalize() * (5e4 * 1e-4);
    assert!(
        (f - expect).length() < 1e-9 * expect.length(),
        "{f} vs {expect}"
    );
}

/// Equilibrium height of a ball of radius `r` resting on a floor under gravity: `r - m g / k`
/// with `k` the series stiffness of ball and wall springs (`material(1e5, ..)`: 5e4 N/m).
fn rest_height(mass: f64, r: f64) -> f64 {
    r - mass * 9.81 / 0.5e5
}

/// A ball at rest on a mesh floor that starts to translate at `v` (a belt): friction is the only
/// horizontal force and acts at the contact point, so the ball's angular momentum about the
/// contact point in the belt's frame is conserved and it ends rolling with its centre at
/// `2/7 v` (uniform sphere, `I = 2/5 m r^2`; e.g. Kleppner & Kolenkow, problem 7.x, the
/// bowling ball), its contact point moving with the belt; the belt's work is
/// `v . (m 2/7 v) = 2/7 m v^2` (the impulse it gives). Tolerance 1e-3 relative after the
/// slip and the tangential-spring ringing have died out (contact dashpot, e = 0.6). The
/// same scene with a plain plane moving at `v` gives the same trajectory to 1e-9 relative,
/// and both energy ledgers close to 2e-3 (first-order booking of slip, see README).
#[test]
fn translating_mesh_floor_carries_a_resting_ball() {
    let v = DVec3::new(0.04, 0.03, 0.0);
    let run = |mesh: bool| {
        let mut mats = MaterialTable::new();
        let m = mats.add(material(1e5, 0.5, 0.6)).unwrap();
        let cfg = WorldConfig::<D3> {
            track_energy: true,
            ..WorldConfig::default()
        };
        let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
        if mesh {
            let g = rectangle_mesh(
                DVec3::new(-0.2, -0.2, 0.0),
                DVec3::X * 0.4,
                DVec3::Y * 0.4,
                16,
                16,
            )
            .unwrap();
            let s = MotionSchedule::new(vec![(0.0, v, DVec3::ZERO)]).unwrap();
            w.add_mesh_wall(MeshWall::new(Arc::new(g), m).unwrap().with_schedule(s))
                .unwrap();
        } else {
            w.add_wall(
                Wall::new(WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(), m)
                    .with_velocity(v)
                    .unwrap(),
            )
            .unwrap();
        }
        let r: f64 = 0.01;
        let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        w.add_ball(
            DVec3::new(0.003, 0.007, rest_height(mass, r)),
            DVec3::ZERO,
            r,
            m,
        )
        .unwrap();
        w.set_dt(5e-5).unwrap();
        let mut path = Vec::new();
        for _ in 0..3000 {
            w.step().unwrap();
            path.push((
                w.particles.position[0],
                w.particles.velocity[0],
                w.particles.force[0],
            ));
        }
        (w, path, mass)
    };
    let (wm, pm, mass) = run(true);
    let (wp, pp, _) = run(false);
    let p = &wm.particles;
    let vc = p.velocity[0];
    let expect = v * (2.0 / 7.0);
    assert!(
        (vc - expect).length() < 1e-3 * expect.length(),
        "centre {vc} vs 2/7 v = {expect}"
    );
    let contact = vc + p.omega[0].cross(DVec3::Z * -0.01);
    assert!(
        (contact - v).length() < 1e-3 * v.length(),
        "contact point {contact} vs belt {v}"
    );
    let work = wm.ledger().work_walls;
    let w_expect = 2.0 / 7.0 * mass * v.length_squared();
    assert!(
        (work - w_expect).abs() < 1e-3 * w_expect,
        "belt work {work:e} vs 2/7 m v^2 = {w_expect:e}"
    );
    let mut worst: f64 = 0.0;
    for ((xa, va, fa), (xb, vb, fb)) in pm.iter().zip(&pp) {
        worst = worst
            .max((*xa - *xb).length() / 0.01)
            .max((*va - *vb).length() / v.length())
            .max((*fa - *fb).length() / (mass * 9.81));
    }
    assert!(worst < 1e-9, "moving mesh vs moving plane: {worst:e}");
    eprintln!(
        "belt: centre {:e}, work {:e} relative; mesh vs plane {worst:e}; closure {:e} / {:e}",
        (vc - expect).length() / expect.length(),
        (work - w_expect).abs() / w_expect,
        wm.ledger().closure_error,
        wp.ledger().closure_error
    );
    for w in [&wm, &wp] {
        let e = w.ledger().closure_error;
        assert!(e < 2e-3, "ledger closure {e:e}");
    }
}

/// A ball rolling without slip on a mesh turntable spinning at `W` (rad/s, about z through
/// the origin): the no-slip condition `v + w x (-r z) = W z x x` and the contact torque give
/// `dv/dt = (2/7) W z x v` (uniform sphere; Weltner, Am. J. Phys. 47 (1979) 984; Ehrlich &
/// Tuszynski, Am. J. Phys. 63 (1995) 351), so the centre runs on a circle at `2/7 W`. Started
/// at `x0` with `v0 = W z x x0` and no spin (rolling from the first step), after a quarter
/// turn of that circle the centre must be where the closed form puts it, within 1e-3 of the
/// circle's radius (the contact's compliance and the discrete rolling condition), and its
/// contact point must move with the table, `W z x x`, within 1e-3 of `|v0|`; the ledger
/// closes to 2e-3.
#[test]
fn rotating_mesh_gives_a_ball_the_turntable_motion() {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.6)).unwrap();
    let cfg = WorldConfig::<D3> {
        track_energy: true,
        ..WorldConfig::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let big = 10.0;
    let table = rectangle_mesh(DVec3::new(-0.5, -0.5, 0.0), DVec3::X, DVec3::Y, 8, 8).unwrap();
    let spin = DVec3::Z * big;
    w.add_mesh_wall(
        MeshWall::new(Arc::new(table), m)
            .unwrap()
            .with_motion(DVec3::ZERO, spin)
            .unwrap(),
    )
    .unwrap();
    let r: f64 = 0.01;
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let x0 = DVec3::new(0.05, 0.0, rest_height(mass, r));
    let v0 = spin.cross(DVec3::new(x0.x, x0.y, 0.0));
    w.add_ball(x0, v0, r, m).unwrap();
    let dt = 5e-5;
    w.set_dt(dt).unwrap();
    let rate = 2.0 / 7.0 * big;
    let quarter = std::f64::consts::FRAC_PI_2 / rate;
    let n = (quarter / dt).round() as usize;
    w.run(n as u64).unwrap();
    let t = w.time();
    // closed form: v(t) = Rot_z(rate t) v0, centre of the circle c = x0 + z x v0 / rate
    let radius = v0.length() / rate;
    let c = DVec3::new(x0.x, x0.y, 0.0) + DVec3::Z.cross(v0) / rate;
    let a = rate * t;
    let start = DVec3::new(x0.x, x0.y, 0.0) - c;
    let expect = c + DQuat::from_rotation_z(a) * start;
    let x = w.particles.position[0];
    let err = (DVec3::new(x.x, x.y, 0.0) - expect).length() / radius;
    assert!(err < 1e-3, "centre {x} vs {expect}: {err:e} of the radius");
    let p = &w.particles;
    let contact = p.velocity[0] + p.omega[0].cross(DVec3::Z * -r);
    let table_v = spin.cross(DVec3::new(x.x, x.y, 0.0));
    let slip = (contact - table_v).length() / v0.length();
    assert!(
        slip < 1e-3,
        "contact point {contact} vs table {table_v}: {slip:e}"
    );
    let e = w.ledger().closure_error;
    assert!(e < 2e-3, "ledger closure {e:e}");
    eprintln!("turntable: centre {err:e} of the radius, slip {slip:e}, closure {e:e}");
}

/// Runs a ball with a loaded tangential spring (started sliding at `v0` with no spin, friction
/// high enough that it never slips: the contact point rings on the spring while the centre
/// rolls on at `2/7 v0`) once on the analytic plane z = 0 and once on `mesh`, and returns the
/// largest difference of the contact force per step relative to `m g`, the largest tangential
/// force seen (relative to the Coulomb limit) and the ball's final position.
fn loaded_spring_across(
    mesh: MeshGeometry,
    x0: DVec3,
    v0: DVec3,
    steps: usize,
) -> (f64, f64, DVec3) {
    let mat = material(1e5, 0.9, 1.0);
    let (mut a, ma) = world::<D3>(mat.clone());
    let (mut b, mb) = world::<D3>(mat);
    a.add_wall(Wall::new(
        WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(),
        ma,
    ))
    .unwrap();
    b.add_mesh_wall(MeshWall::new(Arc::new(mesh), mb).unwrap())
        .unwrap();
    let r: f64 = 0.01;
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let mg = mass * 9.81;
    for w in [&mut a, &mut b] {
        w.add_ball(
            DVec3::new(x0.x, x0.y, rest_height(mass, r)),
            v0,
            r,
            MaterialId(0),
        )
        .unwrap();
        w.set_dt(2e-5).unwrap();
    }
    let (mut worst, mut loaded): (f64, f64) = (0.0, 0.0);
    for _ in 0..steps {
        a.step().unwrap();
        b.step().unwrap();
        assert_eq!(b.touching_wall_contacts(), 1, "one contact, always");
        let (fa, fb) = (a.particles.force[0], b.particles.force[0]);
        worst = worst.max((fa - fb).length() / mg);
        let ft = (fa + DVec3::Z * mg).truncate().length();
        loaded = loaded.max(ft / (0.9 * mg));
    }
    (worst, loaded, b.particles.position[0])
}

/// Contact history follows a contact over the shared edge of two coplanar triangles: the
/// ball's centre crosses the diagonal y = x of a two-triangle square while its tangential
/// spring is loaded (its peak must lie between 0.3 and 1 of the Coulomb limit: loaded, no
/// slip; 0.66 measured). A reset or a second contact at the edge would change the force by
/// O(the spring force, 0.4 m g); it must stay
/// the analytic plane's to 1e-9 m g at every step (the flat-mesh rule of README).
#[test]
fn tangential_history_survives_a_coplanar_edge() {
    let v = vec![
        DVec3::new(-0.1, -0.1, 0.0),
        DVec3::new(0.1, -0.1, 0.0),
        DVec3::new(0.1, 0.1, 0.0),
        DVec3::new(-0.1, 0.1, 0.0),
    ];
    let mesh = MeshGeometry::triangles(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
    // start 2e-5 m on the upper-left side of the diagonal, drift at 2/7 v0 = 1.4e-3 m/s
    let x0 = DVec3::new(-2e-5, 0.0, 0.0);
    let (worst, loaded, x) = loaded_spring_across(mesh, x0, DVec3::X * 0.005, 3000);
    assert!(x.y - x.x < -2e-5, "the ball must cross the edge: {x}");
    assert!(
        loaded > 0.3 && loaded < 1.0,
        "spring loaded below slip: {loaded}"
    );
    assert!(worst < 1e-9, "force difference to the plane {worst:e} m g");
    eprintln!("coplanar edge: difference {worst:e} m g, spring at {loaded:.2} of the limit");
}

/// Rolling with a loaded tangential spring over a convex edge bent by `b` = 0.2 degrees
/// (z = 0 for x < 0, z = -x tan b beyond): the contact goes face -> edge -> face in one region,
/// its history is rotated into each new tangent plane, so the force may differ from the flat
/// plane's only by O(b): the normal turns by at most `b` and the slope adds `m g sin b`
/// along it, so |F_bent - F_flat| <= (1 + mu + 1) b m g (spring force <= mu m g, turned by b;
/// weight component; normal force turned by b). A reset or a double contact at the edge
/// would be O(0.4 m g), 50 times that bound.
#[test]
fn rolling_over_a_slightly_bent_convex_edge_has_no_jump() {
    let b: f64 = 0.2f64.to_radians();
    let dz = 0.1 * b.tan();
    let v = vec![
        DVec3::new(-0.1, -0.1, 0.0),
        DVec3::new(0.0, -0.1, 0.0),
        DVec3::new(0.0, 0.1, 0.0),
        DVec3::new(-0.1, 0.1, 0.0),
        DVec3::new(0.1, -0.1, -dz),
        DVec3::new(0.1, 0.1, -dz),
    ];
    let mesh =
        MeshGeometry::triangles(v, vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]]).unwrap();
    let x0 = DVec3::new(-2e-5, 0.0, 0.0);
    // the edge region is x in [0, r sin b] = [0, 3.5e-5]: 5000 steps (0.1 s) take the centre
    // over it and onto the far face
    let (worst, loaded, x) = loaded_spring_across(mesh, x0, DVec3::X * 0.005, 5000);
    assert!(
        x.x > 0.01 * b.sin(),
        "the ball must pass the edge region: {x}"
    );
    assert!(
        loaded > 0.3 && loaded < 1.0,
        "spring loaded below slip: {loaded}"
    );
    let bound = (2.0 + 0.9) * b;
    assert!(
        worst < bound,
        "force difference to the flat plane {worst:e} m g > {bound:e}"
    );
    eprintln!("bent edge: difference {worst:e} m g (bound {bound:e})");
}
