//! Criterion benches of the hot paths on the peer benchmark scene (`shared/peer-bench`):
//! one full step of the 5000-sphere settled bed, a `run` of 20 steps on one and on two threads
//! (the second with the spinning team of the step loop), the kick-drift pass alone, one
//! neighbour-list build of the bed, the contact store's sync after a rebuild (every history
//! carried), and the contact-force kernel (the bench law on every touching pair of the bed,
//! with history).
//! Run: `cargo bench -p dem --bench step`. Without the shared bed file the bench builds a
//! lattice bed of the same size and law, so it still runs from a bare clone.

use criterion::{criterion_group, criterion_main, Criterion};
use dem::bench_scene::{read_xyzr, settled_bed_world};
use dem::dem_broadphase::{ContactStore, NeighborList};
use dem::dem_contact::{
    ContactInput, ContactLaw, DashpotSpec, LinearHistory, LinearParams, LinearSpringDashpot,
};
use dem::dem_core::{DVec3, D3};
use dem::dem_integrator::VelocityVerlet;
use std::hint::black_box;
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
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        c.bench_function(
            &format!("settled_bed_5000_run20_{threads}_threads"),
            |bench| bench.iter(|| pool.install(|| w.run(20)).expect("run")),
        );
    }
    // the kick-drift pass alone (no orientation, as the bench scene), with the displacement test
    let reference = w.particles.position.clone();
    let mut kd = w.particles.clone();
    c.bench_function("settled_bed_5000_kick_drift", |bench| {
        bench.iter(|| {
            VelocityVerlet::kick_drift_moved(&mut kd, 0.0, 0.0, 0.0, Some(&reference), 1.0, false)
        })
    });
    let pos: Vec<DVec3> = w.particles.position.clone();
    let rad = w.particles.radius.clone();
    let mut nl = NeighborList::<D3>::new(0.0008).unwrap();
    c.bench_function("settled_bed_5000_neighbor_build", |bench| {
        bench.iter(|| nl.build(&pos, &rad, pos.len(), &[]))
    });
    // the contact store's sync after a rebuild: every pair already known (the steady state of a
    // settled bed), with the ids of the bed's particles, so each sync carries every history
    let ids = w.particles.id.clone();
    let mut store = ContactStore::<LinearHistory<D3>>::new();
    store.sync(nl.pairs(), &ids);
    c.bench_function(
        &format!(
            "settled_bed_5000_contact_store_sync_{}_pairs",
            nl.pairs().len()
        ),
        |bench| bench.iter(|| store.sync(nl.pairs(), &ids)),
    );
    // the contact law alone on the touching pairs of the settled bed (normal, overlap and
    // relative velocity as the step computes them), histories carried between iterations
    let p = &w.particles;
    let inputs: Vec<ContactInput<D3>> = nl
        .pairs()
        .iter()
        .filter_map(|&[a, b]| {
            let (a, b) = (a as usize, b as usize);
            let d = p.position[b] - p.position[a];
            let dist = d.length();
            let overlap = p.radius[a] + p.radius[b] - dist;
            (overlap > 0.0).then(|| {
                let n = d / dist;
                let la = n * (p.radius[a] - 0.5 * overlap);
                let lb = -n * (p.radius[b] - 0.5 * overlap);
                ContactInput {
                    normal: n,
                    overlap,
                    relative_velocity: p.velocity[a] + p.omega[a].cross(la)
                        - p.velocity[b]
                        - p.omega[b].cross(lb),
                    relative_omega: p.omega[a] - p.omega[b],
                    effective_mass: 1.0 / (p.inv_mass[a] + p.inv_mass[b]),
                    effective_radius: p.radius[a] * p.radius[b] / (p.radius[a] + p.radius[b]),
                    dt: dem::bench_scene::BENCH_DT,
                }
            })
        })
        .collect();
    let law = LinearSpringDashpot::new();
    let prm = LinearParams::direct(
        dem::bench_scene::BENCH_KN,
        dem::bench_scene::BENCH_KT,
        dem::bench_scene::BENCH_MU,
        DashpotSpec::MassProportional {
            gamma_n: dem::bench_scene::BENCH_GAMMA_N,
            gamma_t: dem::bench_scene::BENCH_GAMMA_T,
        },
    )
    .expect("bench law");
    let mut hist = vec![LinearHistory::<D3>::default(); inputs.len()];
    c.bench_function(
        &format!("settled_bed_5000_contact_law_{}_contacts", inputs.len()),
        |bench| {
            bench.iter(|| {
                let mut f = DVec3::ZERO;
                for (x, h) in inputs.iter().zip(hist.iter_mut()) {
                    f += ContactLaw::<D3>::compute(&law, &prm, x, h).force;
                }
                black_box(f)
            })
        },
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = step
}
criterion_main!(benches);
