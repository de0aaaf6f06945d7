//! [`MeshGeometry`]: a 3D triangle mesh or a 2D polyline, its topology, and the contact rule.
//!
//! Both kinds are stored in one representation: a 2D polyline is embedded in the z = 0 plane
//! (its z components are exact zeros, so every product the 3D formulas form is the 2D one),
//! and its segments play the role of the triangles ("elements"). Candidate elements near a
//! particle come from a parry bounding-volume hierarchy: `parry3d-f64` for triangles,
//! `parry2d-f64` for segments.
//!
//! ## The contact rule
//! A ball touches the mesh where the distance from its centre to the surface has a local
//! minimum closer than its radius. For each candidate element the closest point and its feature
//! (face interior, edge, vertex; see `closest`) is found; then
//! * a face point is a local minimum: kept;
//! * an edge point is a local minimum only if *every* element sharing that edge reports the same
//!   edge (a neighbour whose own closest point is elsewhere is closer there); kept once;
//! * a vertex likewise, over every element sharing the vertex; kept once;
//! * the nearest point over all elements is a global minimum and is always kept (a safety net
//!   against a tie broken differently by two neighbours).
//!
//! So a ball on a flat or convex region gets exactly one contact, with the distance and normal
//! of the analytic plane on a flat region whatever the triangulation, and in a concave corner
//! each face gives its own.
//!
//! ## Regions
//! Faces are grouped into regions, separately for each side (front: along the winding normal,
//! back: against it): two faces sharing an edge are in one region when the edge is flat or
//! convex seen from that side. A particle has at most one contact per region, so the contact's
//! history (its tangential spring) is keyed by (particle, region, side) and follows the contact
//! across edges from face to face; the contact law rotates the stored spring into the new
//! tangent plane, as for particle pairs.

use crate::closest::{closest_on_segment, closest_on_triangle, LocalFeature};
use crate::WallError;
use glam::{DVec2, DVec3};
use std::collections::HashMap;

/// An edge is "flat" when the dihedral deviation from flat is below this angle, rad.
pub const FLAT_ANGLE: f64 = 1e-6;

/// Counts that describe a mesh (reported by the STL reader and the constructors).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MeshStats {
    /// Triangles (3D) or segments (2D).
    pub elements: usize,
    /// Distinct vertices (after welding bit-identical positions).
    pub vertices: usize,
    /// Distinct edges (3D; 0 for a polyline).
    pub edges: usize,
    /// Open (boundary) edges: used by one triangle only (3D); polyline ends (2D).
    pub open_edges: usize,
    /// Non-manifold edges: shared by more than two triangles (3D); polyline vertices shared by
    /// more than two segments (2D).
    pub non_manifold_edges: usize,
    /// Degenerate (zero-area, zero-length) elements removed on request by the reader.
    pub degenerate_removed: usize,
    /// Regions on the front side (see the module docs).
    pub front_regions: usize,
}

/// Global feature id of a closest point: face = element index, edges and vertices after them.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Feature {
    Face(u32),
    Edge(u32),
    Vertex(u32),
}

#[derive(Clone)]
enum Bvh {
    Two(parry2d_f64::partitioning::Bvh),
    Three(parry3d_f64::partitioning::Bvh),
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Bvh")
    }
}

/// An immutable wall geometry in its own (local) frame, m: a 3D triangle mesh or a 2D polyline.
/// Shared by `Arc` between walls; a wall's pose places it in the world.
#[derive(Clone, Debug)]
pub struct MeshGeometry {
    dim: usize,
    vertices: Vec<DVec3>,
    /// Corners of each element (a segment's third index is `u32::MAX`).
    elems: Vec<[u32; 3]>,
    /// Edge ids of each triangle's three edges (edge k joins corners k and k+1).
    elem_edges: Vec<[u32; 3]>,
    /// Unit normal of each element (triangle winding normal; a segment's left normal).
    normals: Vec<DVec3>,
    /// Elements around each edge (CSR).
    edge_off: Vec<u32>,
    edge_elems: Vec<u32>,
    /// Elements around each vertex (CSR).
    vert_off: Vec<u32>,
    vert_elems: Vec<u32>,
    /// Region of each element on the front (0) and back (1) side.
    region: Vec<[u32; 2]>,
    /// Largest distance of a vertex from the local origin, m.
    bounding_radius: f64,
    bvh: Bvh,
    stats: MeshStats,
}

/// One contact of a ball with a mesh, in the mesh's local frame.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MeshContact {
    /// The closest point of the surface, m (local frame).
    pub point: DVec3,
    /// Unit normal from the ball centre towards the surface (local frame).
    pub normal: DVec3,
    /// Distance from the centre to `point`, m (> 0).
    pub distance: f64,
    /// History key: `2 x region + side` (side 0 front, 1 back).
    pub key: u32,
}

/// Scratch space of [`MeshGeometry::contacts`], reused between calls so the step allocates
/// nothing once it has grown.
#[derive(Clone, Debug, Default)]
pub struct MeshScratch {
    probes: Vec<(u32, Feature, DVec3, f64)>,
}

fn weld(points: &[DVec3], idx: &mut [u32]) -> Vec<DVec3> {
    let mut map: HashMap<[u64; 3], u32> = HashMap::new();
    let mut out = Vec::new();
    let mut remap = Vec::with_capacity(points.len());
    for p in points {
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let k = *map.entry(key).or_insert_with(|| {
            out.push(*p);
            (out.len() - 1) as u32
        });
        remap.push(k);
    }
    for i in idx.iter_mut().filter(|i| **i != u32::MAX) {
        *i = remap[*i as usize];
    }
    out
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let g = parent[parent[i as usize] as usize];
        parent[i as usize] = g;
        i = g;
    }
    i
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    }
}

fn csr(n: usize, pairs: &mut [(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
    pairs.sort_unstable();
    let mut off = vec![0u32; n + 1];
    for &(k, _) in pairs.iter() {
        off[k as usize + 1] += 1;
    }
    for i in 0..n {
        off[i + 1] += off[i];
    }
    (off, pairs.iter().map(|p| p.1).collect())
}

impl MeshGeometry {
    /// A 3D triangle mesh from vertices (m) and index triples. Bit-identical vertices are
    /// welded (so a triangle soup gets its connectivity). Errors name the problem: no
    /// triangles, an index out of range, a non-finite vertex, a zero-area triangle.
    pub fn triangles(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Self, WallError> {
        Self::build(3, vertices, triangles)
    }

    /// A 2D polyline from vertices (m) and index pairs (segments). The front side of a
    /// segment a -> b is its left (the normal is `b - a` turned +90 degrees).
    pub fn polyline(vertices: Vec<DVec2>, segments: Vec<[u32; 2]>) -> Result<Self, WallError> {
        let v = vertices.iter().map(|p| p.extend(0.0)).collect();
        let e = segments.iter().map(|s| [s[0], s[1], u32::MAX]).collect();
        Self::build(2, v, e)
    }

    /// A 2D polyline through `points` in order (closed: back to the first point).
    pub fn polyline_path(points: &[DVec2], closed: bool) -> Result<Self, WallError> {
        let n = points.len() as u32;
        let m = if closed { n } else { n.saturating_sub(1) };
        let segs = (0..m).map(|i| [i, (i + 1) % n]).collect();
        Self::polyline(points.to_vec(), segs)
    }

    fn build(dim: usize, vertices: Vec<DVec3>, elems: Vec<[u32; 3]>) -> Result<Self, WallError> {
        if elems.is_empty() {
            return Err(WallError::EmptyMesh);
        }
        let corners = if dim == 3 { 3 } else { 2 };
        for (i, v) in vertices.iter().enumerate() {
            if !v.is_finite() {
                return Err(WallError::NonFiniteVertex {
                    vertex: i,
                    value: v.to_array().to_vec(),
                });
            }
        }
        for (e, c) in elems.iter().enumerate() {
            for &k in &c[..corners] {
                if k as usize >= vertices.len() {
                    return Err(WallError::IndexOutOfRange {
                        element: e,
                        index: k as usize,
                        vertices: vertices.len(),
                    });
                }
            }
        }
        let mut flat: Vec<u32> = elems.iter().flatten().copied().collect();
        let vertices = weld(&vertices, &mut flat);
        let elems: Vec<[u32; 3]> = flat.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let mut normals = Vec::with_capacity(elems.len());
        for (e, c) in elems.iter().enumerate() {
            let a = vertices[c[0] as usize];
            let b = vertices[c[1] as usize];
            let (n, size) = if dim == 3 {
                let cr = (b - a).cross(vertices[c[2] as usize] - a);
                let scale = (b - a)
                    .length_squared()
                    .max((vertices[c[2] as usize] - a).length_squared());
                (cr, cr.length() / scale.max(f64::MIN_POSITIVE))
            } else {
                let d = b - a;
                (DVec3::new(-d.y, d.x, 0.0), d.length())
            };
            let degenerate = if dim == 3 { size <= 1e-12 } else { size == 0.0 };
            if degenerate {
                return Err(WallError::DegenerateElement {
                    element: e,
                    measure: if dim == 3 { 0.5 * n.length() } else { size },
                });
            }
            normals.push(n.normalize());
        }
        let nv = vertices.len();
        let ne = elems.len();
        // vertex -> elements
        let mut vp: Vec<(u32, u32)> = Vec::with_capacity(ne * corners);
        for (e, c) in elems.iter().enumerate() {
            for &k in &c[..corners] {
                vp.push((k, e as u32));
            }
        }
        let (vert_off, vert_elems) = csr(nv, &mut vp);
        // edges (3D)
        let mut elem_edges = vec![[u32::MAX; 3]; if dim == 3 { ne } else { 0 }];
        let mut edge_pairs: Vec<(u32, u32)> = Vec::new();
        let mut edge_ends: Vec<[u32; 2]> = Vec::new();
        if dim == 3 {
            let mut map: HashMap<(u32, u32), u32> = HashMap::new();
            for (e, c) in elems.iter().enumerate() {
                for k in 0..3 {
                    let (i, j) = (c[k], c[(k + 1) % 3]);
                    let key = (i.min(j), i.max(j));
                    let id = *map.entry(key).or_insert_with(|| {
                        edge_ends.push([key.0, key.1]);
                        (edge_ends.len() - 1) as u32
                    });
                    elem_edges[e][k] = id;
                    edge_pairs.push((id, e as u32));
                }
            }
        }
        let (edge_off, edge_elems) = csr(edge_ends.len(), &mut edge_pairs);
        let mut stats = MeshStats {
            elements: ne,
            vertices: nv,
            edges: edge_ends.len(),
            ..MeshStats::default()
        };
        let (off, list) = if dim == 3 {
            (&edge_off, &edge_elems)
        } else {
            (&vert_off, &vert_elems)
        };
        for w in off.windows(2) {
            match w[1] - w[0] {
                1 => stats.open_edges += 1,
                2 => {}
                _ => stats.non_manifold_edges += 1,
            }
        }
        // regions: union-find over (element, side) nodes
        let mut parent: Vec<u32> = (0..2 * ne as u32).collect();
        let nf = off.len() - 1;
        for f in 0..nf {
            let around = &list[off[f] as usize..off[f + 1] as usize];
            if around.len() != 2 {
                continue;
            }
            let (e1, e2) = (around[0] as usize, around[1] as usize);
            let (n1, n2) = (normals[e1], normals[e2]);
            // the corner of e2 off the shared feature, seen from e1's plane
            let shared: Vec<u32> = if dim == 3 {
                edge_ends[f].to_vec()
            } else {
                vec![f as u32]
            };
            let other = elems[e2][..corners]
                .iter()
                .copied()
                .find(|k| !shared.contains(k))
                .unwrap_or(elems[e2][0]);
            let base = vertices[shared[0] as usize];
            let d = vertices[other as usize] - base;
            let h = n1.dot(d) / d.length();
            // consistent orientation: the two normals agree on which side is the front
            let consistent = if dim == 3 {
                let pos = |e: usize| (0..3).find(|&k| elems[e][k] == shared[0]).unwrap_or(0);
                let (k1, k2) = (pos(e1), pos(e2));
                (elems[e1][(k1 + 1) % 3] == shared[1]) != (elems[e2][(k2 + 1) % 3] == shared[1])
            } else {
                (elems[e1][0] == shared[0]) != (elems[e2][0] == shared[0])
            };
            let (s2f, s2b) = if consistent { (0, 1) } else { (1, 0) };
            let node = |e: usize, s: u32| 2 * e as u32 + s;
            let flat_edge = h.abs() < FLAT_ANGLE && n1.dot(n2).abs() > 0.0;
            // convex seen from the front: e2 bends away behind e1's plane
            if flat_edge || h < 0.0 {
                union(&mut parent, node(e1, 0), node(e2, s2f));
            }
            if flat_edge || h > 0.0 {
                union(&mut parent, node(e1, 1), node(e2, s2b));
            }
        }
        let mut label = HashMap::new();
        let mut region = vec![[0u32; 2]; ne];
        for (e, reg) in region.iter_mut().enumerate() {
            for (s, slot) in reg.iter_mut().enumerate() {
                let r = find(&mut parent, 2 * e as u32 + s as u32);
                let n = label.len() as u32;
                *slot = *label.entry(r).or_insert(n);
            }
        }
        stats.front_regions = {
            let mut f: Vec<u32> = region.iter().map(|r| r[0]).collect();
            f.sort_unstable();
            f.dedup();
            f.len()
        };
        let bounding_radius = vertices.iter().map(|v| v.length()).fold(0.0, f64::max);
        let bvh = if dim == 3 {
            use parry3d_f64::bounding_volume::Aabb;
            let leaves: Vec<Aabb> = elems
                .iter()
                .map(|c| {
                    let p = [0, 1, 2].map(|k| vertices[c[k] as usize]);
                    Aabb::new(p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]))
                })
                .collect();
            Bvh::Three(parry3d_f64::partitioning::Bvh::from_leaves(
                Default::default(),
                &leaves,
            ))
        } else {
            use parry2d_f64::bounding_volume::Aabb;
            let leaves: Vec<Aabb> = elems
                .iter()
                .map(|c| {
                    let (a, b) = (
                        vertices[c[0] as usize].truncate(),
                        vertices[c[1] as usize].truncate(),
                    );
                    Aabb::new(a.min(b), a.max(b))
                })
                .collect();
            Bvh::Two(parry2d_f64::partitioning::Bvh::from_leaves(
                Default::default(),
                &leaves,
            ))
        };
        Ok(Self {
            dim,
            vertices,
            elems,
            elem_edges,
            normals,
            edge_off,
            edge_elems,
            vert_off,
            vert_elems,
            region,
            bounding_radius,
            bvh,
            stats,
        })
    }

    /// 2 for a polyline, 3 for a triangle mesh.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The mesh statistics.
    pub fn stats(&self) -> &MeshStats {
        &self.stats
    }

    /// Vertices in the local frame, m (a polyline's with z = 0).
    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    /// Corner indices of each element (a segment's third is `u32::MAX`).
    pub fn elements(&self) -> &[[u32; 3]] {
        &self.elems
    }

    /// Unit normal of each element (local frame).
    pub fn normals(&self) -> &[DVec3] {
        &self.normals
    }

    /// Largest distance of a vertex from the local origin, m: bounds how far a rotation by a
    /// small angle `a` moves the surface (`a x bounding_radius`).
    pub fn bounding_radius(&self) -> f64 {
        self.bounding_radius
    }

    /// The same mesh with every vertex mapped by `f` (e.g. a change of frame or a scale).
    pub fn map_vertices(&self, f: impl Fn(DVec3) -> DVec3) -> Result<Self, WallError> {
        let v = self.vertices.iter().map(|p| f(*p)).collect();
        let mut g = Self::build(self.dim, v, self.elems.clone())?;
        g.stats.degenerate_removed = self.stats.degenerate_removed;
        Ok(g)
    }

    pub(crate) fn set_degenerate_removed(&mut self, n: usize) {
        self.stats.degenerate_removed = n;
    }

    /// Appends to `out` the elements whose bounding box comes within `reach` (m) of the local
    /// point `x`, in increasing order.
    pub fn candidates(&self, x: DVec3, reach: f64, out: &mut Vec<u32>) {
        let start = out.len();
        match &self.bvh {
            Bvh::Three(b) => {
                let q = parry3d_f64::bounding_volume::Aabb::new(x - reach, x + reach);
                out.extend(b.intersect_aabb(&q));
            }
            Bvh::Two(b) => {
                let x2 = x.truncate();
                let q = parry2d_f64::bounding_volume::Aabb::new(x2 - reach, x2 + reach);
                out.extend(b.intersect_aabb(&q));
            }
        }
        out[start..].sort_unstable();
    }

    #[inline]
    fn probe(&self, e: u32, x: DVec3) -> (Feature, DVec3) {
        let c = self.elems[e as usize];
        let v = |k: usize| self.vertices[c[k] as usize];
        if self.dim == 3 {
            let (q, f) = closest_on_triangle(x, v(0), v(1), v(2));
            let feat = match f {
                LocalFeature::Face => Feature::Face(e),
                LocalFeature::Edge(k) => Feature::Edge(self.elem_edges[e as usize][k as usize]),
                LocalFeature::Vertex(k) => Feature::Vertex(c[k as usize]),
            };
            (feat, q)
        } else {
            let (q, f) = closest_on_segment(x, v(0), v(1));
            let feat = match f {
                LocalFeature::Vertex(k) => Feature::Vertex(c[k as usize]),
                _ => Feature::Face(e),
            };
            (feat, q)
        }
    }

    #[inline]
    fn push_contact(&self, e: u32, q: DVec3, d2: f64, x: DVec3, out: &mut Vec<MeshContact>) {
        if d2 == 0.0 {
            // centre on the surface: no direction is preferred
            return;
        }
        let d = d2.sqrt();
        let side = u32::from(self.normals[e as usize].dot(x - q) < 0.0);
        out.push(MeshContact {
            point: q,
            normal: (q - x) / d,
            distance: d,
            key: 2 * self.region[e as usize][side as usize] + side,
        });
    }

    /// Elements sharing feature `f` (itself for a face).
    fn around(&self, f: Feature) -> &[u32] {
        match f {
            Feature::Face(_) => &[],
            Feature::Edge(i) => {
                &self.edge_elems
                    [self.edge_off[i as usize] as usize..self.edge_off[i as usize + 1] as usize]
            }
            Feature::Vertex(i) => {
                &self.vert_elems
                    [self.vert_off[i as usize] as usize..self.vert_off[i as usize + 1] as usize]
            }
        }
    }

    /// The contacts of a ball of radius `r` (m) centred at the local point `x`, among the
    /// elements `candidates` (sorted), by the rule of the module docs; appended to `out` sorted
    /// by key.
    pub fn contacts(
        &self,
        x: DVec3,
        r: f64,
        candidates: &[u32],
        scratch: &mut MeshScratch,
        out: &mut Vec<MeshContact>,
    ) {
        let probes = &mut scratch.probes;
        probes.clear();
        let r2 = r * r;
        let mut nearest = (f64::INFINITY, usize::MAX);
        for &e in candidates {
            let (f, q) = self.probe(e, x);
            let d2 = (q - x).length_squared();
            if d2 < r2 {
                if d2 < nearest.0 {
                    nearest = (d2, probes.len());
                }
                probes.push((e, f, q, d2));
            }
        }
        let start = out.len();
        for k in 0..probes.len() {
            let (e, f, q, d2) = probes[k];
            let keep = match f {
                Feature::Face(_) => true,
                // counted once, by the first probe that reports it, and only if every element
                // sharing it (and inside the reach) reports it too
                _ => {
                    probes[..k].iter().all(|p| p.1 != f)
                        && self
                            .around(f)
                            .iter()
                            .all(|&g| probes.iter().find(|p| p.0 == g).is_none_or(|p| p.1 == f))
                }
            };
            if keep {
                self.push_contact(e, q, d2, x, out);
            }
        }
        if out.len() == start && nearest.1 != usize::MAX {
            let (e, _, q, d2) = probes[nearest.1];
            self.push_contact(e, q, d2, x, out);
        }
        // sort by key (few contacts: insertion sort, no allocation)
        let s = &mut out[start..];
        for i in 1..s.len() {
            let mut j = i;
            while j > 0 && s[j - 1].key > s[j].key {
                s.swap(j - 1, j);
                j -= 1;
            }
        }
    }
}
