//! Scene-wide settings.

use crate::SimulationError;
use dem_broadphase::CellOrder;
use dem_core::{check_positive, check_range, check_vector, Dim, VecOps};
use dem_integrator::{LocalDamping, TimeStep};

/// Settings of a [`crate::World`], each with its unit and default.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct WorldConfig<D: Dim> {
    /// Gravitational acceleration, m/s^2. Default `-9.81 x up` (-y in 2D, -z in 3D).
    pub gravity: D::Vector,
    /// PFC local damping; default none.
    pub local_damping: Option<LocalDamping>,
    /// Neighbour-list skin, m: pairs closer than `r_i + r_j + skin` are candidates; the list is
    /// rebuilt when a particle has moved more than half of it. Default `None`: 0.2 x the mean
    /// particle diameter at the first step (the benchmark scene's 0.8 mm for 4 mm spheres).
    pub skin: Option<f64>,
    /// A contact overlapping more than this fraction of the smaller radius stops the run with
    /// [`SimulationError::ExcessiveOverlap`]. Default 0.5: far above the few-percent overlaps of
    /// a healthy run, low enough to catch a time step that is too large before it explodes.
    pub max_overlap_fraction: f64,
    /// Keep the energy ledger (costs a few passes per step). Default false.
    pub track_energy: bool,
    /// Overlap, as a fraction of the effective radius, at which the stiffness of a non-linear
    /// law (Hertz) is taken for the stable time step. Default 0.01.
    pub expected_overlap_fraction: f64,
    /// Default time step = this x the stable limit, in (0, 1]. Default 0.1
    /// ([`TimeStep::DEFAULT_SAFETY`]).
    pub safety_factor: f64,
    /// Reorder the particle storage in cell order (`cell_order`) at every neighbour-list
    /// rebuild, for cache locality. Ids stay with their particles, but *indices change*: find a
    /// particle by `particles.id`. Default false, so indices stay as the user added them.
    pub spatial_sort: bool,
    /// The order of the cells when `spatial_sort` is on: [`CellOrder::Slabs`] (the default:
    /// slabs across the longest axis of the particles' box, as LAMMPS sorts its atoms by bins)
    /// or [`CellOrder::Morton`]. Either gives the same bits on any number of threads; the two
    /// orders give different bits from each other (the sums run in another order).
    pub cell_order: CellOrder,
    /// Out-of-plane depth of 2D discs, m (sets their mass and inertia). Default 1 m. Unused in 3D.
    pub depth: f64,
    /// Integrate the orientation (`particles.orientation`) of single spheres and discs, those
    /// that are not clump members. Default false: nothing in the mechanics of a ball reads its
    /// orientation (contacts see its spin, never its attitude), so a scene pays for it only
    /// when asked, e.g. to draw a marker on the balls or to measure how far they have turned.
    /// Off, a ball's orientation keeps the value it was given (the identity for
    /// [`crate::World::add_ball`]). Clump members always follow their body's orientation
    /// exactly, whatever this says.
    pub sphere_orientation: bool,
}

impl<D: Dim> Default for WorldConfig<D> {
    fn default() -> Self {
        Self {
            gravity: D::up() * -9.81,
            local_damping: None,
            skin: None,
            max_overlap_fraction: 0.5,
            track_energy: false,
            expected_overlap_fraction: 0.01,
            safety_factor: TimeStep::DEFAULT_SAFETY,
            spatial_sort: false,
            cell_order: CellOrder::Slabs,
            depth: 1.0,
            sphere_orientation: false,
        }
    }
}

impl<D: Dim> WorldConfig<D> {
    /// No gravity, otherwise the defaults.
    pub fn zero_gravity() -> Self {
        Self {
            gravity: D::Vector::ZERO,
            ..Self::default()
        }
    }

    /// Checks every field, naming the one it rejects.
    pub fn validate(&self) -> Result<(), SimulationError> {
        check_vector("gravity", self.gravity)?;
        if let Some(d) = self.local_damping {
            LocalDamping::new(d.alpha)?;
        }
        if let Some(s) = self.skin {
            check_positive("skin", s)?;
        }
        check_positive("max_overlap_fraction", self.max_overlap_fraction)?;
        check_range(
            "expected_overlap_fraction",
            self.expected_overlap_fraction,
            0.0,
            false,
            1.0,
            true,
            "must be in (0, 1]",
        )?;
        check_range(
            "safety_factor",
            self.safety_factor,
            0.0,
            false,
            1.0,
            true,
            "must be in (0, 1]",
        )?;
        check_positive("depth", self.depth)?;
        Ok(())
    }
}
