//! The particle-mesh contact kernel: candidate elements per particle (rebuilt with the
//! neighbour list, or when the mesh has moved more than half the skin), contacts by the rule of
//! `dem_walls::MeshGeometry`, and history keyed by (particle id, region, side) so that it
//! follows a contact across edges.

use crate::kernels::ContactStats;
use dem_contact::{ContactInput, ContactLaw};
use dem_core::{Dim, ParticleId, ParticleSet, VecOps};
use dem_walls::{MeshContact, MeshScratch, MeshWall};

/// Candidates and contact histories of one mesh wall.
#[derive(Clone, Debug, Default)]
pub(crate) struct MeshContacts<H> {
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
    scratch: MeshScratch,
    found: Vec<MeshContact>,
}

impl<H: Copy + Default> MeshContacts<H> {
    /// Rebuilds the candidates: elements within `r + skin` of each particle.
    pub fn rebuild<D: Dim>(&mut self, wall: &MeshWall<D>, p: &ParticleSet<D>, skin: f64) {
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
    /// Sum of the contacts' normal stiffness, N/m (for a servo's gain).
    pub contacts: usize,
}

/// Contacts of one mesh wall with its candidates; forces are added to the particles directly
/// (sequential, in candidate order, so the result is the same on any thread count).
#[allow(clippy::too_many_arguments)]
pub(crate) fn mesh_forces<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    law: &L,
    params: &[L::Params],
    wall: &MeshWall<D>,
    mc: &mut MeshContacts<L::History>,
    p: &mut ParticleSet<D>,
    dt: f64,
    stats: &mut ContactStats,
) -> MeshLoad<D> {
    let mut load = MeshLoad {
        force: D::Vector::ZERO,
        torque: D::AngVector::ZERO,
        contacts: 0,
    };
    mc.next.clear();
    let mut j = 0;
    for k in 0..mc.particles.len() {
        let i = mc.particles[k] as usize;
        let id = mc.ids[k];
        let x = p.position[i];
        let r = p.radius[i];
        let xl = wall.to_local(x);
        let cand = &mc.elems[mc.starts[k] as usize..mc.starts[k + 1] as usize];
        mc.found.clear();
        wall.geometry
            .contacts(xl, r, cand, &mut mc.scratch, &mut mc.found);
        for c in &mc.found {
            let overlap = r - c.distance;
            let ratio = overlap / r;
            if ratio > stats.worst_ratio {
                stats.worst_ratio = ratio;
                stats.worst_index = i;
                stats.worst_overlap = overlap;
            }
            // history of this (particle, region): carried from the last step if it was open
            while j < mc.history.len() && (mc.history[j].0, mc.history[j].1) < (id, c.key) {
                j += 1;
            }
            let mut h = if j < mc.history.len() && (mc.history[j].0, mc.history[j].1) == (id, c.key)
            {
                j += 1;
                mc.history[j - 1].2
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
            mc.next.push((id, c.key, h));
            stats.touching += 1;
            load.contacts += 1;
            if TRACK {
                stats.elastic += res.elastic_energy;
                stats.dashpot += res.damping_dissipation;
                stats.slip += res.slip_dissipation;
                stats.rolling += res.rolling_dissipation;
                stats.wall_work += res.force.dot(vw) * dt;
            }
            p.force[i] += res.force;
            p.torque[i] += D::cross(lever, res.force) + res.rolling_torque;
            load.force -= res.force;
            load.torque += D::cross(x + lever - wall.position(), -res.force);
        }
    }
    std::mem::swap(&mut mc.history, &mut mc.next);
    load
}
