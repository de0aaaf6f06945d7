//! A downstream user's program: twenty glass balls dropped into a box of six plane walls settle
//! under gravity with PFC local damping, through the public API of `dem` alone; the settled
//! state is checked, and a VTK series of the drop is written with `dem-io` and read back.
//!
//! Checks (the process exits non-zero if one fails):
//! - statics: the walls together carry the weight of the balls, `sum m g`, vertically to 1 %
//!   (Newton's third law through the recorded wall loads; with friction 0.3 the side walls take
//!   a few percent of it, as Janssen's arching says, so the floor alone carries less), and no net
//!   horizontal load;
//! - settled: kinetic energy below 1e-6 of `N m g r`;
//! - plausible: every centre is inside the box, and the mean centre height lies between
//!   `0.99 r` (the static overlap is m g / k, 0.1 % of r here) and `3 r` (20 balls fit in one
//!   5 x 5 layer of the 0.1 m floor, so none sits higher than a second layer);
//! - the state is finite;
//! - the `.pvd` lists every frame written.

use dem::prelude::*;
use dem_core::NO_BODY;
use dem_io::VtkSeries;

fn main() {
    let (r, side, height) = (0.01, 0.1, 0.3);
    let mut mats = MaterialTable::new();
    let glass = Material::new("glass", 2500.0)
        .and_then(|m| m.with_restitution(0.5))
        .and_then(|m| m.with_friction(0.3))
        .expect("valid material");
    let m = mats.add(glass).expect("one material");
    let cfg = WorldConfig::<D3> {
        local_damping: Some(LocalDamping::new(0.7).expect("alpha in [0, 1)")),
        ..WorldConfig::default()
    };
    let mut w = World::<D3, LinearSpringDashpot>::new(LinearSpringDashpot::new(), mats, cfg)
        .expect("valid world");
    let walls = [
        (DVec3::ZERO, DVec3::Z),
        (DVec3::new(0.0, 0.0, height), -DVec3::Z),
        (DVec3::ZERO, DVec3::X),
        (DVec3::new(side, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::new(0.0, side, 0.0), -DVec3::Y),
    ];
    for (p, n) in walls {
        w.add_wall(Wall::new(WallShape::plane(p, n).expect("unit normal"), m))
            .expect("known material");
    }
    for k in 0..20 {
        let (i, j, l) = (k % 3, (k / 3) % 3, k / 9);
        let x = DVec3::new(
            0.025 + 0.025 * i as f64,
            0.025 + 0.025 * j as f64,
            0.05 + 0.03 * l as f64,
        );
        w.add_ball(
            x + DVec3::new(0.002 * (k % 2) as f64, 0.0, 0.0),
            DVec3::ZERO,
            r,
            m,
        )
        .expect("valid ball");
    }
    let out = std::env::temp_dir().join(format!("dem-downstream-{}", std::process::id()));
    let mut series = VtkSeries::new(&out, "drop").expect("output directory");
    let dt = w.dt().expect("stable time step");
    let steps_per_frame = (0.25 / dt) as u64;
    for frame in 0..6 {
        series
            .write_frame(w.time(), &w.particles, &w.walls)
            .expect("VTK frame");
        if frame < 5 {
            w.run(steps_per_frame).expect("the run stays healthy");
        }
    }

    let p = &w.particles;
    let n = p.len() as f64;
    let weight: f64 = p.mass.iter().sum::<f64>() * 9.81;
    let floor = w.walls[0].force;
    let ke = p.kinetic_energy_translational() + p.kinetic_energy_rotational();
    let mean_z = p.position.iter().map(|x| x.z).sum::<f64>() / n;
    let total = w.walls.iter().fold(DVec3::ZERO, |a, wl| a + wl.force);
    println!(
        "t = {:.3} s, {} steps of {dt:.3e} s: floor load {:.6} N vs weight {weight:.6} N, \
         mean height {mean_z:.5} m, kinetic {ke:.3e} J",
        w.time(),
        w.steps(),
        -floor.z
    );
    let mut failures = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            failures.push(what);
        }
    };
    check(
        (-total.z - weight).abs() < 0.01 * weight,
        format!("walls carry {} N vertically, weight {weight} N", -total.z),
    );
    check(
        total.x.abs().max(total.y.abs()) < 0.01 * weight,
        format!("net horizontal wall load {total}"),
    );
    check(
        -floor.z > 0.5 * weight,
        format!("floor carries {} N of {weight} N", -floor.z),
    );
    check(
        ke < 1e-6 * weight * r,
        format!("not settled: kinetic energy {ke} J"),
    );
    check(
        mean_z > 0.99 * r && mean_z < 3.0 * r,
        format!("mean height {mean_z} m"),
    );
    let inside = p.position.iter().all(|x| {
        x.is_finite()
            && (0.0..side).contains(&x.x)
            && (0.0..side).contains(&x.y)
            && (0.0..height).contains(&x.z)
    });
    check(inside, "a ball left the box or went non-finite".into());
    check(
        p.body.iter().all(|&b| b == NO_BODY),
        "balls are free particles".into(),
    );
    let pvd = std::fs::read_to_string(series.pvd_path()).expect("pvd written");
    check(
        pvd.matches("<DataSet").count() == 6,
        format!("pvd lists {} frames", pvd.matches("<DataSet").count()),
    );
    let _ = std::fs::remove_dir_all(&out);
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("FAILED: {f}");
        }
        std::process::exit(1);
    }
    println!("downstream: 1 passed, 0 failed");
}
