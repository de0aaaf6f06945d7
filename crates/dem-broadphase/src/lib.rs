//! # dem-broadphase
//!
//! Neighbour search for the DEM workspace: which particle pairs may touch, and the contact
//! history of each pair across list rebuilds. Units are SI (metres).
//!
//! | item | what it does |
//! | --- | --- |
//! | [`NeighborList`] | Verlet half list with a skin over a hierarchical cell grid |
//! | [`ContactStore`] | the pairs plus one history value per pair, carried across rebuilds by global id; pair-to-particle incidence for a deterministic force gather |
//! | [`spatial_order`] | a permutation for storing particles in cell order: slabs ([`CellOrder`]'s default) or Morton |
//!
//! ## The neighbour list
//!
//! A pair `(i, j)` is listed when `|x_i - x_j| < r_i + r_j + s`, with `s` the skin. As long as
//! no particle has moved more than `s / 2` since the build, every pair in contact
//! (`|x_i - x_j| < r_i + r_j`) is in the list, because the gap of any pair closed by at most
//! `s`. [`NeighborList::needs_rebuild`] checks that displacement, so a list built every 20-50
//! steps serves the steps in between (LAMMPS `neighbor ... bin`, `neigh_modify check yes`).
//!
//! **Hierarchical grid.** One uniform grid with cells sized by the largest particle makes the
//! search quadratic in the size ratio: at a ratio of 10 each small particle scans ~1000 cells'
//! worth of small neighbours. Instead the particles are split into size classes by radius,
//! class `l` holding radii in `(r_max / 2^(L-l), r_max / 2^(L-1-l)]` (at most
//! [`MAX_LEVELS`]); each class gets its own grid with cell width
//! `w_l = 2 r_max(l) + s` (plus a round-off margin). Every pair of classes `a <= b` is searched
//! on the coarser grid `b`, which holds every partner of class `b` within one cell since
//! `r_i + r_j + s <= w_b`:
//!
//! * across classes (`a < b`) the smaller particle queries the cells of grid `b` that meet the
//!   box of half-width `r_i + r_max(b) + s` around it: for a small particle that box is about
//!   one coarse cell wide, so it spans 2 cells per axis (8 in 3D) instead of the 27-cell block;
//! * within a class, a half stencil: the own cell, where the lower index takes the pair, plus
//!   the 13 cells in 3D (4 in 2D) that come "after" it, which halves the distance tests of the
//!   full block.
//!
//! Each pair is thus found exactly once (Ogarko & Luding 2012, *A fast multilevel algorithm for
//! contact detection of arbitrarily polydisperse objects*, Comput. Phys. Commun. 183, 931).
//! With a size ratio below 2 there is one class: the classic linked-cell list (LAMMPS `bin`).
//! The cost stays linear in n at any size ratio; at ratio 10 a build costs about 2-3 times a
//! monodisperse build of the same count (the small particles' queries of the coarse classes).
//!
//! **Unbounded domain.** The bounding box is recomputed each build. A class uses a dense
//! row-major grid over the box when that needs at most `max(8 m, 4096)` cells for its `m`
//! particles; otherwise (particles flown far apart, or a sparse class) its cells are hashed
//! into about `2 m` buckets, so memory stays O(n) and the cells keep their width: unlike a
//! capped dense grid that coarsens its cells, a dense bed with one escaped particle is not
//! slowed down. Within a hashed class the lower index takes each pair over the full block
//! (colliding cells share a bucket, so a half stencil would see some pairs twice).
//!
//! **Layout and parallelism.** Each grid counting-sorts its particles by cell and copies
//! positions and radii into that order, so a scan reads contiguous memory (in a dense grid, the
//! three cells adjacent in x are one slot range). The queries run in parallel over fixed chunks
//! of 512 particles, each chunk appending to its own reused buffer. A pair found by its higher
//! index (half stencil, or across classes) is set aside; the chunk buffers are concatenated in
//! chunk order and the set-aside pairs sorted (as `u64` keys) and merged in. The output is
//! therefore sorted and independent of the thread count. Buffers are kept between builds: in
//! steady state a build allocates nothing. Storing the particles in cell order (see
//! [`spatial_order`]) roughly halves the build time of a bed, by memory locality.
//!
//! **Cost, for the record** (`tests/timing.rs`, one thread of a shared 2-core Xeon VM, noisy):
//! 85 k spheres of radius 2 mm, skin 0.8 mm, 250 k pairs: a build takes 35-50 ms in cell
//! order, [`ContactStore::sync`] 8-14 ms, [`NeighborList::needs_rebuild`] under 1 ms.
//!
//! **Ghosts and clumps.** Indices `>= n_local` are ghosts (copies owned by another domain):
//! local-ghost pairs are listed, ghost-ghost pairs are not. Members of one clump
//! (`body[i] == body[j] != NO_BODY`) are not paired.
//!
//! ## Contact history
//!
//! [`ContactStore::sync`] replaces the pair list after a rebuild and carries the history of
//! pairs that survive, matched by their pair of global [`ParticleId`](dem_core::ParticleId)s
//! (O(P log P): sort the new pairs by key, merge with the key order kept from the previous
//! sync). Each pair is oriented so its first member has the lower global id, so the history's
//! sign does not depend on the storage order. The store is rebuilt in place: it holds one set
//! of arrays, 44 bytes per pair for a 24-byte history plus 12 per particle
//! ([`ContactStore::heap_bytes`]).
//!
//! ## Example (2D and 3D from one function)
//!
//! ```
//! use dem_broadphase::prelude::*;
//! use dem_core::{Dim, ParticleId, D2, D3};
//!
//! fn three_in_a_row<D: Dim>() -> (Vec<[u32; 2]>, f64) {
//!     // radius 1 mm, 2.05 mm apart: gap 0.05 mm < skin 0.1 mm
//!     let x: Vec<D::Vector> = (0..3).map(|i| D::vector(i as f64 * 2.05e-3, 0.0, 0.0)).collect();
//!     let radii = [1e-3; 3];
//!     let mut list = NeighborList::<D>::new(1e-4).unwrap();
//!     assert!(list.needs_rebuild(&x));
//!     list.build(&x, &radii, 3, &[]);
//!     assert!(!list.needs_rebuild(&x));
//!
//!     let ids: Vec<ParticleId> = (0..3).map(ParticleId).collect();
//!     let mut contacts = ContactStore::<f64>::new();
//!     contacts.sync(list.pairs(), &ids);
//!     contacts.history_mut()[1] = 0.5; // e.g. a tangential spring of pair 1-2
//!     contacts.sync(list.pairs(), &ids); // after the next rebuild: carried over by id
//!     (contacts.pairs().to_vec(), contacts.history()[1])
//! }
//!
//! assert_eq!(three_in_a_row::<D2>(), (vec![[0, 1], [1, 2]], 0.5));
//! assert_eq!(three_in_a_row::<D3>(), (vec![[0, 1], [1, 2]], 0.5));
//! ```
#![warn(missing_docs)]

mod contact_store;
mod error;
mod grid;
mod neighbor_list;
mod spatial_order;

pub use contact_store::ContactStore;
pub use error::BroadphaseError;
pub use neighbor_list::{NeighborList, NeighborState, MAX_LEVELS};
pub use spatial_order::{spatial_order, CellOrder};

/// The items most programs need.
pub mod prelude {
    pub use crate::{spatial_order, BroadphaseError, CellOrder, ContactStore, NeighborList};
}
