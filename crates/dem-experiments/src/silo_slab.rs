//! `silo_2d --dim 3`: a 3D slab of the paper's silo, to see how much of the 2D model's error its 2D
//! idealisation causes (the extension of section 4). The slab is the `D3` case of
//! [`SiloDim`]: the fill, the discharge, the pictures, VTK frames and checkpoints are the 2D silo's
//! ([`crate::silo_2d`], [`crate::silo_2d_program`]).
//!
//! Frame: x across the silo, y up, z through the slab (front glass at z = 0, back glass at z = depth);
//! the floor is y = 0 with a slot `opening` wide across the whole depth, centred on x = 0.
//!
//! What we chose, stated in the report:
//! - the grain: the 2D corn clump made 3D, two overlapping spheres of the 2D discs' radii and centre
//!   distance (4 mm and 2.5 mm at 5.5 mm, scaled together by the same uniform size distribution);
//! - the stiffness: the 2D particle stiffness (per disc of the 730 mm depth) scaled so a grain overlaps
//!   the same under the same pressure: `k3 = k2 x 2 r / 0.73 m` with `r` = 4 mm, about 4.9 kN/m; the
//!   time step is then about the 2D one;
//! - walls: glass planes on both sides and front and back (corn-glass friction); the floor is a plane
//!   (the gate) during the fill, moved far below at t = 0 and replaced by two rectangles of triangles
//!   (mesh walls) either side of the slot;
//! - the fill: rained over the whole slab, levelled at the fill height (clumps above removed), brought to
//!   Table 1's bulk density 778 kg/m^3 by the density ratio step, as the 2D fill;
//! - masses and flow rates are scaled to the experiment's 730 mm depth by `0.73 / depth` (the slab is a
//!   slice of the long slot: front and back walls included, their friction is the 3D effect measured).
//!
//! Checkpoints as in 2D: `--checkpoint-every S` at the gate's opening and during the discharge, `--resume FILE` rebuilds the empty
//! slab, opens the slot (the floor meshes) and restores the world and the program's state.

use crate::error::{Result, ResultExt};
use crate::silo_2d::{FilledSilo, SiloDim, SiloSpec, SiloWorld, G, GATE_PARKED_Y};
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{
    generate, Container, Sample, SampleSettings, SampleTarget, ShapeDistribution,
};
use dem::dem_clump::ClumpTemplate;
use dem::dem_integrator::LocalDamping;
use dem::dem_walls::{MeshGeometry, MeshWall, Wall, WallShape};
use dem::WorldConfig;
use dem_core::{DVec3, MaterialId, D3};
use dem_io::vtk::{CellTag, PolyMesh};
use std::sync::Arc;

/// The experiment's out-of-plane depth, m: masses and flow rates are scaled to it.
pub const PAPER_DEPTH: f64 = 0.73;

/// Index of the gate (the floor plane of the fill) in `World::walls`; walls 0-3 are left, right,
/// front, back.
pub const SLAB_GATE: usize = 4;

impl SiloSpec {
    /// The slab: the paper's silo width, the given fill height and slab depth (`depth`, m: here the
    /// distance between the front and back glass), corn, fill damping 0.7, discharge damping 0.1 (the
    /// paper's silo value), sizing fraction 0.66 (the settled 3D packing is about 0.6), loose fraction
    /// 0.15 (random placement in a thin box jams above about 0.2), six layers, the density step to
    /// 778 kg/m^3.
    pub fn slab(fill_height: f64, depth: f64, seed: u64) -> Self {
        Self {
            fill_height,
            depth,
            packing_fraction: 0.66,
            loose_fraction: 0.15,
            ..Self::paper(seed)
        }
    }
}

/// The 3D corn grain: two overlapping spheres of the 2D clump's radii at its centre distance.
pub fn corn_3d() -> Result<ClumpTemplate<D3>> {
    let c2 = builtin::corn();
    let (p, r) = (c2.offsets(), c2.radii());
    ClumpTemplate::new(
        "corn 3D",
        p.iter().map(|x| DVec3::new(x.x, x.y, 0.0)).collect(),
        r.to_vec(),
    )
    .impossible("3D corn template")
}

/// A rectangle `x0..x1` by `0..depth` in the plane y = 0, as two triangles.
fn floor_piece(x0: f64, x1: f64, depth: f64) -> Result<Arc<MeshGeometry>> {
    let v = vec![
        DVec3::new(x0, 0.0, 0.0),
        DVec3::new(x1, 0.0, 0.0),
        DVec3::new(x1, 0.0, depth),
        DVec3::new(x0, 0.0, depth),
    ];
    Ok(Arc::new(
        MeshGeometry::triangles(v, vec![[0, 1, 2], [0, 2, 3]]).run_failed("slab floor")?,
    ))
}

impl SiloDim for D3 {
    /// The 2D particle stiffness x 2 r / 0.73 m (module docs).
    fn stiffness(spec: &SiloSpec) -> (f64, f64) {
        let s = 2.0 * 0.5 * builtin::CORN_WIDTH / PAPER_DEPTH;
        (
            spec.material.normal_stiffness * s,
            spec.material.shear_stiffness * s,
        )
    }

    fn config(spec: &SiloSpec, damping: LocalDamping) -> WorldConfig<D3> {
        WorldConfig::<D3> {
            gravity: DVec3::new(0.0, -G, 0.0),
            local_damping: Some(damping),
            safety_factor: spec.time_step_safety,
            ..WorldConfig::default()
        }
    }

    /// Glass planes left, right, front, back and the gate (the floor of the fill, [`SLAB_GATE`]).
    fn add_walls(world: &mut SiloWorld<D3>, spec: &SiloSpec, glass: MaterialId) -> Result<()> {
        let half = 0.5 * spec.width;
        for (point, normal) in [
            (DVec3::new(-half, 0.0, 0.0), DVec3::X),
            (DVec3::new(half, 0.0, 0.0), -DVec3::X),
            (DVec3::ZERO, DVec3::Z),
            (DVec3::new(0.0, 0.0, spec.depth), -DVec3::Z),
            (DVec3::ZERO, DVec3::Y),
        ] {
            let shape = WallShape::plane(point, normal).run_failed("slab wall")?;
            world
                .add_wall(Wall::new(shape, glass).rigid())
                .run_failed("slab wall")?;
        }
        Ok(())
    }

    /// 3D corn over the whole slab in a box whose volume holds it at the loose fraction; it falls from
    /// the box's top.
    fn sample(spec: &SiloSpec) -> Result<(Sample<D3>, f64)> {
        let m = &spec.material;
        let shapes = ShapeDistribution::single(corn_3d()?, builtin::corn_size());
        let mut settings = SampleSettings::new(m.particle_density);
        settings.seed = spec.seed;
        settings.max_attempts = crate::lab::LOOSE_MAX_ATTEMPTS;
        let half = 0.5 * spec.width;
        let solid = spec.packing_fraction * spec.width * spec.fill_height * spec.depth;
        let box_height = solid / (spec.loose_fraction * spec.width * spec.depth);
        let bottom = 0.02;
        let container = Container::<D3>::Box {
            min: DVec3::new(-half, bottom, 0.0),
            max: DVec3::new(half, bottom + box_height, spec.depth),
        };
        let target = SampleTarget::Mass(solid * m.particle_density);
        let sample =
            generate(&shapes, &container, target, &settings).impossible("slab fill sample")?;
        Ok((sample, bottom + box_height))
    }

    /// The gate plane moves far below the scene and two floor rectangles (mesh walls, glass) go either
    /// side of the slot; the discharge damping is set.
    fn open(silo: &mut FilledSilo<D3>, opening: f64) -> Result<()> {
        let half = 0.5 * silo.spec.width;
        let w = &mut silo.world;
        w.walls[SLAB_GATE].shape =
            WallShape::plane(DVec3::new(0.0, GATE_PARKED_Y, 0.0), DVec3::Y).run_failed("gate")?;
        let glass = w.walls[SLAB_GATE].material;
        for (x0, x1) in [(-half, -0.5 * opening), (0.5 * opening, half)] {
            let mesh = MeshWall::new(floor_piece(x0, x1, silo.spec.depth)?, glass)
                .run_failed("slab floor")?
                .rigid();
            w.add_mesh_wall(mesh).run_failed("slab floor")?;
        }
        w.set_local_damping(Some(
            LocalDamping::new(silo.spec.discharge_damping).run_failed("discharge damping")?,
        ));
        Ok(())
    }

    /// The load on every wall (planes and floor meshes).
    fn load_mass(world: &SiloWorld<D3>) -> f64 {
        let planes: f64 = world.walls.iter().map(|w| w.force.y).sum();
        let meshes: f64 = world.mesh_walls().iter().map(|w| w.force.y).sum();
        -(planes + meshes) / G
    }

    fn mass_scale(spec: &SiloSpec) -> f64 {
        PAPER_DEPTH / spec.depth
    }

    /// The floor rectangles, tagged with their wall index after the planes' and their force.
    fn frame_meshes(world: &SiloWorld<D3>) -> Result<PolyMesh> {
        let mut pm = PolyMesh::new();
        for (k, wall) in world.mesh_walls().iter().enumerate() {
            let verts: Vec<DVec3> = wall
                .geometry
                .vertices()
                .iter()
                .map(|&v| wall.point_to_world(v))
                .collect();
            pm.add_triangles(
                CellTag::wall(world.walls.len() + k, wall.force),
                &verts,
                wall.geometry.elements(),
            )?;
        }
        Ok(pm)
    }
}
