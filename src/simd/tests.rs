//! The 4-lane kernel against the scalar kernel, bit for bit, on random pair batches.
//!
//! Reference: the scalar code itself ([`crate::kernels::eval_pair`] and the scalar block loop
//! [`crate::fused::block_pairs`]). Tolerance: none; every force, torque, history and overlap
//! note must have the same bits.

#![allow(clippy::needless_range_loop)] // lanes index several parallel arrays

use super::*;
use crate::fused::block_pairs as scalar_block;
use crate::kernels::{eval_pair, PairView};
use dem_contact::{CoulombCap, DashpotSpec};
use dem_core::{Material, MaterialId};
use dem_walls::Wall;
use proptest::prelude::*;

/// A small linear congruential generator: the scene is a function of the proptest seed.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
    fn vec(&mut self, s: f64) -> DVec3 {
        DVec3::new(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }
}

/// Spheres of 0.5-1.5 mm in a 4 mm cube (many touch), some at rest, some spinning, some fixed
/// (inverse mass 0), some at the same centre as another (distance 0).
fn particles(r: &mut Lcg, n: usize) -> ParticleSet<D3> {
    let mat = Material::new("m", 2500.0).unwrap();
    let mut p = ParticleSet::<D3>::new();
    for i in 0..n {
        let x = if i > 0 && r.unit() < 0.05 {
            p.position[r.below(i)]
        } else {
            r.vec(2e-3)
        };
        let v = if r.unit() < 0.2 {
            DVec3::ZERO
        } else {
            r.vec(1.0)
        };
        let k = p
            .add_ball(x, v, r.range(5e-4, 1.5e-3), &mat, MaterialId(0))
            .unwrap();
        if r.unit() < 0.7 {
            p.omega[k] = r.vec(300.0);
        }
        if r.unit() < 0.1 {
            p.inv_mass[k] = 0.0;
        }
    }
    p
}

/// Random linear parameters: every dashpot kind, tension on or off, both cap modes, friction 0.
fn params(r: &mut Lcg) -> LinearParams {
    let dash = match r.below(5) {
        0 => DashpotSpec::None,
        1 => DashpotSpec::MassProportional {
            gamma_n: r.range(0.0, 1e4),
            gamma_t: r.range(0.0, 1e4),
        },
        2 => DashpotSpec::Ratio {
            normal: r.range(0.0, 1.0),
            shear: if r.unit() < 0.3 {
                0.0
            } else {
                r.range(0.0, 1.0)
            },
        },
        3 => DashpotSpec::Ratio {
            normal: 0.0,
            shear: r.range(0.0, 1.0),
        },
        _ => DashpotSpec::Restitution(r.range(0.05, 1.0)),
    };
    let mu = if r.unit() < 0.15 {
        0.0
    } else {
        r.range(0.0, 1.0)
    };
    let cap = if r.unit() < 0.5 {
        CoulombCap::Total
    } else {
        CoulombCap::Elastic
    };
    LinearParams::direct(r.range(1e3, 1e6), r.range(1e2, 1e6), mu, dash)
        .unwrap()
        .with_tension(r.unit() < 0.3)
        .with_cap(cap)
}

/// Stored springs: zero, small (sticking), large (sliding), or along the pair's normal (no
/// tangential direction left).
fn history(r: &mut Lcg, p: &ParticleSet<D3>, [a, b]: [u32; 2]) -> LinearHistory<D3> {
    let d = p.position[b as usize] - p.position[a as usize];
    let shear_force = match r.below(5) {
        0 => DVec3::ZERO,
        1 => r.vec(1e-3),
        2 => r.vec(10.0),
        3 if d != DVec3::ZERO => d.normalize() * r.range(-1.0, 1.0),
        _ => r.vec(0.3),
    };
    LinearHistory { shear_force }
}

/// The generator of `seed` and the `n` particles and the parameter set it draws first (in that
/// order), as every random scene below starts.
fn scene(seed: u64, n: usize) -> (Lcg, ParticleSet<D3>, [LinearParams; 1]) {
    let mut r = Lcg(seed);
    let p = particles(&mut r, n);
    let prm = [params(&mut r)];
    (r, p, prm)
}

/// `m` random pairs of distinct particles below `n`, sorted by owner.
fn pairs(r: &mut Lcg, n: usize, m: usize) -> Vec<[u32; 2]> {
    let mut v: Vec<[u32; 2]> = (0..m)
        .map(|_| {
            let a = r.below(n);
            let b = (a + 1 + r.below(n - 1)) % n;
            [a as u32, b as u32]
        })
        .collect();
    v.sort_by_key(|p| p[0].min(p[1]));
    v
}

fn ctx<'a>(
    law: &'a LinearSpringDashpot,
    prm: &'a [LinearParams],
    p: &'a ParticleSet<D3>,
    dt: f64,
    limit: f64,
) -> PairCtx<'a, D3, LinearSpringDashpot> {
    PairCtx {
        law,
        params: prm,
        n_materials: 1,
        p,
        dt,
        overlap_limit: limit,
    }
}

fn bits(v: DVec3) -> [u64; 3] {
    v.to_array().map(f64::to_bits)
}

fn stat_bits(s: &ContactStats) -> (usize, u64, usize, u64) {
    (
        s.touching,
        s.worst_ratio.to_bits(),
        s.worst_index,
        s.worst_overlap.to_bits(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Lanes of any four pairs (apart, touching, fixed, at distance 0, padded) against
    /// `eval_pair` one pair at a time.
    #[test]
    fn lanes_match_eval_pair(seed in any::<u64>(), n in 2usize..16, dt in 1e-7f64..1e-4) {
        let (mut r, p, prm) = scene(seed, n);
        let law = LinearSpringDashpot::new();
        let c = ctx(&law, &prm, &p, dt, r.range(0.01, 1.0));
        // every instruction set the CPU has (none: nothing to compare)
        let kernels: Vec<LinearD3> = Isa::available()
            .into_iter()
            .map(|isa| LinearD3::with_isa(&c, isa).expect("a kernel for this scene"))
            .collect();
        let view = PairView::new(&c);
        for _ in 0..8 {
            let ab = pairs(&mut r, n, 4);
            let h0: Vec<LinearHistory<D3>> = ab.iter().map(|&q| history(&mut r, &p, q)).collect();
            for kern in &kernels {
            let lanes = kern.eval(
                &ab.map_lanes(|q| q[0] as usize),
                &ab.map_lanes(|q| q[1] as usize),
                &[h0[0].shear_force, h0[1].shear_force, h0[2].shear_force, h0[3].shear_force],
            );
            for l in 0..4 {
                let mut h = h0[l];
                let mut st = ContactStats::default();
                let (a, b) = (ab[l][0] as usize, ab[l][1] as usize);
                let pf = eval_pair::<D3, _, false>(&c, &view, 7, a, b, &mut h, &mut st);
                let v = |x: &[[f64; 4]; 3]| DVec3::new(x[0][l], x[1][l], x[2][l]);
                prop_assert_eq!(bits(h.shear_force), bits(v(&lanes.history)), "history, lane {}", l);
                prop_assert_eq!(pf.is_some(), (lanes.contributes >> l) & 1 == 1, "lane {}", l);
                if let Some(pf) = pf {
                    prop_assert_eq!(bits(pf.force), bits(v(&lanes.force)), "force, lane {}", l);
                    prop_assert_eq!(bits(pf.torque_a), bits(v(&lanes.torque_a)), "lane {}", l);
                    prop_assert_eq!(bits(pf.torque_b), bits(v(&lanes.torque_b)), "lane {}", l);
                }
                prop_assert_eq!(st.worst_index == 7, (lanes.note >> l) & 1 == 1, "note, lane {}", l);
            }
            }
        }
    }

    /// A whole block (pair counts not multiples of 4, cross pairs among them) through the
    /// queued 4-lane loop against the scalar block loop: forces, torques, histories, stats.
    /// Up to 240 pairs; blocks of several batches ([`BATCH`]) of touching pairs are in
    /// `blocks_of_several_batches_match_the_scalar_block`.
    #[test]
    fn block_matches_scalar_block(
        seed in any::<u64>(),
        n in 2usize..40,
        m in 0usize..240,
        dt in 1e-7f64..1e-4,
    ) {
        let (s, vs) = both_blocks(seed, n, m, dt, None);
        for v in &vs {
            same_block(&s, v)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Pass 1's cross pairs through the 4-lane kernel ([`run_cross`]) against the scalar loop
    /// of `fused_forces` (`eval_pair(..).unwrap_or_default()` in order): every output, history
    /// and stat bit for bit. The cross pairs are a random ascending subset of a pair range
    /// `k0..` (so any count, including fewer than four and none).
    #[test]
    fn cross_pairs_match_the_scalar_loop(
        seed in any::<u64>(),
        n in 2usize..40,
        m in 1usize..120,
        dt in 1e-7f64..1e-4,
    ) {
        let (mut r, p, prm) = scene(seed, n);
        let law = LinearSpringDashpot::new();
        let c = ctx(&law, &prm, &p, dt, r.range(0.01, 1.0));
        let all = pairs(&mut r, n, m);
        let k0 = r.below(m);
        let ks: Vec<u32> = (k0..m).filter(|_| r.unit() < 0.6).map(|k| k as u32).collect();
        let h0: Vec<LinearHistory<D3>> =
            all[k0..].iter().map(|&q| history(&mut r, &p, q)).collect();
        let view = PairView::new(&c);
        let mut hs = h0.clone();
        let mut ss = ContactStats::default();
        let want: Vec<PairForce<D3>> = ks
            .iter()
            .map(|&k| {
                let [i, j] = all[k as usize];
                eval_pair::<D3, _, false>(&c, &view, k as usize, i as usize, j as usize,
                    &mut hs[k as usize - k0], &mut ss)
                .unwrap_or_default()
            })
            .collect();
        for isa in Isa::available() {
            let kern = LinearD3::with_isa(&c, isa).expect("a kernel for this scene");
            let mut hv = h0.clone();
            let mut sv = ContactStats::default();
            let mut out = vec![PairForce::<D3>::default(); ks.len()];
            run_cross(&kern, &all, &ks, k0, &mut hv, &mut out, &mut sv);
            for (q, (w, o)) in want.iter().zip(&out).enumerate() {
                prop_assert_eq!(bits(w.force), bits(o.force), "force of cross pair {}", q);
                prop_assert_eq!(bits(w.torque_a), bits(o.torque_a), "torque_a {}", q);
                prop_assert_eq!(bits(w.torque_b), bits(o.torque_b), "torque_b {}", q);
            }
            for (q, (w, v)) in hs.iter().zip(&hv).enumerate() {
                prop_assert_eq!(bits(w.shear_force), bits(v.shear_force), "history {}", q);
            }
            prop_assert_eq!(stat_bits(&ss), stat_bits(&sv), "{:?}", isa);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// A plane wall's candidates through the 4-lane wall kernel ([`run_plane_wall`]) against
    /// the scalar `wall_forces` without the ledger: every force, torque, contact point, touching
    /// flag and history, and the stats, bit for bit. The plane has a random point, direction
    /// and velocity and cuts through the particles (some apart, some overlapping deeply, some
    /// fixed); the candidates are a random selection, in any order, of any count.
    #[test]
    fn plane_wall_matches_wall_forces(
        seed in any::<u64>(),
        n in 1usize..40,
        m in 0usize..60,
        dt in 1e-7f64..1e-4,
    ) {
        let (mut r, p, prm) = scene(seed, n);
        let law = LinearSpringDashpot::new();
        let c = ctx(&law, &prm, &p, dt, r.range(0.01, 1.0));
        let mut normal = r.vec(1.0);
        if normal.length() < 1e-3 {
            normal = DVec3::Z;
        }
        let shape = dem_walls::WallShape::plane(r.vec(1e-3), normal).unwrap();
        let mut wall = Wall::new(shape, MaterialId(0));
        if r.unit() < 0.5 {
            wall.velocity = r.vec(0.5);
        }
        let mut wc = crate::kernels::WallContacts::<LinearHistory<D3>>::default();
        for _ in 0..m {
            let i = r.below(n);
            wc.particles.push(i as u32);
            let h = match r.below(3) {
                0 => DVec3::ZERO,
                1 => r.vec(1e-3),
                _ => r.vec(10.0),
            };
            wc.history.push(LinearHistory { shear_force: h });
        }
        let mut want_wc = wc.clone();
        let mut want = Vec::new();
        let mut ss = ContactStats::default();
        crate::kernels::wall_forces::<D3, _, false>(
            &law, &prm, &wall, &mut want_wc, &p, dt, &mut want, &mut ss,
        );
        for isa in Isa::available() {
            let kern = LinearD3::with_isa(&c, isa).expect("a kernel for this scene");
            let mut vc = wc.clone();
            let mut out = Vec::new();
            let mut sv = ContactStats::default();
            prop_assert!(run_plane_wall::<D3, LinearSpringDashpot>(
                &kern, &prm, &wall, &mut vc, &mut out, &mut sv
            ));
            prop_assert_eq!(out.len(), want.len());
            for (q, (w, o)) in want.iter().zip(&out).enumerate() {
                prop_assert_eq!(w.touching, o.touching, "touching, candidate {}", q);
                prop_assert_eq!(bits(w.force), bits(o.force), "force, candidate {}", q);
                prop_assert_eq!(bits(w.torque), bits(o.torque), "torque, candidate {}", q);
                prop_assert_eq!(bits(w.point), bits(o.point), "point, candidate {}", q);
            }
            for (q, (w, v)) in want_wc.history.iter().zip(&vc.history).enumerate() {
                prop_assert_eq!(bits(w.shear_force), bits(v.shear_force), "history {}", q);
            }
            prop_assert_eq!(stat_bits(&ss), stat_bits(&sv), "{:?}", isa);
        }
    }
}

/// What a block loop leaves: the histories, forces, torques and stats.
type BlockOut = (Vec<LinearHistory<D3>>, Vec<DVec3>, Vec<DVec3>, ContactStats);

/// The block of a random scene of `n` particles and `m` pairs (seeded by `seed`) through the
/// scalar block loop and the 4-lane one of every instruction set the CPU has (none: an empty
/// list); `phi` the block's end (random when `None`: pairs reaching past it are cross pairs).
fn both_blocks(
    seed: u64,
    n: usize,
    m: usize,
    dt: f64,
    phi: Option<usize>,
) -> (BlockOut, Vec<BlockOut>) {
    let (mut r, p, prm) = scene(seed, n);
    let law = LinearSpringDashpot::new();
    let c = ctx(&law, &prm, &p, dt, r.range(0.01, 1.0));
    let kernels: Vec<LinearD3> = Isa::available()
        .into_iter()
        .map(|isa| LinearD3::with_isa(&c, isa).expect("a kernel for this scene"))
        .collect();
    // the block holds particles 0..phi; pairs reaching past phi are cross pairs
    let phi = phi.unwrap_or_else(|| if r.unit() < 0.5 { n } else { 1 + r.below(n) });
    let pl: Vec<[u32; 2]> = pairs(&mut r, n, m)
        .into_iter()
        .filter(|q| (q[0].min(q[1]) as usize) < phi)
        .collect();
    let h0: Vec<LinearHistory<D3>> = pl.iter().map(|&q| history(&mut r, &p, q)).collect();
    let n_cross = pl.iter().filter(|q| q[0].max(q[1]) as usize >= phi).count();
    let cross: Vec<PairForce<D3>> = (0..n_cross)
        .map(|_| PairForce {
            force: r.vec(1.0),
            torque_a: r.vec(1e-3),
            torque_b: r.vec(1e-3),
        })
        .collect();
    let start_f: Vec<DVec3> = (0..phi).map(|_| r.vec(1e-2)).collect();
    let run = |simd: Option<&LinearD3>| {
        let mut h = h0.clone();
        let mut f = start_f.clone();
        let mut t = vec![DVec3::ZERO; phi];
        let mut st = ContactStats::default();
        let blk = Block {
            pairs: &pl,
            k_lo: 3,
            p0: 0,
            phi,
            history: &mut h,
            cross: &cross,
            force: &mut f,
            torque: &mut t,
        };
        match simd {
            Some(kern) => {
                run_block(kern, blk, &mut st);
            }
            None => scalar_block(&c, blk, &mut st),
        };
        (h, f, t, st)
    };
    (run(None), kernels.iter().map(|k| run(Some(k))).collect())
}

/// Every history, force and torque and the stats of `s` and `v` have the same bits.
fn same_block(s: &BlockOut, v: &BlockOut) -> Result<(), TestCaseError> {
    let ((hs, fs, ts, ss), (hv, fv, tv, sv)) = (s, v);
    prop_assert_eq!(hs.len(), hv.len());
    for k in 0..hs.len() {
        prop_assert_eq!(
            bits(hs[k].shear_force),
            bits(hv[k].shear_force),
            "history {}",
            k
        );
    }
    for i in 0..fs.len() {
        prop_assert_eq!(bits(fs[i]), bits(fv[i]), "force {}", i);
        prop_assert_eq!(bits(ts[i]), bits(tv[i]), "torque {}", i);
    }
    prop_assert_eq!(stat_bits(ss), stat_bits(sv));
    Ok(())
}

/// Blocks with several batches ([`BATCH`]) of touching pairs, with and without cross pairs
/// between them, against the scalar block loop bit for bit; the seeds are fixed and the test
/// fails unless most of them queue more than two batches (so that the batched evaluation,
/// the part of the queue kept for the next batch and the last part are all exercised).
#[test]
fn blocks_of_several_batches_match_the_scalar_block() {
    let mut long = 0;
    for seed in 0..60u64 {
        let phi = if seed % 2 == 0 { None } else { Some(40) };
        let (s, vs) = both_blocks(seed, 40, 1200, 1e-5, phi);
        if !has_avx2() {
            return;
        }
        for v in &vs {
            same_block(&s, v).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        }
        long += usize::from(s.3.touching > 2 * BATCH);
    }
    assert!(long >= 40, "{long} of 60 blocks with more than two batches");
}

/// A block of more than [`NTA_PAIRS`] pairs, whose pair and history streams the lane loop
/// fetches ahead (up to the arrays' last elements), against the scalar block loop bit for bit.
#[test]
fn a_block_with_prefetched_streams_matches_the_scalar_block() {
    let m = NTA_PAIRS + 1003;
    let (s, vs) = both_blocks(7, 20_000, m, 1e-5, Some(20_000));
    assert_eq!(s.0.len(), m, "every pair in the block");
    assert!(s.3.touching > 1000, "{} touching", s.3.touching);
    for v in &vs {
        same_block(&s, v).unwrap();
    }
}

/// `[T; 4]` lanes from the first four elements of a slice.
trait MapLanes<T> {
    fn map_lanes<U>(&self, f: impl Fn(&T) -> U) -> [U; 4];
}

impl<T> MapLanes<T> for Vec<T> {
    fn map_lanes<U>(&self, f: impl Fn(&T) -> U) -> [U; 4] {
        [f(&self[0]), f(&self[1]), f(&self[2]), f(&self[3])]
    }
}

/// How the scalar kernel leaves a touching pair's tangential force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tangential {
    /// Below the Coulomb cap.
    Stick,
    /// At the cap (within rounding).
    Slide,
    /// Neither (a zero cap with no tangential force).
    Neither,
}

/// The pair `q` through `eval_pair` (its spring `h` and `st` updated): `None` when it gives no
/// force (apart, or skipped), else how its tangential force stands against the cap.
fn tangential(
    c: &PairCtx<'_, D3, LinearSpringDashpot>,
    view: &PairView<'_, D3, LinearSpringDashpot>,
    prm: &LinearParams,
    q: [u32; 2],
    h: &mut LinearHistory<D3>,
    st: &mut ContactStats,
) -> Option<Tangential> {
    let (a, b) = (q[0] as usize, q[1] as usize);
    let d = c.p.position[b] - c.p.position[a];
    let rs = c.p.radius[a] + c.p.radius[b];
    let pf = eval_pair::<D3, _, false>(c, view, 0, a, b, h, st)?;
    let nrm = d.normalize();
    let f_n = -pf.force.dot(nrm);
    let f_t = (pf.force + nrm * f_n).length();
    let cap = prm.friction
        * match prm.cap {
            CoulombCap::Total => f_n.max(0.0),
            CoulombCap::Elastic => prm.kn * (rs - d.length()),
        };
    Some(if cap > 0.0 && (f_t - cap).abs() <= 1e-9 * cap {
        Tangential::Slide
    } else if f_t < cap {
        Tangential::Stick
    } else {
        Tangential::Neither
    })
}

/// The random scenes reach every branch the property tests are meant to cover: sticking and
/// sliding contacts, a spring emptied by a saturating dashpot, fixed and coincident pairs,
/// overlap notes, pairs apart. Counted over a fixed set of seeds, so a change of the generators
/// that loses a branch fails here instead of silently weakening the property tests.
#[test]
fn scenes_cover_the_branches() {
    let (mut stick, mut slide, mut emptied, mut skipped, mut noted, mut apart) = (0, 0, 0, 0, 0, 0);
    for seed in 0..300u64 {
        let mut r = Lcg(seed);
        let n = 2 + r.below(14);
        let p = particles(&mut r, n);
        let prm = [params(&mut r)];
        let law = LinearSpringDashpot::new();
        let c = ctx(&law, &prm, &p, 1e-5, r.range(0.01, 1.0));
        let view = PairView::new(&c);
        for q in pairs(&mut r, n, 8) {
            let h0 = history(&mut r, &p, q);
            let mut h = h0;
            let mut st = ContactStats::default();
            let (a, b) = (q[0] as usize, q[1] as usize);
            let d = p.position[b] - p.position[a];
            let rs = p.radius[a] + p.radius[b];
            match tangential(&c, &view, &prm[0], q, &mut h, &mut st) {
                Some(t) => {
                    slide += usize::from(t == Tangential::Slide);
                    stick += usize::from(t == Tangential::Stick);
                    if h0.shear_force != DVec3::ZERO && h.shear_force == DVec3::ZERO {
                        emptied += 1;
                    }
                }
                None if d.length_squared() >= rs * rs => apart += 1,
                None => skipped += 1,
            }
            noted += usize::from(st.worst_ratio > 0.0);
        }
    }
    let counts = [stick, slide, emptied, skipped, noted, apart];
    assert!(
        counts.iter().all(|&c| c >= 10),
        "stick {stick} slide {slide} emptied {emptied} skipped {skipped} noted {noted} apart {apart}"
    );
}

/// The groups of four that `lanes_match_eval_pair` draws reach both ways through the lanes'
/// Coulomb test: groups where every lane that contributes sticks (the kernel returns before
/// the slip arithmetic) and groups where a sticking lane sits beside a sliding one (the blends
/// choose per lane). Classified by the scalar kernel over fixed seeds, as
/// `scenes_cover_the_branches` does for single pairs.
#[test]
fn groups_reach_the_all_stick_return_and_the_blends() {
    let (mut all_stick, mut mixed) = (0, 0);
    for seed in 0..300u64 {
        let (mut r, p, prm) = scene(seed, 2 + (seed as usize % 14));
        let law = LinearSpringDashpot::new();
        let c = ctx(&law, &prm, &p, 1e-5, r.range(0.01, 1.0));
        let view = PairView::new(&c);
        let n = p.len();
        for _ in 0..8 {
            let ab = pairs(&mut r, n, 4);
            let (mut sticks, mut slides) = (0, 0);
            for &q in &ab {
                let mut h = history(&mut r, &p, q);
                let mut st = ContactStats::default();
                let t = tangential(&c, &view, &prm[0], q, &mut h, &mut st);
                slides += usize::from(t == Some(Tangential::Slide));
                sticks += usize::from(t == Some(Tangential::Stick));
            }
            all_stick += usize::from(sticks > 0 && slides == 0);
            mixed += usize::from(sticks > 0 && slides > 0);
        }
    }
    assert!(
        all_stick >= 20 && mixed >= 20,
        "all stick {all_stick}, mixed {mixed}"
    );
}
