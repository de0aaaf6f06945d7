//! Shared helpers of the integration tests: a tiny deterministic RNG, scene generators and the
//! O(n^2) oracle.
#![allow(dead_code)]

use dem_core::{Dim, VecOps, NO_BODY};

/// SplitMix64: deterministic, seedable, good enough for test scenes.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    pub fn vector<D: Dim>(&mut self, half: f64) -> D::Vector {
        D::vector(
            self.range(-half, half),
            self.range(-half, half),
            self.range(-half, half),
        )
    }
}

/// A test scene: positions (m), radii (m), local count, body ids.
pub struct Scene<D: Dim> {
    pub x: Vec<D::Vector>,
    pub r: Vec<f64>,
    pub n_local: usize,
    pub body: Vec<u32>,
}

/// `n` particles with radii `r_min * ratio^u`, either uniform in a box holding a loose packing,
/// or in a few tight clusters; a random ghost tail and random clump ids.
pub fn scene<D: Dim>(
    seed: u64,
    n: usize,
    ratio: f64,
    clustered: bool,
    ghost_frac: f64,
    clump_frac: f64,
) -> Scene<D> {
    let mut rng = Rng(seed);
    let r_min = 1e-3;
    let r: Vec<f64> = (0..n).map(|_| r_min * ratio.powf(rng.f64())).collect();
    let mean_vol: f64 = r
        .iter()
        .map(|&ri| (2.0 * ri).powi(D::N as i32))
        .sum::<f64>();
    // a box of about 3x the solid volume: plenty of contacts and plenty of gaps
    let half = 0.5 * (3.0 * mean_vol).powf(1.0 / D::N as f64);
    let centres: Vec<D::Vector> = (0..4).map(|_| rng.vector::<D>(half)).collect();
    let x: Vec<D::Vector> = (0..n)
        .map(|_| {
            if clustered {
                let c = centres[rng.below(4) as usize];
                c + rng.vector::<D>(0.3 * half)
            } else {
                rng.vector::<D>(half)
            }
        })
        .collect();
    let n_local = n - ((n as f64) * ghost_frac) as usize;
    let body = (0..n)
        .map(|_| {
            if rng.f64() < clump_frac {
                rng.below(5) as u32
            } else {
                NO_BODY
            }
        })
        .collect();
    Scene {
        x,
        r,
        n_local,
        body,
    }
}

/// Every pair the list must hold, by brute force, with the documented criterion.
pub fn oracle<D: Dim>(
    x: &[D::Vector],
    r: &[f64],
    n_local: usize,
    body: &[u32],
    skin: f64,
) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for i in 0..n_local.min(x.len()) {
        for j in i + 1..x.len() {
            if !body.is_empty() && body[i] != NO_BODY && body[i] == body[j] {
                continue;
            }
            let cut = r[i] + r[j] + skin;
            if (x[i] - x[j]).length_squared() < cut * cut {
                out.push([i as u32, j as u32]);
            }
        }
    }
    out
}
