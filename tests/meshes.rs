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
use dem::dem_walls::{MeshGeometry, MeshWall};
use dem::prelude::*;
use glam::{DVec2, DVec3};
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
