//! Moments of a union of balls: exact where the union decomposes into balls and two-ball
//! lenses, a column quadrature otherwise.

use crate::Moments;
use glam::DVec3;

/// Indices of the balls not contained in another ball (a contained ball adds nothing to the
/// union). Of two identical balls the first is kept.
pub(crate) fn uncovered(c: &[DVec3], r: &[f64]) -> Vec<usize> {
    (0..c.len())
        .filter(|&j| {
            !(0..c.len()).any(|i| {
                i != j && {
                    let d = (c[i] - c[j]).length();
                    d + r[j] <= r[i] && (d + r[j] < r[i] || r[i] > r[j] || i < j)
                }
            })
        })
        .collect()
}

/// True when balls `i` and `j` overlap with positive volume.
fn overlap(c: &[DVec3], r: &[f64], i: usize, j: usize) -> bool {
    (c[i] - c[j]).length() < r[i] + r[j]
}

/// The lens `B_i intersect B_j` of two overlapping balls, neither inside the other: the cap of
/// `B_i` beyond the radical plane plus the cap of `B_j` beyond it. The plane lies at
/// `x = (d^2 + r_i^2 - r_j^2) / (2 d)` from `c_i` along the centre line.
pub(crate) fn lens(c: &[DVec3], r: &[f64], i: usize, j: usize, planar: bool) -> Moments {
    let dv = c[j] - c[i];
    let d = dv.length();
    let u = dv / d;
    let x = (d * d + r[i] * r[i] - r[j] * r[j]) / (2.0 * d);
    Moments::cap(c[i], r[i], u, x, planar) + Moments::cap(c[j], r[j], -u, d - x, planar)
}

/// Whether three balls share a point of positive measure. The balls are the sets
/// `g_k(p) = |p - c_k|^2 - r_k^2 <= 0`; they share a point iff `min_p max_k g_k(p) < 0`. The
/// `g_k` have the same Hessian, so their differences are affine and the minimiser is one of:
/// a centre `c_k` (one `g` active), the projection of `c_k` on a radical plane `g_k = g_l` (two
/// active), or the point of the radical line `g_1 = g_2 = g_3` nearest `c_1` (three active).
/// Every candidate bounds the minimum from above, so the minimum over the candidates is exact.
pub(crate) fn triple_point(c: &[DVec3], r: &[f64], t: [usize; 3]) -> bool {
    let g = |p: DVec3| {
        t.iter()
            .map(|&k| (p - c[k]).length_squared() - r[k] * r[k])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    // radical plane of (k, l): p.n = e with n = c_l - c_k
    let plane = |k: usize, l: usize| {
        let n = c[l] - c[k];
        let e = 0.5 * (c[l].length_squared() - c[k].length_squared() + r[k] * r[k] - r[l] * r[l]);
        (n, e)
    };
    let mut best = f64::INFINITY;
    for &k in &t {
        best = best.min(g(c[k]));
    }
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        let (n, e) = plane(t[a], t[b]);
        for &k in &[t[a], t[b]] {
            let p = c[k] + n * ((e - c[k].dot(n)) / n.length_squared());
            best = best.min(g(p));
        }
    }
    // nearest point to c_1 on the line where both planes (0,1) and (0,2) hold
    let (n1, e1) = plane(t[0], t[1]);
    let (n2, e2) = plane(t[0], t[2]);
    let (g11, g12, g22) = (n1.dot(n1), n1.dot(n2), n2.dot(n2));
    let det = g11 * g22 - g12 * g12;
    if det > 1e-12 * g11 * g22 {
        let p0 = c[t[0]];
        let (b1, b2) = (e1 - p0.dot(n1), e2 - p0.dot(n2));
        let alpha = (b1 * g22 - b2 * g12) / det;
        let beta = (b2 * g11 - b1 * g12) / det;
        best = best.min(g(p0 + n1 * alpha + n2 * beta));
    }
    let scale = t.iter().map(|&k| r[k] * r[k]).fold(0.0, f64::max);
    best < -1e-12 * scale
}

/// Exact moments of the union when no three balls share a point: by inclusion-exclusion,
/// `sum of balls - sum of pairwise lenses`. `None` when some three uncovered balls do share a
/// point (the union then needs [`grid_moments`]).
pub(crate) fn exact_moments(c: &[DVec3], r: &[f64], planar: bool) -> Option<Moments> {
    let keep = uncovered(c, r);
    let n = keep.len();
    for a in 0..n {
        for b in a + 1..n {
            if !overlap(c, r, keep[a], keep[b]) {
                continue;
            }
            for cc in b + 1..n {
                let t = [keep[a], keep[b], keep[cc]];
                if overlap(c, r, t[0], t[2]) && overlap(c, r, t[1], t[2]) && triple_point(c, r, t) {
                    return None;
                }
            }
        }
    }
    let mut m = Moments::default();
    for &k in &keep {
        m = m + Moments::ball(c[k], r[k], planar);
    }
    for a in 0..n {
        for b in a + 1..n {
            if overlap(c, r, keep[a], keep[b]) {
                m = m - lens(c, r, keep[a], keep[b], planar);
            }
        }
    }
    Some(m)
}

/// Moments of the union by column quadrature on a `cells x cells` grid (3D: over x-y; 2D:
/// `cells` strips over x) of the bounding box. Along each column (z in 3D, y in 2D) the union
/// is a set of intervals, merged and integrated exactly (`integral 1, z, z^2 dz`); the columns
/// are summed by the midpoint rule. The integrand is continuous, with square-root edges at the
/// silhouette, so the error falls as about `cells^-1.5` to `cells^-2` (see the tests).
pub(crate) fn grid_moments(c: &[DVec3], r: &[f64], planar: bool, cells: usize) -> Moments {
    let lo = c
        .iter()
        .zip(r)
        .fold(DVec3::splat(f64::INFINITY), |m, (c, r)| m.min(*c - *r));
    let hi = c
        .iter()
        .zip(r)
        .fold(DVec3::splat(f64::NEG_INFINITY), |m, (c, r)| m.max(*c + *r));
    let nx = cells.max(1);
    let ny = if planar { 1 } else { nx };
    let hx = (hi.x - lo.x) / nx as f64;
    let hy = if planar {
        1.0
    } else {
        (hi.y - lo.y) / ny as f64
    };
    let w = hx * hy;
    let mut iv: Vec<(f64, f64)> = Vec::with_capacity(c.len());
    let (mut v, mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0, 0.0);
    let (mut xx, mut yy, mut zz, mut xy, mut xz, mut yz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..nx {
        let x = lo.x + (i as f64 + 0.5) * hx;
        for j in 0..ny {
            let y = if planar {
                0.0
            } else {
                lo.y + (j as f64 + 0.5) * hy
            };
            iv.clear();
            for (ck, &rk) in c.iter().zip(r) {
                let rho2 = if planar {
                    (x - ck.x).powi(2)
                } else {
                    (x - ck.x).powi(2) + (y - ck.y).powi(2)
                };
                if rho2 < rk * rk {
                    let h = (rk * rk - rho2).sqrt();
                    let mid = if planar { ck.y } else { ck.z };
                    iv.push((mid - h, mid + h));
                }
            }
            if iv.is_empty() {
                continue;
            }
            iv.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (mut l0, mut l1, mut l2) = (0.0, 0.0, 0.0);
            let (mut a, mut b) = iv[0];
            let mut flush = |a: f64, b: f64| {
                l0 += b - a;
                l1 += 0.5 * (b * b - a * a);
                l2 += (b * b * b - a * a * a) / 3.0;
            };
            for &(s, e) in &iv[1..] {
                if s > b {
                    flush(a, b);
                    (a, b) = (s, e);
                } else {
                    b = b.max(e);
                }
            }
            flush(a, b);
            v += w * l0;
            sx += w * x * l0;
            xx += w * x * x * l0;
            if planar {
                // the column runs along y
                sy += w * l1;
                yy += w * l2;
                xy += w * x * l1;
            } else {
                sy += w * y * l0;
                sz += w * l1;
                yy += w * y * y * l0;
                zz += w * l2;
                xy += w * x * y * l0;
                xz += w * x * l1;
                yz += w * y * l1;
            }
        }
    }
    Moments {
        volume: v,
        first: DVec3::new(sx, sy, sz),
        second: crate::SymMat3 {
            xx,
            yy,
            zz,
            xy,
            xz,
            yz,
        },
    }
}
