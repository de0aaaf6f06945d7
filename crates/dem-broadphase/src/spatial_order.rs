//! A cell-ordered permutation of the particles (slabs or Morton / Z-order), for reordering
//! storage.

use crate::grid::Aabb;
use crate::BroadphaseError;
use dem_core::{check_positive, Dim, VecOps};
use rayon::prelude::*;

/// Spreads the low 21 bits of `v` three apart (3D Morton).
#[inline]
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Spreads the low 32 bits of `v` two apart (2D Morton).
#[inline]
fn spread2(v: u64) -> u64 {
    let mut x = v & 0xffff_ffff;
    x = (x | x << 16) & 0x0000_ffff_0000_ffff;
    x = (x | x << 8) & 0x00ff_00ff_00ff_00ff;
    x = (x | x << 4) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | x << 2) & 0x3333_3333_3333_3333;
    x = (x | x << 1) & 0x5555_5555_5555_5555;
    x
}

/// The order in which [`spatial_order`] lists the cells of its grid.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum CellOrder {
    /// Lexicographic order of the cells, the bounding box's longest axis slowest and its
    /// shortest fastest (ties: the lower axis slower): the particles come in slabs across the
    /// longest axis, and within a slab in rows. This is the order of LAMMPS's `atom_modify sort`
    /// bins, with the axes ranked by extent. A particle's neighbours of higher index are then in
    /// its own row, the next rows and the next slab, so the force loop's reads of them advance
    /// through memory as a few steady streams, and the cut between two threads' blocks is a
    /// plane across the longest axis, the smallest cross-section. The default: on the peer
    /// bench's beds it ran 1.01-1.07 times as fast as [`CellOrder::Morton`] on one thread and
    /// 1.08-1.15 times on two (BENCHMARKS.md, "Session 24").
    #[default]
    Slabs,
    /// Morton (Z-order) of the cells: recursively by octants (quadrants in 2D).
    Morton,
}

/// A permutation `perm` of `0..positions.len()` that lists the particles in `order` of the
/// cells of width `cell_size` (m) over their bounding box: `perm[new] = old`. Particles in one
/// cell keep their relative order; particles with a non-finite position go last. Storing
/// particles in this order makes neighbours close in memory, which speeds up the neighbour
/// search and the force loop (a cell size near the largest diameter plus the skin is a good
/// choice). When the box spans more than 2^21 (3D) or 2^31 (2D) cells per axis, cells are
/// widened to fit.
///
/// # Errors
/// If `cell_size` is not finite and > 0.
pub fn spatial_order<D: Dim>(
    positions: &[D::Vector],
    cell_size: f64,
    order: CellOrder,
) -> Result<Vec<u32>, BroadphaseError> {
    check_positive("cell_size", cell_size)?;
    assert!(
        positions.len() < u32::MAX as usize,
        "too many particles for u32 indices"
    );
    let bb = positions
        .par_iter()
        .with_min_len(4096)
        .fold(
            || Aabb::EMPTY,
            |mut b, &x| {
                if x.is_finite_vec() {
                    b.grow(x);
                }
                b
            },
        )
        .reduce(|| Aabb::EMPTY, Aabb::union);
    // 2D: 31 bits, so that no finite particle's code is u64::MAX, the non-finite ones' key
    let bits = if D::N == 3 { 21 } else { 31 };
    let max_c = ((1u64 << bits) - 1) as f64;
    let mut cell = cell_size;
    if !bb.is_empty() {
        for k in 0..D::N {
            cell = cell.max((bb.max[k] - bb.min[k]) / max_c);
        }
    }
    let inv = 1.0 / cell;
    // cell counts per axis (at most 2^21 in 3D, 2^31 in 2D, so their product is below u64::MAX),
    // and the axes from slowest to fastest for the slabs
    let mut axes: Vec<(u64, usize)> = (0..D::N)
        .map(|k| {
            let span = if bb.is_empty() {
                0.0
            } else {
                bb.max[k] - bb.min[k]
            };
            ((span * inv).floor().clamp(0.0, max_c) as u64 + 1, k)
        })
        .collect();
    axes.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut keyed: Vec<(u64, u32)> = positions
        .par_iter()
        .enumerate()
        .with_min_len(4096)
        .map(|(i, &x)| {
            if !x.is_finite_vec() {
                return (u64::MAX, i as u32);
            }
            let c = |k: usize| ((x.get(k) - bb.min[k]) * inv).floor().clamp(0.0, max_c) as u64;
            let code = match order {
                CellOrder::Slabs => axes
                    .iter()
                    .fold(0u64, |code, &(n, k)| code * n + c(k).min(n - 1)),
                CellOrder::Morton => (0..D::N).fold(0u64, |code, k| {
                    code | if D::N == 3 {
                        spread3(c(k)) << k
                    } else {
                        spread2(c(k)) << k
                    }
                }),
            };
            (code, i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    Ok(keyed.into_iter().map(|(_, i)| i).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{DVec2, DVec3, D2, D3};

    #[test]
    fn morton_spreads() {
        assert_eq!(spread3(0b111), 0b1001001);
        assert_eq!(spread2(0b111), 0b10101);
        assert_eq!(spread3(0x1f_ffff).count_ones(), 21);
        assert_eq!(spread2(0xffff_ffff).count_ones(), 32);
    }

    #[test]
    fn z_order_of_four_cells_2d() {
        let x = [
            DVec2::new(1.5, 1.5),
            DVec2::new(0.5, 0.5),
            DVec2::new(0.5, 1.5),
            DVec2::new(1.5, 0.5),
        ];
        assert_eq!(
            spatial_order::<D2>(&x, 1.0, CellOrder::Morton).unwrap(),
            vec![1, 3, 2, 0]
        );
    }

    #[test]
    fn slabs_run_across_the_longest_axis_then_rows() {
        // a box 10 x 3 x 5 cells: x slowest, then z, then y fastest; cell width 1
        let mut x: Vec<DVec3> = (0..600u64)
            .map(|i| {
                let h =
                    |s: u64| ((i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> s) % 1000) as f64 / 1000.0;
                DVec3::new(10.0 * h(3), 3.0 * h(23), 5.0 * h(43))
            })
            .collect();
        x[0] = DVec3::ZERO;
        x[1] = DVec3::new(9.999, 2.999, 4.999);
        x[2] = DVec3::new(f64::INFINITY, 0.0, 0.0);
        let perm = spatial_order::<D3>(&x, 1.0, CellOrder::Slabs).unwrap();
        assert_eq!(*perm.last().unwrap(), 2);
        let key = |p: DVec3| (p.x.floor() as i64, p.z.floor() as i64, p.y.floor() as i64);
        for w in perm[..perm.len() - 1].windows(2) {
            let (a, b) = (x[w[0] as usize], x[w[1] as usize]);
            assert!(key(a) <= key(b), "{a:?} before {b:?}");
            if key(a) == key(b) {
                assert!(w[0] < w[1], "a cell's particles keep their order");
            }
        }
    }

    #[test]
    fn is_a_permutation_even_with_nan_and_far_points() {
        let mut x: Vec<DVec3> = (0..1000)
            .map(|i| {
                let t = i as f64;
                DVec3::new((t * 1.3).sin(), (t * 0.7).cos(), (t * 0.1).sin()) * 0.1
            })
            .collect();
        x[17] = DVec3::new(f64::NAN, 0.0, 0.0);
        x[500] = DVec3::new(1e9, -1e9, 0.0);
        for order in [CellOrder::Slabs, CellOrder::Morton] {
            let perm = spatial_order::<D3>(&x, 0.004, order).unwrap();
            assert_eq!(*perm.last().unwrap(), 17);
            let mut seen = perm.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..1000).collect::<Vec<u32>>());
            assert!(spatial_order::<D3>(&x, 0.0, order).is_err());
            assert!(spatial_order::<D3>(&[], 1.0, order).unwrap().is_empty());
        }
    }
}
