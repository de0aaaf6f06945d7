//! Criterion benches of the hot paths on the peer benchmark scene (`shared/peer-bench`):
//! one full step of the 5000-sphere settled bed, and one neighbour-list build of it.
//! Run: `cargo bench -p dem --bench step`. Without the shared bed file the bench builds a
//! lattice bed of the same size and law, so it still runs from a bare clone.

use criterion::{criterion_group, criterion_main, Criterion};
use dem::bench_scene::{read_xyzr, settled_bed_world};
use dem::dem_broadphase::NeighborList;
use dem::dem_core::{DVec3, D3};
use std::path::Path;

fn bed() -> (Vec<(DVec3, f64)>, f64, f64) {
    for dir in ["../shared/peer-bench", "../../shared/peer-bench"] {
        let p = Path::new(dir).join("bed_5000.xyzr");
        if let Ok(b) = read_xyzr(&p) {
            return (b, 0.110, 0.044);
        }
    }
    // fallback: a simple-cubic lattice, 27 x 11 x 17 spheres of 2 mm radius, touching
    let mut b = Vec::new();
    for k in 0..17 {
        for j in 0..11 {
            for i in 0..27 {
                let x = DVec3::new(
                    0.002 + 0.004 * i as f64,
                    0.002 + 0.004 * j as f64,
                    0.002 + 0.004 * k as f64,
                );
                b.push((x, 0.002));
            }
        }
    }
    (b, 0.108, 0.044)
}

fn step(c: &mut Criterion) {
    let (b, lx, ly) = bed();
    let mut w = settled_bed_world(&b, lx, ly).expect("bench scene");
    w.run(200).expect("warm-up");
    c.bench_function("settled_bed_5000_step", |bench| {
        bench.iter(|| w.step().expect("step"))
    });
    let pos: Vec<DVec3> = w.particles.position.clone();
    let rad = w.particles.radius.clone();
    let mut nl = NeighborList::<D3>::new(0.0008).unwrap();
    c.bench_function("settled_bed_5000_neighbor_build", |bench| {
        bench.iter(|| nl.build(&pos, &rad, pos.len(), &[]))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = step
}
criterion_main!(benches);
