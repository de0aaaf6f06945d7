//! A 2D and a 3D series written and read back with vtkio's own XML reader: point counts, field
//! names and values survive exactly (binary f64), planes and segments become the documented
//! cells, and the `.pvd` lists every frame with its time.

use dem_core::prelude::*;
use dem_io::vtk::{VtkSeries, PARTICLE_FIELDS, WALL_FIELDS};
use dem_io::{CellTag, PolyMesh};
use dem_walls::{Wall, WallShape};
use std::path::PathBuf;
use vtkio::model::{Attribute, DataSet, IOBuffer, PolyDataPiece, UnstructuredGridPiece, Vtk};

fn fresh(name: &str) -> PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("dem-io-test-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn grid(path: &std::path::Path) -> UnstructuredGridPiece {
    match Vtk::import(path).unwrap().data {
        DataSet::UnstructuredGrid { pieces, .. } => pieces
            .into_iter()
            .next()
            .unwrap()
            .into_loaded_piece_data(None)
            .unwrap(),
        other => panic!("not an unstructured grid: {other:?}"),
    }
}

fn poly(path: &std::path::Path) -> PolyDataPiece {
    match Vtk::import(path).unwrap().data {
        DataSet::PolyData { pieces, .. } => pieces
            .into_iter()
            .next()
            .unwrap()
            .into_loaded_piece_data(None)
            .unwrap(),
        other => panic!("not poly data: {other:?}"),
    }
}

fn array<'a>(attrs: &'a [Attribute], name: &str) -> &'a IOBuffer {
    match attrs.iter().find(|a| a.name() == name) {
        Some(Attribute::DataArray(d)) => &d.data,
        _ => panic!("no array {name}"),
    }
}

fn f64s(b: &IOBuffer) -> Vec<f64> {
    match b {
        IOBuffer::F64(v) => v.clone(),
        other => panic!("not f64: {other:?}"),
    }
}

/// Three particles, the second a clump member (body 7), with distinct velocity, force and spin.
fn particles<D: Dim>() -> ParticleSet<D> {
    let glass = Material::new("glass", 2500.0).unwrap();
    let mut p = ParticleSet::<D>::new();
    for k in 0..3 {
        let x = D::vector(0.1 * k as f64, 0.2 + 0.01 * k as f64, 0.3);
        p.add_ball(
            x,
            D::vector(1.0, -2.0, 3.0) * k as f64,
            0.01 + 0.001 * k as f64,
            &glass,
            MaterialId(k as u16),
        )
        .unwrap();
        p.force[k] = D::vector(-0.5, 0.25, 4.0) * (k + 1) as f64;
    }
    p.body[1] = 7;
    p.omega[2] =
        D::AngVector::from_components(&[0.5, -1.5, 2.5][..D::AngVector::COMPONENTS]).unwrap();
    p
}

fn check_particles<D: Dim>(dir: &std::path::Path, file: &str, p: &ParticleSet<D>) {
    let g = grid(&dir.join(file));
    assert_eq!(g.num_points(), 3);
    assert_eq!(g.cells.num_cells(), 3, "one vertex cell per particle");
    let names: Vec<&str> = g.data.point.iter().map(|a| a.name()).collect();
    assert_eq!(names, PARTICLE_FIELDS);
    let pts = f64s(&g.points);
    for (i, x) in p.position.iter().enumerate() {
        let x3 = D::to_3d(*x);
        assert_eq!(&pts[3 * i..3 * i + 3], &[x3.x, x3.y, x3.z]);
    }
    if D::N == 2 {
        assert!(pts.chunks(3).all(|c| c[2] == 0.0), "2D: z = 0");
    }
    assert_eq!(f64s(array(&g.data.point, "radius_m")), p.radius);
    assert_eq!(
        array(&g.data.point, "body"),
        &IOBuffer::I64(vec![-1, 7, -1])
    );
    assert_eq!(array(&g.data.point, "id"), &IOBuffer::U64(vec![0, 1, 2]));
    assert_eq!(
        array(&g.data.point, "material"),
        &IOBuffer::I32(vec![0, 1, 2])
    );
    let v = f64s(array(&g.data.point, "velocity_m_per_s"));
    let v2 = D::to_3d(p.velocity[2]);
    assert_eq!(&v[6..9], &[v2.x, v2.y, v2.z]);
    let f = f64s(array(&g.data.point, "force_n"));
    let f0 = D::to_3d(p.force[0]);
    assert_eq!(&f[0..3], &[f0.x, f0.y, f0.z]);
    let w = f64s(array(&g.data.point, "omega_rad_per_s"));
    let expected = if D::N == 2 {
        [0.0, 0.0, 0.5]
    } else {
        [0.5, -1.5, 2.5]
    };
    assert_eq!(&w[6..9], &expected);
}

/// Every `<DataSet>` of a `.pvd`: (timestep, file).
fn pvd_entries(path: &std::path::Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("type=\"Collection\""), "{text}");
    text.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |k: &str| {
                let s = l.split(&format!("{k}=\"")).nth(1).unwrap();
                s[..s.find('"').unwrap()].to_string()
            };
            (attr("timestep").parse().unwrap(), attr("file"))
        })
        .collect()
}

#[test]
fn series_3d_round_trips_particles_planes_and_pvd() {
    let dir = fresh("3d");
    let mut p = particles::<D3>();
    let floor = Wall::new(
        WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(),
        MaterialId(0),
    );
    let mut side = Wall::new(
        WallShape::plane(DVec3::new(1.0, 0.0, 0.0), -DVec3::X).unwrap(),
        MaterialId(0),
    );
    side.force = DVec3::new(-3.0, 0.0, 0.0);
    let rod = Wall::new(
        WallShape::segment(DVec3::ZERO, DVec3::new(0.0, 1.0, 1.0)).unwrap(),
        MaterialId(0),
    );
    let walls = [floor, side, rod];
    let mut s = VtkSeries::new(&dir, "bed")
        .unwrap()
        .with_plane_size(0.5)
        .unwrap();
    let times = [0.0, 1.25e-4, 2.5e-4];
    for &t in &times {
        s.write_frame(t, &p, &walls).unwrap();
        p.position[0].z -= 0.001;
    }
    assert_eq!(s.frames().len(), 3);
    let e = pvd_entries(&s.pvd_path());
    assert_eq!(e.len(), 3);
    for (k, (t, f)) in e.iter().enumerate() {
        assert_eq!(*t, times[k], "timestep exact");
        assert_eq!(f, &format!("bed_{k:06}.vtu"));
        assert!(dir.join(f).exists());
    }
    let ew = pvd_entries(&s.walls_pvd_path());
    assert_eq!(
        ew.iter().map(|e| e.1.as_str()).collect::<Vec<_>>(),
        [
            "bed_walls_000000.vtp",
            "bed_walls_000001.vtp",
            "bed_walls_000002.vtp"
        ]
    );
    // the last frame holds the last positions
    p.position[0].z += 0.001;
    check_particles(&dir, "bed_000002.vtu", &p);

    let w = poly(&dir.join("bed_walls_000001.vtp"));
    assert_eq!(w.num_polys(), 2, "two planes -> two quads");
    assert_eq!(w.num_lines(), 1, "one segment");
    assert_eq!(w.num_points(), 4 + 4 + 2);
    let names: Vec<&str> = w.data.cell.iter().map(|a| a.name()).collect();
    assert_eq!(names, WALL_FIELDS);
    // lines first, then polygons
    assert_eq!(array(&w.data.cell, "wall"), &IOBuffer::I32(vec![2, 0, 1]));
    let wf = f64s(array(&w.data.cell, "wall_force_n"));
    assert_eq!(&wf[6..9], &[-3.0, 0.0, 0.0]);
    // the floor's square: side 0.5 around the origin in z = 0, counter-clockwise about +z
    let pts = f64s(&w.points);
    let q: Vec<DVec3> = (0..4)
        .map(|i| DVec3::from_slice(&pts[3 * i..3 * i + 3]))
        .collect();
    for c in &q {
        assert!(
            c.z.abs() < 1e-15 && (c.x.abs().max(c.y.abs()) - 0.25).abs() < 1e-12,
            "{c}"
        );
    }
    assert!((q[1] - q[0]).cross(q[2] - q[1]).z > 0.0);
    assert!(
        (q[2] - q[0]).length() > 0.70 && (q[2] - q[0]).length() < 0.71,
        "diagonal 0.5 sqrt 2"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn series_2d_writes_discs_in_z0_and_lines_for_walls() {
    let dir = fresh("2d");
    let p = particles::<D2>();
    let floor = Wall::new(
        WallShape::plane(DVec2::ZERO, DVec2::Y).unwrap(),
        MaterialId(0),
    );
    let seg = Wall::new(
        WallShape::segment(DVec2::new(0.0, 1.0), DVec2::new(1.0, 1.5)).unwrap(),
        MaterialId(0),
    );
    let mut s = VtkSeries::new(&dir, "drum").unwrap();
    s.write_frame(0.5, &p, &[floor, seg]).unwrap();
    check_particles(&dir, "drum_000000.vtu", &p);
    let w = poly(&dir.join("drum_walls_000000.vtp"));
    assert_eq!((w.num_lines(), w.num_polys()), (2, 0));
    let pts = f64s(&w.points);
    assert!(pts.chunks(3).all(|c| c[2] == 0.0));
    // default plane length: 2 x extent (0.2 m in x) + 8 x largest radius (0.012 m) = 0.496 m
    // from p - h t to p + h t, t the normal turned +90 degrees: (-1, 0) for the +y normal
    assert!(
        (pts[0] - 0.248).abs() < 1e-12 && (pts[3] + 0.248).abs() < 1e-12,
        "{pts:?}"
    );
    assert_eq!(&pts[6..12], &[0.0, 1.0, 0.0, 1.0, 1.5, 0.0]);
    assert_eq!(
        pvd_entries(&s.pvd_path()),
        vec![(0.5, "drum_000000.vtu".to_string())]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mesh_triangles_are_added_and_bad_input_is_named() {
    let dir = fresh("mesh");
    let verts = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
    let mut m = PolyMesh::new();
    m.add_triangles(CellTag::wall(4, DVec3::Z), &verts, &[[0, 1, 2], [1, 3, 2]])
        .unwrap();
    let e = m
        .add_triangles(CellTag::wall(4, DVec3::Z), &verts, &[[0, 1, 4]])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "triangle 0 uses vertex 4, but only 4 vertices were given"
    );
    let e = m
        .add_segments(
            CellTag::wall(5, DVec3::Z),
            &[DVec3::new(f64::NAN, 0.0, 0.0)],
            &[],
        )
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid vertex = [NaN, 0.0, 0.0]: every component must be finite"
    );
    assert_eq!(m.polygon_count(), 2, "a rejected call adds nothing");
    let p = ParticleSet::<D3>::new();
    let mut s = VtkSeries::new(&dir, "mesh").unwrap();
    s.write_frame_with_mesh(0.0, &p, &[], &m).unwrap();
    let w = poly(&dir.join("mesh_walls_000000.vtp"));
    assert_eq!((w.num_points(), w.num_polys()), (4, 2));
    assert_eq!(array(&w.data.cell, "wall"), &IOBuffer::I32(vec![4, 4]));
    assert_eq!(
        grid(&dir.join("mesh_000000.vtu")).num_points(),
        0,
        "an empty frame is valid"
    );
    // the messages of docs/bad-input.md
    assert_eq!(
        VtkSeries::new(&dir, "a/b").unwrap_err().to_string(),
        r#"invalid series name "a/b": must be non-empty, without '/' or '\'"#
    );
    assert_eq!(
        s.write_frame(f64::NAN, &p, &[]).unwrap_err().to_string(),
        "invalid time_s = NaN: must be finite"
    );
    assert_eq!(
        VtkSeries::new(&dir, "x")
            .unwrap()
            .with_plane_size(0.0)
            .unwrap_err()
            .to_string(),
        "invalid plane_size = 0: must be finite and > 0"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
