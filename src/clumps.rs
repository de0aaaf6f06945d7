//! [`ClumpSet`]: the rigid bodies of a [`crate::World`] whose members are ordinary particles.
//!
//! A clump's members are particles of the world's `ParticleSet` with `body[i]` = the clump's
//! index, so the neighbour search skips pairs within one clump and no contact ever forms
//! between them. What the clump adds, all of it behind a single `is_empty` check per stage:
//!
//! * after the contact forces (pairs, gather, walls) and before local damping, the members'
//!   forces are summed into the body's force and their torques, plus `r x F` with `r` the
//!   member's lever from the centre of mass, into the body's torque; then the members' force
//!   and torque are set to zero (so the particle kick leaves them alone and the particle local
//!   damping gives them nothing). Gravity acts once, on the body's mass at the centre of mass;
//! * PFC local damping on the body's degrees of freedom (world components of force and
//!   torque against the velocity and angular velocity of the body), not on the members;
//! * velocity Verlet of the bodies ([`RigidBody::kick`] / [`RigidBody::drift`]: NO_SQUISH
//!   free rotation, or the closed form of a symmetric top, [`dem_core::Dim::free_rotation`]),
//!   then the members' positions, velocities, orientations and spins set from the body pose
//!   every step (`x_i = X + q b_i`, `v_i = V + w x (q b_i)`, `w_i = w`). When every particle
//!   is a member and no energy ledger is kept, the particles' own kicks, drift and local
//!   damping are skipped: the clump stages overwrite all they would write (the same bits).
//!
//! **Per-body caches** (not saved, rebuilt when their length does not match the bodies'): the
//! world angular velocity, the classified inertia ([`dem_core::Dim::classify_inertia`]: a
//! spherical, symmetric or asymmetric top, fixed while the moments are), and the members' world
//! levers of the last posing sync (reused by the velocity sync after the closing kick).
//!
//! **Threads.** The body stages (gather, the two half kicks, the drift, the members' sync) run
//! in parts of at least 256 bodies, one per thread; each body is updated on its own and the
//! local-damping work is summed in body order, so the bits do not depend on the thread count
//! (`tests/determinism.rs::clumps_give_the_same_bits_on_any_thread_count`).
//!
//! **Member mass.** Each member carries the clump's mass `M` (and `inv_mass = 1/M`) with zero
//! rotational inertia, as LIGGGHTS multisphere does: the contact laws then see the body's mass
//! as the effective mass of a member contact (`m* = M_a M_b / (M_a + M_b)`), so a dashpot's
//! damping ratio refers to the body that moves. The energy ledger and the kinetic energies
//! count each clump once, as a body.
//!
//! **Stable time step.** A member's contact is stiffer for the body than its mass says when the
//! contact point is far from the centre of mass: its effective mass is
//! `1 / (1/M + l^2 / I_min)` at lever `l`. The stable-time-step estimate uses this with `l` the
//! clump's bounding radius (conservative).
//!
//! **Indices.** Members are found by global particle id, so spatial reordering of the
//! particle storage (`WorldConfig::spatial_sort`) is followed: the index map is refreshed at
//! every reordering.

use dem_clump::{ClumpDim, MassProperties};
use dem_core::{check_vector, Dim, Material, MaterialId, ParticleSet, VecOps, NO_BODY};
use dem_integrator::{LocalDamping, RigidBody};

use crate::team::{for_parts, Shared};
use crate::SimulationError;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The clumps of a world (see the module docs).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct ClumpSet<D: Dim> {
    bodies: Vec<RigidBody<D>>,
    /// Member slots of body `b`: `start[b]..start[b + 1]`.
    start: Vec<u32>,
    /// Global id of body `b`'s first member; its members have consecutive ids.
    first_id: Vec<u64>,
    /// Member centre in the body (principal) frame, m, per slot.
    offsets: Vec<D::Vector>,
    /// Current local particle index per slot.
    index: Vec<u32>,
    /// Smallest effective mass of a member contact per body, kg (see the module docs).
    contact_mass: Vec<f64>,
    /// Local damping force and torque of each body at the last force evaluation.
    damp_force: Vec<D::Vector>,
    damp_torque: Vec<D::AngVector>,
    /// World angular velocity of each body, rad/s: `body.omega()` of the current orientation
    /// and angular momentum, kept so that a step computes it once per change of either (after
    /// each kick and the drift) instead of in every stage that reads it. Not saved: rebuilt
    /// whenever its length does not match the bodies' (after a load, a removal, a rescale).
    #[serde(skip)]
    omega: Vec<D::AngVector>,
    /// Each body's inverse principal moments classified once ([`Dim::classify_inertia`]),
    /// rebuilt with `omega` (the classification is fixed while the moments are).
    #[serde(skip)]
    inertia: Vec<D::Inertia>,
    /// World lever `q b_i` of each member slot (m) as the last posing [`ClumpSet::sync`] computed
    /// it; valid while `levers_fresh` (no orientation changed since), so that the velocity sync
    /// after the closing kick reuses the same bits instead of rotating the offsets again.
    #[serde(skip)]
    levers: Vec<D::Vector>,
    #[serde(skip)]
    levers_fresh: bool,
    /// Each body's local-damping work of the last kick, J (summed in body order, so the total
    /// is the same bits however the bodies were split between threads).
    #[serde(skip)]
    work: Vec<f64>,
}

/// Bodies per part of a parallel clump stage at least: smaller sets run in one part.
const BODY_PART: usize = 256;

/// The parts of a parallel stage over `n` bodies: one per thread, of at least [`BODY_PART`]
/// bodies. Each body is updated on its own, so the cut does not change the bits.
fn body_parts(n: usize) -> usize {
    rayon::current_num_threads()
        .min(n.div_ceil(BODY_PART))
        .max(1)
}

impl<D: Dim> ClumpSet<D> {
    /// An empty set.
    pub fn new() -> Self {
        Self {
            bodies: Vec::new(),
            start: vec![0],
            first_id: Vec::new(),
            offsets: Vec::new(),
            index: Vec::new(),
            contact_mass: Vec::new(),
            damp_force: Vec::new(),
            damp_torque: Vec::new(),
            omega: Vec::new(),
            inertia: Vec::new(),
            levers: Vec::new(),
            levers_fresh: false,
            work: Vec::new(),
        }
    }

    /// Rebuilds the angular velocity and inertia caches when they do not belong to the current
    /// bodies.
    fn ensure_omega(&mut self) {
        if self.omega.len() != self.bodies.len() || self.inertia.len() != self.bodies.len() {
            self.inertia = self.bodies.iter().map(RigidBody::inertia_class).collect();
            self.omega = self.bodies.iter().map(RigidBody::omega).collect();
        }
    }

    /// Number of clumps.
    #[inline]
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// Number of member particles of all clumps.
    #[inline]
    pub fn member_slots(&self) -> usize {
        self.index.len()
    }

    /// True when there are no clumps.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// The linear velocity of body `b` (m/s), mutable; `None` if there is no body `b`. No cache
    /// depends on it (the angular caches do not change).
    pub(crate) fn body_velocity_mut(&mut self, b: usize) -> Option<&mut D::Vector> {
        self.bodies.get_mut(b).map(|body| &mut body.velocity)
    }

    /// The bodies (centre of mass, velocity, orientation of the principal frame, world angular
    /// momentum, and the force and torque of the last evaluation).
    pub fn bodies(&self) -> &[RigidBody<D>] {
        &self.bodies
    }

    /// Current local particle indices of clump `b`'s members.
    pub fn members(&self, b: usize) -> &[u32] {
        &self.index[self.start[b] as usize..self.start[b + 1] as usize]
    }

    /// Member centres of clump `b` in its principal frame, m.
    pub fn member_offsets(&self, b: usize) -> &[D::Vector] {
        &self.offsets[self.start[b] as usize..self.start[b + 1] as usize]
    }

    /// The smallest effective mass of a contact on clump `b`, kg (used by the stable step).
    pub fn contact_mass(&self, b: usize) -> f64 {
        self.contact_mass[b]
    }

    /// Adds a clump of mass properties `props` whose centre of mass is at `position` (m) and
    /// whose template frame has world orientation `orientation`, with centre-of-mass velocity
    /// `velocity` (m/s) and world angular velocity `omega` (rad/s). Its members are appended to
    /// `p` with material `material_id`. Returns the clump's index.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add(
        &mut self,
        p: &mut ParticleSet<D>,
        props: &MassProperties<D>,
        material: &Material,
        material_id: MaterialId,
        position: D::Vector,
        orientation: D::Rotation,
        velocity: D::Vector,
        omega: D::AngVector,
    ) -> Result<usize, SimulationError>
    where
        D: ClumpDim,
    {
        check_vector("clump position", position)?;
        check_vector("clump velocity", velocity)?;
        check_vector("clump omega", omega)?;
        dem_core::check_positive("density", material.density)?;
        let q = D::compose(orientation, props.principal_orientation);
        let mut body = RigidBody::new(props.mass, props.principal_inertia, position, q)?;
        body.velocity = velocity;
        body.set_omega(omega);
        let b = self.bodies.len();
        let first = p.next_id().0;
        let n0 = p.len();
        for (o, &r) in props.body_offsets.iter().zip(&props.radii) {
            dem_core::check_positive("member radius", r)?;
            check_vector("member offset", *o)?;
        }
        // every input is checked above, so no member can be refused half-way
        for (o, &r) in props.body_offsets.iter().zip(&props.radii) {
            let lever = D::rotate(q, *o);
            p.add_ball(
                position + lever,
                body.point_velocity(lever),
                r,
                material,
                material_id,
            )?;
        }
        for i in n0..p.len() {
            p.mass[i] = props.mass;
            p.inv_mass[i] = 1.0 / props.mass;
            p.inertia[i] = 0.0;
            p.inv_inertia[i] = 0.0;
            p.body[i] = b as u32;
            p.omega[i] = omega;
            p.orientation[i] = q;
            self.index.push(i as u32);
        }
        self.offsets.extend_from_slice(&props.body_offsets);
        self.start.push(self.offsets.len() as u32);
        self.first_id.push(first);
        self.contact_mass.push(props.min_contact_mass());
        self.ensure_omega();
        self.omega.push(body.omega());
        self.inertia.push(body.inertia_class());
        self.levers_fresh = false;
        self.bodies.push(body);
        self.damp_force.push(D::Vector::ZERO);
        self.damp_torque.push(D::AngVector::ZERO);
        Ok(b)
    }

    /// Global id of clump `b`'s first member (its members have consecutive ids from it). A
    /// clump's index changes when clumps before it are removed ([`crate::World::remove_where`]);
    /// this id does not, so it names a clump across removals.
    pub fn first_member_id(&self, b: usize) -> dem_core::ParticleId {
        dem_core::ParticleId(self.first_id[b])
    }

    /// Drops the clumps with `keep[b] == false`, keeping the order of the others, and returns
    /// the new index of every old clump ([`NO_BODY`] for a dropped one). The members stay in the
    /// particle set: the caller removes them, renumbers `body` with the map and calls
    /// [`ClumpSet::refresh_index`].
    pub(crate) fn retain(&mut self, keep: &[bool]) -> Vec<u32> {
        let mut map = vec![NO_BODY; self.len()];
        let mut start = vec![0u32];
        let (mut offsets, mut index) = (Vec::new(), Vec::new());
        let mut k = 0usize;
        for b in 0..self.len() {
            if !keep[b] {
                continue;
            }
            map[b] = k as u32;
            let (lo, hi) = (self.start[b] as usize, self.start[b + 1] as usize);
            offsets.extend_from_slice(&self.offsets[lo..hi]);
            index.extend_from_slice(&self.index[lo..hi]);
            start.push(offsets.len() as u32);
            self.bodies[k] = self.bodies[b].clone();
            self.first_id[k] = self.first_id[b];
            self.contact_mass[k] = self.contact_mass[b];
            self.damp_force[k] = self.damp_force[b];
            self.damp_torque[k] = self.damp_torque[b];
            k += 1;
        }
        self.bodies.truncate(k);
        self.omega.clear();
        self.levers_fresh = false;
        self.first_id.truncate(k);
        self.contact_mass.truncate(k);
        self.damp_force.truncate(k);
        self.damp_torque.truncate(k);
        self.start = start;
        self.offsets = offsets;
        self.index = index;
        map
    }

    /// Multiplies every body's mass and principal moments by `factor` (> 0), keeping its
    /// velocity and angular velocity (the angular momentum scales with it). The members'
    /// masses are the caller's.
    pub(crate) fn scale_mass(&mut self, factor: f64) {
        for (b, body) in self.bodies.iter_mut().enumerate() {
            let w = body.omega();
            body.mass *= factor;
            body.inv_mass /= factor;
            body.principal_inertia *= factor;
            body.inv_principal_inertia *= 1.0 / factor;
            body.set_omega(w);
            self.contact_mass[b] *= factor;
        }
        self.omega.clear();
    }

    /// Refreshes the member index map after the particle storage was reordered.
    pub(crate) fn refresh_index(&mut self, p: &ParticleSet<D>) {
        for i in 0..p.len() {
            let b = p.body[i];
            if b != NO_BODY {
                let b = b as usize;
                let slot = self.start[b] as usize + (p.id[i].0 - self.first_id[b]) as usize;
                self.index[slot] = i as u32;
            }
        }
    }

    /// Sums the members' forces and torques into the bodies (gravity once, at the centre of
    /// mass), zeroes the members', and adds local damping to the bodies.
    pub(crate) fn gather(
        &mut self,
        p: &mut ParticleSet<D>,
        gravity: D::Vector,
        damping: Option<LocalDamping>,
    ) {
        self.ensure_omega();
        let n = self.bodies.len();
        let parts = body_parts(n);
        let (bodies, df, dt) = (
            Shared::new(&mut self.bodies),
            Shared::new(&mut self.damp_force),
            Shared::new(&mut self.damp_torque),
        );
        let (start, index, omega) = (&self.start, &self.index, &self.omega);
        let (pf, pt) = (Shared::new(&mut p.force), Shared::new(&mut p.torque));
        let position = &p.position;
        for_parts(parts, &|k| {
            let (b0, b1) = (k * n / parts, (k + 1) * n / parts);
            // SAFETY: the parts are disjoint ranges of the bodies; a member particle belongs to
            // one body, and the index map holds valid particle indices
            let (bodies, df, dt) =
                unsafe { (bodies.range(b0, b1), df.range(b0, b1), dt.range(b0, b1)) };
            for (j, ((body, dfb), dtb)) in bodies.iter_mut().zip(df).zip(dt).enumerate() {
                let b = b0 + j;
                let (lo, hi) = (start[b] as usize, start[b + 1] as usize);
                let mg = gravity * body.mass;
                let mut f = D::Vector::ZERO;
                let mut t = D::AngVector::ZERO;
                // a member that touches nothing carries exactly the gather's start, M g, and no torque
                let mut touches = false;
                for &i in &index[lo..hi] {
                    let i = i as usize;
                    let (fi, ti) = unsafe { (pf.at(i), pt.at(i)) };
                    touches |= *fi != mg + D::Vector::ZERO || *ti != D::AngVector::ZERO;
                    // the gather gave each member m_i g with m_i = M: keep one M g in total
                    f += *fi;
                    t += *ti + D::cross(position[i] - body.position, *fi - mg);
                    *fi = D::Vector::ZERO;
                    *ti = D::AngVector::ZERO;
                }
                f -= mg * (hi - lo - 1) as f64;
                if let Some(d) = damping.filter(|d| touches || !d.contacts_only) {
                    let fd = d.force(f, body.velocity);
                    let td = d.force(t, omega[b]);
                    f += fd;
                    t += td;
                    *dfb = fd;
                    *dtb = td;
                } else {
                    *dfb = D::Vector::ZERO;
                    *dtb = D::AngVector::ZERO;
                }
                body.force = f;
                body.torque = t;
            }
        });
    }

    /// Half kick of every body by `h` (s). Returns the work of local damping during the kick,
    /// J (exact for the discrete kick: `F_d . (v_0 + v_1)/2 h + T_d . (w_0 + w_1)/2 h`, the
    /// orientation being fixed during a kick), when `work` (else 0, not computed).
    pub(crate) fn kick(&mut self, h: f64, work: bool) -> f64 {
        self.ensure_omega();
        let n = self.bodies.len();
        self.work.resize(n, 0.0);
        let parts = body_parts(n);
        let (bodies, omega, work_of) = (
            Shared::new(&mut self.bodies),
            Shared::new(&mut self.omega),
            Shared::new(&mut self.work),
        );
        let (df, dt, inertia) = (&self.damp_force, &self.damp_torque, &self.inertia);
        for_parts(parts, &|k| {
            let (b0, b1) = (k * n / parts, (k + 1) * n / parts);
            // SAFETY: the parts are disjoint ranges of the bodies
            let (bodies, omega, work_of) = unsafe {
                (
                    bodies.range(b0, b1),
                    omega.range(b0, b1),
                    work_of.range(b0, b1),
                )
            };
            let (df, dt, inertia) = (&df[b0..b1], &dt[b0..b1], &inertia[b0..b1]);
            for (j, ((body, w), &class)) in bodies.iter_mut().zip(omega).zip(inertia).enumerate() {
                let (v0, w0) = (body.velocity, *w);
                body.kick(h);
                let w1 = body.omega_of(class);
                *w = w1;
                if work {
                    work_of[j] =
                        df[j].dot(v0 + body.velocity) * (0.5 * h) + dt[j].dot(w0 + w1) * (0.5 * h);
                }
            }
        });
        if !work {
            return 0.0;
        }
        // in body order from zero: the serial loop's sum
        self.work.iter().fold(0.0, |a, w| a + w)
    }

    /// Half kick of every body by `h` (s), then its drift by `dt` (s): [`ClumpSet::kick`] and
    /// the drift in one pass (each body is updated on its own, so the same bits). Returns the
    /// work of local damping during the kick (J, when `work`, else 0) and the index of a body
    /// whose position went non-finite (the first). Without `work` the angular velocity
    /// between the kick and the drift is not computed (nothing reads it).
    pub(crate) fn kick_drift(&mut self, h: f64, dt: f64, work: bool) -> (f64, Option<usize>) {
        self.ensure_omega();
        self.levers_fresh = false;
        let n = self.bodies.len();
        self.work.resize(n, 0.0);
        let parts = body_parts(n);
        let (bodies, omega, work_of) = (
            Shared::new(&mut self.bodies),
            Shared::new(&mut self.omega),
            Shared::new(&mut self.work),
        );
        let (df, dtq, inertia) = (&self.damp_force, &self.damp_torque, &self.inertia);
        let bad = AtomicUsize::new(usize::MAX);
        for_parts(parts, &|k| {
            let (b0, b1) = (k * n / parts, (k + 1) * n / parts);
            // SAFETY: the parts are disjoint ranges of the bodies
            let (bodies, omega, work_of) = unsafe {
                (
                    bodies.range(b0, b1),
                    omega.range(b0, b1),
                    work_of.range(b0, b1),
                )
            };
            let (df, dtq, inertia) = (&df[b0..b1], &dtq[b0..b1], &inertia[b0..b1]);
            for (j, ((body, w), &class)) in bodies.iter_mut().zip(omega).zip(inertia).enumerate() {
                if work {
                    let (v0, w0) = (body.velocity, *w);
                    body.kick(h);
                    let w1 = body.omega_of(class);
                    work_of[j] =
                        df[j].dot(v0 + body.velocity) * (0.5 * h) + dtq[j].dot(w0 + w1) * (0.5 * h);
                } else {
                    body.kick(h);
                }
                body.drift_of(dt, class);
                *w = body.omega_of(class);
                if !body.position.is_finite_vec() {
                    bad.fetch_min(b0 + j, Ordering::Relaxed);
                }
            }
        });
        let bad = match bad.into_inner() {
            usize::MAX => None,
            b => Some(b),
        };
        if !work {
            return (0.0, bad);
        }
        // in body order from zero: the serial loop's sum
        (self.work.iter().fold(0.0, |a, w| a + w), bad)
    }

    /// Sets the members' positions (when `pose`), velocities, orientations and spins from the
    /// bodies. A posing sync keeps the members' world levers; a velocity-only sync while no
    /// orientation changed since reuses them (the same bits as rotating the offsets again).
    pub(crate) fn sync(&mut self, p: &mut ParticleSet<D>, pose: bool) {
        self.ensure_omega();
        let n = self.bodies.len();
        let parts = body_parts(n);
        let reuse = !pose && self.levers_fresh && self.levers.len() == self.offsets.len();
        if pose {
            self.levers.resize(self.offsets.len(), D::Vector::ZERO);
        }
        let levers = Shared::new(&mut self.levers);
        let (bodies, start, index, offsets, omega) = (
            &self.bodies,
            &self.start,
            &self.index,
            &self.offsets,
            &self.omega,
        );
        let (px, pq, pv, pw) = (
            Shared::new(&mut p.position),
            Shared::new(&mut p.orientation),
            Shared::new(&mut p.velocity),
            Shared::new(&mut p.omega),
        );
        for_parts(parts, &|k| {
            let (b0, b1) = (k * n / parts, (k + 1) * n / parts);
            let (s0, s1) = (start[b0] as usize, start[b1] as usize);
            // SAFETY (all three loops): the parts are disjoint ranges of the bodies and so of
            // the slots; a member particle belongs to one body, and the index map holds valid
            // particle indices
            if reuse {
                let levers = unsafe { levers.range(s0, s1) };
                for b in b0..b1 {
                    let (body, w) = (&bodies[b], omega[b]);
                    let (lo, hi) = (start[b] as usize, start[b + 1] as usize);
                    for (&i, &lever) in index[lo..hi].iter().zip(&levers[lo - s0..hi - s0]) {
                        let i = i as usize;
                        unsafe {
                            *pv.at(i) = body.velocity + D::ang_cross(w, lever);
                            *pw.at(i) = w;
                        }
                    }
                }
            } else if pose {
                let levers = unsafe { levers.range(s0, s1) };
                for b in b0..b1 {
                    let (body, w) = (&bodies[b], omega[b]);
                    let (lo, hi) = (start[b] as usize, start[b + 1] as usize);
                    let frame = D::frame(body.orientation);
                    let slots = index[lo..hi].iter().zip(&offsets[lo..hi]);
                    for ((&i, &offset), kept) in slots.zip(&mut levers[lo - s0..hi - s0]) {
                        let i = i as usize;
                        let lever = D::rotate_in(&frame, offset);
                        *kept = lever;
                        unsafe {
                            *px.at(i) = body.position + lever;
                            *pq.at(i) = body.orientation;
                            *pv.at(i) = body.velocity + D::ang_cross(w, lever);
                            *pw.at(i) = w;
                        }
                    }
                }
            } else {
                for b in b0..b1 {
                    let (body, w) = (&bodies[b], omega[b]);
                    let (lo, hi) = (start[b] as usize, start[b + 1] as usize);
                    let frame = D::frame(body.orientation);
                    for (&i, &offset) in index[lo..hi].iter().zip(&offsets[lo..hi]) {
                        let i = i as usize;
                        let lever = D::rotate_in(&frame, offset);
                        unsafe {
                            *pv.at(i) = body.velocity + D::ang_cross(w, lever);
                            *pw.at(i) = w;
                        }
                    }
                }
            }
        });
        if pose {
            self.levers_fresh = true;
        }
    }

    /// What the particle sums of the ledger must add for the clumps, J: (translational kinetic,
    /// rotational kinetic, potential) of the bodies minus those the members contribute as
    /// particles (members have zero inertia, so no rotational part).
    pub(crate) fn energy_correction(&self, p: &ParticleSet<D>, gravity: D::Vector) -> [f64; 3] {
        let mut c = [0.0; 3];
        for (b, body) in self.bodies.iter().enumerate() {
            let kt = 0.5 * body.mass * body.velocity.length_squared();
            c[0] += kt;
            c[1] += body.kinetic_energy() - kt;
            c[2] -= body.mass * gravity.dot(body.position);
            for &i in self.members(b) {
                let i = i as usize;
                c[0] -= 0.5 * p.mass[i] * p.velocity[i].length_squared();
                c[2] += p.mass[i] * gravity.dot(p.position[i]);
            }
        }
        c
    }

    /// The bodies' forces and torques (to keep across a mid-run re-preparation).
    #[allow(clippy::type_complexity)]
    pub(crate) fn loads(&self) -> Vec<(D::Vector, D::AngVector)> {
        self.bodies.iter().map(|b| (b.force, b.torque)).collect()
    }

    /// Puts back the loads of the bodies that existed before.
    pub(crate) fn restore_loads(&mut self, loads: &[(D::Vector, D::AngVector)]) {
        for (b, &(f, t)) in self.bodies.iter_mut().zip(loads) {
            b.force = f;
            b.torque = t;
        }
    }
}
