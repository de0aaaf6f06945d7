//! A cell-ordered (Morton / Z-order) permutation of the particles, for reordering storage.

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

/// A permutation `perm` of `0..positions.len()` that lists the particles in Morton (Z-order) of
/// the cells of width `cell_size` (m) over their bounding box: `perm[new] = old`. Particles in
/// one cell keep their relative order; particles with a non-finite position go last. Storing
/// particles in this order makes neighbours close in memory, which speeds up the neighbour
/// search and the force loop (a cell size near the largest diameter plus the skin is a good
/// choice). When the box spans more than 2^21 (3D) or 2^32 (2D) cells per axis, cells are
/// widened to fit.
///
/// # Errors
/// If `cell_size` is not finite and > 0.
pub fn spatial_order<D: Dim>(
    positions: &[D::Vector],
    cell_size: f64,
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
    let bits = if D::N == 3 { 21 } else { 32 };
    let max_c = ((1u64 << bits) - 1) as f64;
    let mut cell = cell_size;
    if !bb.is_empty() {
        for k in 0..D::N {
            cell = cell.max((bb.max[k] - bb.min[k]) / max_c);
        }
    }
    let inv = 1.0 / cell;
    let mut keyed: Vec<(u64, u32)> = positions
        .par_iter()
        .enumerate()
        .with_min_len(4096)
        .map(|(i, &x)| {
            if !x.is_finite_vec() {
                return (u64::MAX, i as u32);
            }
            let mut code = 0u64;
            for k in 0..D::N {
                let c = ((x.get(k) - bb.min[k]) * inv).floor().clamp(0.0, max_c) as u64;
                code |= if D::N == 3 {
                    spread3(c) << k
                } else {
                    spread2(c) << k
                };
            }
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
        assert_eq!(spatial_order::<D2>(&x, 1.0).unwrap(), vec![1, 3, 2, 0]);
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
        let perm = spatial_order::<D3>(&x, 0.004).unwrap();
        assert_eq!(*perm.last().unwrap(), 17);
        let mut seen = perm.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..1000).collect::<Vec<u32>>());
        assert!(spatial_order::<D3>(&x, 0.0).is_err());
        assert!(spatial_order::<D3>(&[], 1.0).unwrap().is_empty());
    }
}
