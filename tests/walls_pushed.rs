//! `World::walls` is a public `Vec`: a wall pushed onto it directly, not through
//! [`World::add_wall`], must still take part in the contacts. The world keeps its per-wall contact
//! lists in step with `walls` (their lengths are checked before every step and `prepare`).

mod common;
use common::material;
use dem::prelude::*;

/// A ball falls 20 mm under gravity onto a plane floor added after 100 steps; the floor is added
/// through `add_wall` in one world and pushed onto `world.walls` in the other. Both runs must give the
/// same bits at every step (position, velocity, the floor's force), and the ball must land (the floor
/// carries a load at some step, and the ball's centre never goes below half a radius above the floor),
/// in 2D and 3D. Before the world kept the lists in step, the pushed wall made the step panic (index
/// out of bounds).
fn pushed_wall_is_a_wall<D: Dim>() {
    let run = |push: bool| {
        let mut mats = MaterialTable::new();
        let m = mats.add(material(1e5, 0.3, 0.5)).unwrap();
        let mut w =
            World::<D, _>::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
        let up = D::up();
        let r = 0.01;
        w.add_ball(up * (r + 0.02), D::Vector::ZERO, r, m).unwrap();
        w.set_dt(1e-5).unwrap();
        let mut trace = Vec::new();
        for k in 0..20_000 {
            if k == 100 {
                let floor = Wall::new(WallShape::plane(D::Vector::ZERO, up).unwrap(), m).rigid();
                if push {
                    w.walls.push(floor);
                } else {
                    w.add_wall(floor).unwrap();
                }
            }
            w.step().unwrap();
            let floor = w.walls.first().map_or(D::Vector::ZERO, |f| f.force);
            trace.push((w.particles.position[0], w.particles.velocity[0], floor));
        }
        (trace, w.touching_wall_contacts())
    };
    let (added, touching_added) = run(false);
    let (pushed, touching_pushed) = run(true);
    assert_eq!(touching_added, touching_pushed);
    assert!(
        added == pushed,
        "{}D: a pushed wall gives other bits than an added one",
        D::N
    );
    let lowest = added
        .iter()
        .map(|s| s.0.dot(D::up()))
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest > 0.005,
        "{}D: the ball fell through: {lowest} m",
        D::N
    );
    assert!(
        added.iter().any(|s| s.2.dot(D::up()) < 0.0),
        "{}D: no load on the floor",
        D::N
    );
}

#[test]
fn a_wall_pushed_onto_walls_is_a_wall_3d() {
    pushed_wall_is_a_wall::<D3>();
}

#[test]
fn a_wall_pushed_onto_walls_is_a_wall_2d() {
    pushed_wall_is_a_wall::<D2>();
}
