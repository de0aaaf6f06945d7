//! The particle-mesh contact kernel: candidate elements per particle (rebuilt with the
//! neighbour list, or when the mesh has moved more than half the skin), contacts by the rule of
//! `dem_walls::MeshGeometry`, and history keyed by (particle id, region, side) so that it
//! follows a contact across edges.

use crate::kernels::ContactStats;
use crate::team::{for_parts, Shared};
use dem_contact::{ContactInput, ContactLaw};
use dem_core::{Dim, ParticleId, ParticleSet, VecOps};
use dem_walls::{MeshContact, MeshScratch, MeshWall};

/// Candidates and contact histories of one mesh wall.
#[derive(Clone, Debug)]
pub(crate) struct MeshContacts<D: Dim, H> {
    /// Candidate particles (local indices), sorted by global id.
    particles: Vec<u32>,
    ids: Vec<ParticleId>,
    /// Candidate elements of particle k: `elems[starts[k]..starts[k + 1]]`, sorted.
    starts: Vec<u32>,
    elems: Vec<u32>,
    /// Histories of the open contacts, sorted by (id, key).
    pub history: Vec<(ParticleId, u32, H)>,
    next: Vec<(ParticleId, u32, H)>,
    /// Upper bound of the surface displacement since the candidates were built, m.
    pub moved: f64,
    /// One per [`MESH_PART`] candidates: the contact pass's scratch and results.
    parts: Vec<MeshPart<D, H>>,
}

impl<D: Dim, H> Default for MeshContacts<D, H> {
    fn default() -> Self {
        Self {
            particles: Vec::new(),
            ids: Vec::new(),
            starts: Vec::new(),
            elems: Vec::new(),
            history: Vec::new(),
            next: Vec::new(),
            moved: 0.0,
            parts: Vec::new(),
        }
    }
}

/// Candidates per part of a mesh wall's contact pass. Fixed, so the parts, and the order in which
/// their sums are added, do not depend on the thread count: the same bits on any.
pub(crate) const MESH_PART: usize = 256;

/// What one part of the contact pass finds and sums.
#[derive(Clone, Debug)]
struct MeshPart<D: Dim, H> {
    next: Vec<(ParticleId, u32, H)>,
    scratch: MeshScratch,
    found: Vec<MeshContact>,
    stats: ContactStats,
    force: D::Vector,
    torque: D::AngVector,
    contacts: usize,
}

impl<D: Dim, H> Default for MeshPart<D, H> {
    fn default() -> Self {
        Self {
            next: Vec::new(),
            scratch: MeshScratch::default(),
            found: Vec::new(),
            stats: ContactStats::default(),
            force: D::Vector::ZERO,
            torque: D::AngVector::ZERO,
            contacts: 0,
        }
    }
}

impl<D: Dim, H: Copy + Default> MeshContacts<D, H> {
    /// Rebuilds the candidates: elements within `r + skin` of each particle.
    pub fn rebuild(&mut self, wall: &MeshWall<D>, p: &ParticleSet<D>, skin: f64) {
        let mut order: Vec<(ParticleId, u32)> = (0..p.len()).map(|i| (p.id[i], i as u32)).collect();
        order.sort_unstable();
        self.particles.clear();
        self.ids.clear();
        self.starts.clear();
        self.elems.clear();
        self.starts.push(0);
        for (id, i) in order {
            let x = wall.to_local(p.position[i as usize]);
            let before = self.elems.len();
            wall.geometry
                .candidates(x, p.radius[i as usize] + skin, &mut self.elems);
            if self.elems.len() > before {
                self.particles.push(i);
                self.ids.push(id);
                self.starts.push(self.elems.len() as u32);
            }
        }
        self.moved = 0.0;
    }
}

/// Result of one mesh wall for one step.
pub(crate) struct MeshLoad<D: Dim> {
    pub force: D::Vector,
    pub torque: D::AngVector,
    /// Number of touching contacts.
    pub contacts: usize,
}

/// Contacts of one mesh wall with its candidates; forces are added to the particles directly.
/// The candidates are split into parts of [`MESH_PART`], run in parallel (a particle is a candidate
/// once per mesh, so the parts write disjoint particles); each part finds its histories from its
/// first id on, and the parts' sums (load, energies, worst overlap) and new histories are taken in
/// part order: the same result on any thread count.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mesh_forces<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    law: &L,
    params: &[L::Params],
    wall: &MeshWall<D>,
    mc: &mut MeshContacts<D, L::History>,
    p: &mut ParticleSet<D>,
    dt: f64,
    stats: &mut ContactStats,
) -> MeshLoad<D> {
    let n = mc.particles.len();
    let nparts = n.div_ceil(MESH_PART);
    if mc.parts.len() < nparts {
        mc.parts.resize_with(nparts, MeshPart::default);
    }
    {
        let parts = Shared::new(&mut mc.parts[..nparts]);
        let (force, torque) = (Shared::new(&mut p.force), Shared::new(&mut p.torque));
        let (cand, ids, starts, elems, history) =
            (&mc.particles, &mc.ids, &mc.starts, &mc.elems, &mc.history);
        let p = &*p;
        let part = |q: usize| {
            // SAFETY: one part per q
            let part = unsafe { &mut parts.range(q, q + 1)[0] };
            let (k0, k1) = (q * MESH_PART, ((q + 1) * MESH_PART).min(n));
            // SAFETY: the parts' candidates are distinct particles (each once per mesh)
            unsafe {
                mesh_part::<D, L, TRACK>(
                    law, params, wall, p, dt, cand, ids, starts, elems, history, k0, k1, part,
                    &force, &torque,
                )
            };
        };
        if nparts == 1 {
            part(0);
        } else {
            for_parts(nparts, &part);
        }
    }
    let mut load = MeshLoad {
        force: D::Vector::ZERO,
        torque: D::AngVector::ZERO,
        contacts: 0,
    };
    mc.next.clear();
    for part in &mc.parts[..nparts] {
        stats.merge(&part.stats);
        load.force += part.force;
        load.torque += part.torque;
        load.contacts += part.contacts;
        mc.next.extend_from_slice(&part.next);
    }
    std::mem::swap(&mut mc.history, &mut mc.next);
    load
}

/// Candidates `k0..k1` of a mesh wall's contact pass into `part` (reset first).
///
/// # Safety
/// No other thread writes the force or torque of these candidates' particles.
#[allow(clippy::too_many_arguments)]
unsafe fn mesh_part<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    law: &L,
    params: &[L::Params],
    wall: &MeshWall<D>,
    p: &ParticleSet<D>,
    dt: f64,
    cand: &[u32],
    ids: &[ParticleId],
    starts: &[u32],
    elems: &[u32],
    history: &[(ParticleId, u32, L::History)],
    k0: usize,
    k1: usize,
    part: &mut MeshPart<D, L::History>,
    force: &Shared<D::Vector>,
    torque: &Shared<D::AngVector>,
) {
    part.next.clear();
    part.stats = ContactStats::default();
    let (mut lf, mut lt) = (D::Vector::ZERO, D::AngVector::ZERO);
    part.contacts = 0;
    // the histories from this part's first id on (sorted by (id, key))
    let mut j = history.partition_point(|h| h.0 < ids[k0]);
    for k in k0..k1 {
        let i = cand[k] as usize;
        let id = ids[k];
        let x = p.position[i];
        let r = p.radius[i];
        let xl = wall.to_local(x);
        let es = &elems[starts[k] as usize..starts[k + 1] as usize];
        part.found.clear();
        wall.geometry
            .contacts(xl, r, es, &mut part.scratch, &mut part.found);
        for c in &part.found {
            let overlap = r - c.distance;
            let ratio = overlap / r;
            part.stats.note_overlap(ratio, i, overlap);
            // history of this (particle, region): carried from the last step if it was open
            while j < history.len() && (history[j].0, history[j].1) < (id, c.key) {
                j += 1;
            }
            let mut h = if j < history.len() && (history[j].0, history[j].1) == (id, c.key) {
                j += 1;
                history[j - 1].2
            } else {
                L::History::default()
            };
            if p.inv_mass[i] == 0.0 {
                continue;
            }
            let normal = wall.vector_to_world(c.normal);
            let lever = normal * (r - 0.5 * overlap);
            // the wall's velocity at the contact point (where the torque on the wall acts)
            let vw = wall.point_velocity(x + lever);
            let input = ContactInput::<D> {
                normal,
                overlap,
                relative_velocity: p.velocity[i] + D::ang_cross(p.omega[i], lever) - vw,
                relative_omega: p.omega[i],
                effective_mass: p.mass[i],
                effective_radius: r,
                dt,
            };
            let res = law.compute(&params[p.material[i].0 as usize], &input, &mut h);
            part.next.push((id, c.key, h));
            part.stats.touching += 1;
            part.contacts += 1;
            if TRACK {
                part.stats.elastic += res.elastic_energy;
                part.stats.dashpot += res.damping_dissipation;
                part.stats.slip += res.slip_dissipation;
                part.stats.rolling += res.rolling_dissipation;
                part.stats.wall_work += res.force.dot(vw) * dt;
            }
            // SAFETY: the caller's: particle i is this part's alone
            unsafe {
                *force.at(i) += res.force;
                *torque.at(i) += D::cross(lever, res.force) + res.rolling_torque;
            }
            lf -= res.force;
            lt += D::cross(x + lever - wall.position(), -res.force);
        }
    }
    part.force = lf;
    part.torque = lt;
}
