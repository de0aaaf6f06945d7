//! Mesh walls, servo walls, rigid bodies carrying walls, and ropes: everything of a scene that
//! moves walls. A [`crate::World`] holds it behind an `Option<Box<_>>` created by the first
//! mesh, body or servo, so a scene without them pays one branch per stage.
//!
//! ## Bodies
//! A [`Body`] is a [`RigidBody`] (mass, centre of mass, principal inertia and orientation are
//! inputs: the paper kept the real bucket's weight and inertia while simplifying its mesh) that
//! carries mesh walls. Its forces are gravity, the particle contact forces and torques on its
//! walls (torque about the centre of mass), its ropes and a constant external force and torque.
//! It is stepped by velocity Verlet with the particles: half kick and drift before the particle
//! forces, half kick after. Constraints per degree of freedom: each translation axis is free,
//! fixed, or driven at a prescribed speed (its velocity component is overwritten after every
//! kick); the rotation is free or locked. A body can instead be kinematic (a
//! [`MotionSchedule`]): a group of walls moving together.
//!
//! ## Ropes
//! A [`Rope`] joins a body point to a world anchor: tension `T = max(0, k s + c ds/dt)` with the
//! stretch `s = l - l0(t)` while `l > l0`, zero when slack (tension only: a rope cannot push),
//! with rest length `l0(t) = l0 + winch_speed t` (a winch reeling in at `-winch_speed`). The
//! dashpot acts on the stretch rate `ds/dt = dl/dt - winch_speed`, so steady winching at the
//! winch speed is not damped and the dashpot never supplies energy.
//!
//! ## Energy
//! With `track_energy` the ledger books every dynamic body's kinetic energy, its weight's
//! potential energy (with `gravity_scale`), each rope's elastic energy `k s^2 / 2`, the rope
//! dissipation `(T - k s) ds/dt dt` (the dashpot's work, and the spring energy given up while
//! the tension is clamped at zero) and, as external work, the winches (`-T winch_speed dt`),
//! the constant external loads (`F . dx + M . w dt`) and the constraints (see below). Contacts
//! with the walls of a dynamic body are internal (the body's kinetic energy changes by their
//! work), those with a prescribed body's or free mesh's walls are wall work, as plain walls.
//!
//! ## Constraints
//! Before each half kick the force components along constrained axes (and the whole torque of
//! a rotation-locked body) are removed, and the constraint's work `-F_k u dt/2` (prescribed
//! speed `u`) is booked; after the kick the velocity components are set to their targets,
//! which changes nothing unless the constraint was just imposed (that impulse's energy change is
//! booked as constraint work too).
//!
//! ## Inertia tensor
//! [`Body::from_inertia_tensor`] (3D) takes the full symmetric tensor about the centre of mass
//! in the body's given frame, checks it (finite, symmetric to 1e-12 of its largest entry,
//! positive definite, each principal moment at most the sum of the other two), diagonalises it
//! by the cyclic Jacobi method of `dem_clump::SymMat3::eigen` and stores the principal axes
//! ([`Body::principal_axes`]); rope points and payload boxes stay in the given frame.
//!
//! ## Servo walls
//! PFC's servo (Itasca PFC manual, "servo-controlled walls"): the wall velocity along its
//! direction is `v = G (F_target - F_measured)`, clamped to `max_speed`, with the gain
//! `G = alpha / (k_n N_c dt)` (in force form; `alpha A / (k_n N_c dt)` per unit stress) so
//! that one step closes the fraction `alpha` of the error; default `alpha = 0.5`, `k_n` the
//! law's wall stiffness, `N_c` the wall's contacts (at least 1). The measured force is the
//! mean of the last two steps' loads: with viscous contact damping the wall's own speed comes
//! back through the dashpots one step later, and PFC's gain then drives an alternating
//! (period-2) oscillation; the two-step mean removes that mode.

use crate::kernels::ContactStats;
use crate::mesh_kernel::{mesh_forces, MeshContacts};
use crate::SimulationError;
use dem_contact::ContactLaw;
use dem_core::{check_non_negative, check_positive, check_vector, Dim, ParticleSet, VecOps};
use dem_integrator::RigidBody;
use dem_walls::{MeshWall, MotionSchedule, Wall};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A wall of the world: a plane/segment wall or a mesh wall, by index.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallRef {
    /// `World::walls[i]` (moves by translation only).
    Plain(usize),
    /// A mesh wall, as returned by [`crate::World::add_mesh_wall`].
    Mesh(usize),
}

/// Constraint of one translation axis of a body.
#[derive(Copy, Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub enum AxisConstraint {
    /// Moves under its forces. The default.
    #[default]
    Free,
    /// Velocity component held at zero.
    Fixed,
    /// Velocity component held at this value, m/s.
    Velocity(f64),
}

/// A tension-only spring-dashpot rope from a body point to a fixed anchor.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Rope<D: Dim> {
    /// Attachment point in the body's given frame (relative to the centre of mass; the
    /// principal axes unless the inertia was given as a tensor), m.
    pub body_point: D::Vector,
    /// Anchor in the world, m.
    pub anchor: D::Vector,
    /// Axial stiffness, N/m.
    pub stiffness: f64,
    /// Axial damping on the stretch rate, N s/m. Default 0.
    pub damping: f64,
    /// Rest length at time 0, m.
    pub rest_length: f64,
    /// Rate of change of the rest length, m/s (negative: a winch reeling in). Default 0.
    pub winch_speed: f64,
    /// Tension in the last step, N.
    pub tension: f64,
    /// Stretch `l - l0` in the last step while taut (0 when slack), m.
    pub stretch: f64,
    /// Stretch rate `ds/dt = dl/dt - dl0/dt` in the last step while taut (0 when slack), m/s.
    pub rate: f64,
}

impl<D: Dim> Rope<D> {
    /// A rope of stiffness `k` (N/m, > 0) and rest length `l0` (m, >= 0).
    pub fn new(
        body_point: D::Vector,
        anchor: D::Vector,
        stiffness: f64,
        rest_length: f64,
    ) -> Result<Self, SimulationError> {
        Ok(Self {
            body_point: check_vector("rope body point", body_point)?,
            anchor: check_vector("rope anchor", anchor)?,
            stiffness: check_positive("rope stiffness", stiffness)?,
            damping: 0.0,
            rest_length: check_non_negative("rope rest length", rest_length)?,
            winch_speed: 0.0,
            tension: 0.0,
            stretch: 0.0,
            rate: 0.0,
        })
    }

    /// Sets the damping (N s/m, >= 0).
    pub fn with_damping(mut self, c: f64) -> Result<Self, SimulationError> {
        self.damping = check_non_negative("rope damping", c)?;
        Ok(self)
    }

    /// Rate of change of the rest length at time `t` (s): the winch speed while the rest length
    /// is positive, 0 once it has been reeled in to zero, m/s.
    pub fn reel_speed(&self, t: f64) -> f64 {
        if self.rest_length + self.winch_speed * t > 0.0 {
            self.winch_speed
        } else {
            0.0
        }
    }

    /// Sets the winch speed (m/s, rate of change of the rest length).
    pub fn with_winch(mut self, speed: f64) -> Result<Self, SimulationError> {
        self.winch_speed = dem_core::check_finite("winch speed", speed)?;
        Ok(self)
    }
}

/// How a body moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum BodyMotion<D: Dim> {
    /// Dynamic under its forces and constraints.
    Dynamic,
    /// Kinematic: velocities from a schedule (rotation about the centre of mass).
    Prescribed(MotionSchedule<D>),
}

/// One sample of a body's time series.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct BodySample<D: Dim> {
    /// Time, s.
    pub time: f64,
    /// Centre of mass, m.
    pub position: D::Vector,
    /// Velocity, m/s.
    pub velocity: D::Vector,
    /// Particle contact force on the body's walls, N.
    pub contact_force: D::Vector,
    /// Particle contact torque about the centre of mass, N m.
    pub contact_torque: D::AngVector,
    /// Sum of the rope tensions, N.
    pub rope_tension: f64,
    /// Resultant force on the body (contacts, ropes, weight, external; before the constraints
    /// remove their components; a prescribed body: the contacts only), N.
    pub force: D::Vector,
    /// Resultant torque about the centre of mass, N m.
    pub torque: D::AngVector,
}

/// A rigid body carrying mesh walls (see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Body<D: Dim> {
    /// The state (centre of mass, velocity, orientation, angular momentum, mass, inertia).
    pub state: RigidBody<D>,
    /// Dynamic or prescribed.
    pub motion: BodyMotion<D>,
    /// Per-axis translation constraints (x, y, z; the first `D::N` are used). Default free.
    pub axes: [AxisConstraint; 3],
    /// Rotation locked (angular momentum held at zero). Default false.
    pub rotation_locked: bool,
    /// Scale of gravity on the body (1 = full weight; the 2D bucket's counterweights set an
    /// "effective" weight). Default 1.
    pub gravity_scale: f64,
    /// Constant external force, N, and torque about the centre of mass, N m. Default zero.
    pub external_force: D::Vector,
    /// See `external_force`.
    pub external_torque: D::AngVector,
    /// Ropes.
    pub ropes: Vec<Rope<D>>,
    /// Mesh walls carried (indices of [`WallRef::Mesh`]).
    pub walls: Vec<usize>,
    /// Particle contact force and torque (about the centre of mass) in the last step.
    pub contact_force: D::Vector,
    /// See `contact_force`.
    pub contact_torque: D::AngVector,
    /// Recorded time series (when [`Body::record`] is on).
    pub series: Vec<BodySample<D>>,
    /// Record a [`BodySample`] every step. Default false.
    pub record: bool,
    /// The principal axes in the body's given frame: the rotation taking principal-frame
    /// coordinates to given-frame coordinates (identity unless the inertia was given as a
    /// tensor; always identity in 2D). The orientation of the given frame in the world is
    /// `state.orientation * principal_axes^-1`.
    pub principal_axes: DQuat,
    /// Resultant force and torque of the last evaluation, before the constraints.
    resultant: (D::Vector, D::AngVector),
}

impl<D: Dim> Body<D> {
    /// A free dynamic body of the given state.
    pub fn new(state: RigidBody<D>) -> Self {
        Self {
            state,
            motion: BodyMotion::Dynamic,
            axes: [AxisConstraint::Free; 3],
            rotation_locked: false,
            gravity_scale: 1.0,
            external_force: D::Vector::ZERO,
            external_torque: D::AngVector::ZERO,
            ropes: Vec::new(),
            walls: Vec::new(),
            contact_force: D::Vector::ZERO,
            contact_torque: D::AngVector::ZERO,
            series: Vec::new(),
            record: false,
            principal_axes: DQuat::IDENTITY,
            resultant: (D::Vector::ZERO, D::AngVector::ZERO),
        }
    }

    /// A given-frame vector in the principal frame.
    fn to_principal(&self, v: D::Vector) -> D::Vector {
        if self.principal_axes == DQuat::IDENTITY {
            return v;
        }
        let w = self.principal_axes.inverse() * D::to_3d(v);
        D::vector(w.x, w.y, w.z)
    }

    /// A principal-frame vector in the given frame.
    pub(crate) fn to_given(&self, v: DVec3) -> DVec3 {
        if self.principal_axes == DQuat::IDENTITY {
            v
        } else {
            self.principal_axes * v
        }
    }

    /// Kinetic energy, J (0 for a prescribed body: its motion is external).
    pub fn kinetic_energy(&self) -> f64 {
        match self.motion {
            BodyMotion::Dynamic => self.state.kinetic_energy(),
            BodyMotion::Prescribed(_) => 0.0,
        }
    }

    /// Removes the force components along constrained axes (and the torque of a locked
    /// rotation), half kicks by `h` (s), then sets the constrained velocity components. Returns
    /// the constraints' work, J.
    fn constrained_kick(&mut self, h: f64) -> f64 {
        let mut work = 0.0;
        (self.state.force, self.state.torque) = self.resultant;
        if self.rotation_locked {
            self.state.torque = D::AngVector::ZERO;
        }
        if self.axes.iter().any(|a| *a != AxisConstraint::Free) {
            let mut f = [0.0; 3];
            for (k, c) in f.iter_mut().enumerate().take(D::N) {
                let fk = self.state.force.get(k);
                *c = match self.axes[k] {
                    AxisConstraint::Free => fk,
                    AxisConstraint::Fixed => 0.0,
                    AxisConstraint::Velocity(u) => {
                        work -= fk * u * h;
                        0.0
                    }
                };
            }
            if let Some(f) = D::Vector::from_components(&f[..D::N]) {
                self.state.force = f;
            }
        }
        self.state.kick(h);
        let before = self.state.kinetic_energy();
        self.constrain();
        work + self.state.kinetic_energy() - before
    }

    fn constrain(&mut self) {
        if self.rotation_locked {
            self.state.angular_momentum = D::AngVector::ZERO;
        }
        if self.axes.iter().all(|a| *a == AxisConstraint::Free) {
            return;
        }
        let mut v = [0.0; 3];
        for (k, c) in v.iter_mut().enumerate().take(D::N) {
            *c = match self.axes[k] {
                AxisConstraint::Free => self.state.velocity.get(k),
                AxisConstraint::Fixed => 0.0,
                AxisConstraint::Velocity(u) => u,
            };
        }
        if let Some(v) = D::Vector::from_components(&v[..D::N]) {
            self.state.velocity = v;
        }
    }

    /// World position of a point given in the body's given frame (relative to the centre of
    /// mass), m.
    pub fn world_point(&self, body_point: D::Vector) -> D::Vector {
        self.state.position + D::rotate(self.state.orientation, self.to_principal(body_point))
    }
}

impl Body<dem_core::D3> {
    /// A free dynamic 3D body of mass `mass` (kg, > 0) whose inertia about the centre of mass
    /// `centre` (m) is the full tensor `tensor` (kg m^2, row-major, symmetric) in the body's
    /// given frame, that frame being at orientation `frame` (given frame -> world). The tensor
    /// is checked (finite; symmetric to 1e-12 of its largest entry; positive definite; each
    /// principal moment at most the sum of the other two, to 1e-12 relative, as any real mass
    /// distribution has) and diagonalised by the cyclic Jacobi method; errors name the entry
    /// or the moment at fault.
    pub fn from_inertia_tensor(
        mass: f64,
        tensor: [[f64; 3]; 3],
        centre: DVec3,
        frame: DQuat,
    ) -> Result<Self, SimulationError> {
        const NAMES: [[&str; 3]; 3] = [
            [
                "body inertia tensor [0][0]",
                "body inertia tensor [0][1]",
                "body inertia tensor [0][2]",
            ],
            [
                "body inertia tensor [1][0]",
                "body inertia tensor [1][1]",
                "body inertia tensor [1][2]",
            ],
            [
                "body inertia tensor [2][0]",
                "body inertia tensor [2][1]",
                "body inertia tensor [2][2]",
            ],
        ];
        let bad = |field: &'static str, value: f64, requirement: &'static str| {
            SimulationError::Core(dem_core::CoreError::InvalidParameter {
                field,
                value,
                requirement,
            })
        };
        let mut scale: f64 = 0.0;
        for (i, row) in tensor.iter().enumerate() {
            for (j, &a) in row.iter().enumerate() {
                dem_core::check_finite(NAMES[i][j], a)?;
                scale = scale.max(a.abs());
            }
        }
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if (tensor[i][j] - tensor[j][i]).abs() > 1e-12 * scale {
                return Err(bad(
                    NAMES[j][i],
                    tensor[j][i],
                    "must equal its transpose entry (the inertia tensor is symmetric)",
                ));
            }
        }
        let sym = dem_clump::SymMat3 {
            xx: tensor[0][0],
            yy: tensor[1][1],
            zz: tensor[2][2],
            xy: 0.5 * (tensor[0][1] + tensor[1][0]),
            xz: 0.5 * (tensor[0][2] + tensor[2][0]),
            yz: 0.5 * (tensor[1][2] + tensor[2][1]),
        };
        let (moments, axes) = sym.eigen();
        if moments[0].is_nan() || moments[0] <= 0.0 {
            return Err(bad(
                "body inertia tensor smallest principal moment",
                moments[0],
                "must be > 0 (the tensor must be positive definite)",
            ));
        }
        if moments[2] > (moments[0] + moments[1]) * (1.0 + 1e-12) {
            return Err(bad(
                "body inertia tensor largest principal moment",
                moments[2],
                "must not exceed the sum of the other two principal moments (triangle inequality)",
            ));
        }
        let principal_axes = DQuat::from_mat3(&axes).normalize();
        let state = RigidBody::<dem_core::D3>::new(
            mass,
            DVec3::from_array(moments),
            centre,
            (frame * principal_axes).normalize(),
        )?;
        let mut b = Body::new(state);
        b.principal_axes = principal_axes;
        Ok(b)
    }
}

/// What the servo holds.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ServoTarget {
    /// A normal force, N.
    Force(f64),
    /// A normal stress, Pa, over an area, m^2 (2D: a length x the world depth).
    Stress {
        /// Target stress, Pa.
        stress: f64,
        /// Loaded area, m^2.
        area: f64,
    },
}

/// A PFC-style servo moving a group of walls along one direction (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Servo<D: Dim> {
    /// The walls moved together; their loads are summed.
    pub walls: Vec<WallRef>,
    /// Unit direction in which the walls move to press harder on the particles.
    pub direction: D::Vector,
    /// The target.
    pub target: ServoTarget,
    /// Relaxation factor alpha of the default gain, in (0, 1]. Default 0.5.
    pub alpha: f64,
    /// A fixed gain, m/(s N), instead of the PFC formula. Default none.
    pub gain: Option<f64>,
    /// Speed limit, m/s.
    pub max_speed: f64,
    /// Normal stiffness per contact for the default gain, N/m; set at `prepare` from the law.
    pub stiffness: f64,
    /// Measured normal force in the last step, N (positive in compression).
    pub measured: f64,
    previous: f64,
}

impl<D: Dim> Servo<D> {
    /// A servo with the PFC default gain (alpha = 0.5) and speed limit `max_speed` (m/s).
    pub fn new(
        walls: Vec<WallRef>,
        direction: D::Vector,
        target: ServoTarget,
        max_speed: f64,
    ) -> Result<Self, SimulationError> {
        check_vector("servo direction", direction)?;
        let len = direction.length();
        if len <= 0.0 || !len.is_finite() {
            return Err(dem_walls::WallError::ZeroLength {
                field: "servo direction",
            }
            .into());
        }
        check_positive("servo max speed", max_speed)?;
        Ok(Self {
            walls,
            direction: direction / len,
            target,
            alpha: 0.5,
            gain: None,
            max_speed,
            stiffness: 0.0,
            measured: 0.0,
            previous: f64::NAN,
        })
    }

    /// The target as a force, N.
    pub fn target_force(&self) -> f64 {
        match self.target {
            ServoTarget::Force(f) => f,
            ServoTarget::Stress { stress, area } => stress * area,
        }
    }
}

/// Energy of the machines booked over one step (see the module docs), J.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct StepEnergy {
    /// Work of constraints, external loads and winches on the bodies and ropes.
    pub work_external: f64,
    /// Rope dissipation.
    pub dissipated_ropes: f64,
}

/// Mesh walls, bodies and servos of a world.
pub(crate) struct Machines<D: Dim, L: ContactLaw<D>> {
    pub meshes: Vec<MeshWall<D>>,
    pub contacts: Vec<MeshContacts<D, L::History>>,
    pub params: Vec<Vec<L::Params>>,
    pub bodies: Vec<Body<D>>,
    pub servos: Vec<Servo<D>>,
    /// Whether each mesh is carried by a body.
    pub carried: Vec<bool>,
    /// Energy booked in the current step (reset by `advance`).
    pub step_energy: StepEnergy,
}

impl<D: Dim, L: ContactLaw<D>> Default for Machines<D, L> {
    fn default() -> Self {
        Self {
            meshes: Vec::new(),
            contacts: Vec::new(),
            params: Vec::new(),
            bodies: Vec::new(),
            servos: Vec::new(),
            carried: Vec::new(),
            step_energy: StepEnergy::default(),
        }
    }
}

impl<D: Dim, L: ContactLaw<D>> Machines<D, L> {
    pub fn rebuild(&mut self, p: &ParticleSet<D>, skin: f64) {
        for (m, c) in self.meshes.iter().zip(self.contacts.iter_mut()) {
            c.rebuild(m, p, skin);
        }
    }

    /// Half kick and drift of the bodies, then every mesh's motion over `dt`; rebuilds the
    /// candidates of a mesh that moved more than half the skin.
    pub fn advance(&mut self, t: f64, dt: f64, p: &ParticleSet<D>, skin: f64) {
        self.step_energy = StepEnergy::default();
        for b in &mut self.bodies {
            match &b.motion {
                BodyMotion::Dynamic => {
                    self.step_energy.work_external += b.constrained_kick(0.5 * dt);
                    // the constant external loads' work over the drift
                    self.step_energy.work_external += (b.external_force.dot(b.state.velocity)
                        + b.external_torque.dot(b.state.omega()))
                        * dt;
                }
                BodyMotion::Prescribed(s) => {
                    let (v, w) = s.at(t);
                    b.state.velocity = v;
                    b.state.set_omega(w);
                }
            }
            let w0 = b.state.omega();
            b.state.drift(dt);
            let moved = b.state.velocity.length() * dt;
            for &m in &b.walls {
                let mesh = &mut self.meshes[m];
                mesh.set_pose(b.state.position, b.state.orientation);
                mesh.velocity = b.state.velocity;
                mesh.omega = b.state.omega();
                self.contacts[m].moved += moved
                    + w0.length().max(mesh.omega.length()) * dt * mesh.geometry.bounding_radius();
            }
        }
        for k in 0..self.meshes.len() {
            if !self.carried[k] {
                let d = self.meshes[k].advance(t, dt);
                self.contacts[k].moved += d;
            }
            if self.contacts[k].moved > 0.5 * skin {
                self.contacts[k].rebuild(&self.meshes[k], p, skin);
            }
        }
    }

    /// Sets the velocities of scheduled meshes and prescribed bodies (and their walls) to the
    /// schedule's at time `t`, so the force evaluation of `prepare` sees the motion the first
    /// step will have.
    pub fn sync_schedules(&mut self, t: f64) {
        for b in &mut self.bodies {
            if let BodyMotion::Prescribed(s) = &b.motion {
                let (v, w) = s.at(t);
                b.state.velocity = v;
                b.state.set_omega(w);
                for &m in &b.walls {
                    self.meshes[m].velocity = v;
                    self.meshes[m].omega = b.state.omega();
                }
            }
        }
        for (k, mesh) in self.meshes.iter_mut().enumerate() {
            if let (false, Some(s)) = (self.carried[k], &mesh.schedule) {
                (mesh.velocity, mesh.omega) = s.at(t);
            }
        }
    }

    /// Whether mesh `k` is carried by a dynamic body (its contacts' work is then internal).
    fn dynamic_meshes(&self) -> Vec<bool> {
        let mut d = vec![false; self.meshes.len()];
        for b in &self.bodies {
            if b.motion == BodyMotion::Dynamic {
                for &m in &b.walls {
                    d[m] = true;
                }
            }
        }
        d
    }

    /// Mesh contact forces onto the particles; the load on each mesh.
    #[allow(clippy::too_many_arguments)]
    pub fn forces<const TRACK: bool>(
        &mut self,
        law: &L,
        p: &mut ParticleSet<D>,
        dt: f64,
        limit: f64,
        step: u64,
        stats: &mut ContactStats,
    ) -> Result<(), SimulationError> {
        let internal = if TRACK && !self.bodies.is_empty() {
            self.dynamic_meshes()
        } else {
            Vec::new()
        };
        for k in 0..self.meshes.len() {
            let mut ms = ContactStats::default();
            let load = mesh_forces::<D, L, TRACK>(
                law,
                &self.params[k],
                &self.meshes[k],
                &mut self.contacts[k],
                p,
                dt,
                &mut ms,
            );
            if ms.worst_ratio > limit {
                let i = ms.worst_index;
                return Err(SimulationError::ExcessiveOverlap {
                    step,
                    particle: p.id[i],
                    other: format!("mesh wall {k}"),
                    overlap: ms.worst_overlap,
                    radius: p.radius[i],
                    limit_fraction: limit,
                });
            }
            if internal.get(k) == Some(&true) {
                // the body's kinetic energy takes this work
                ms.wall_work = 0.0;
            }
            let m = &mut self.meshes[k];
            m.force = load.force;
            m.torque = load.torque;
            m.contacts = load.contacts;
            stats.merge(&ms);
        }
        Ok(())
    }

    /// After the particle forces: body forces and their second half kick, servo velocities for
    /// the next step, time series. `track`: book the machines' energy of the step.
    pub fn finish(
        &mut self,
        t: f64,
        dt: f64,
        gravity: D::Vector,
        walls: &mut [Wall<D>],
        track: bool,
    ) {
        self.body_forces(t, gravity);
        for b in &mut self.bodies {
            if b.motion == BodyMotion::Dynamic {
                if track {
                    for r in &b.ropes {
                        self.step_energy.dissipated_ropes +=
                            (r.tension - r.stiffness * r.stretch) * r.rate * dt;
                        self.step_energy.work_external -= r.tension * r.reel_speed(t) * dt;
                    }
                }
                self.step_energy.work_external += b.constrained_kick(0.5 * dt);
            }
            if b.record {
                b.series.push(BodySample {
                    time: t,
                    position: b.state.position,
                    velocity: b.state.velocity,
                    contact_force: b.contact_force,
                    contact_torque: b.contact_torque,
                    rope_tension: b.ropes.iter().map(|r| r.tension).sum(),
                    force: b.resultant.0,
                    torque: b.resultant.1,
                });
            }
        }
        self.update_servos(dt, walls);
    }

    /// Kinetic energy of the dynamic bodies, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.bodies.iter().map(|b| b.kinetic_energy()).sum()
    }

    /// Potential energy of the dynamic bodies' (scaled) weights, `-m s g . x`, J.
    pub fn potential_energy(&self, gravity: D::Vector) -> f64 {
        self.bodies
            .iter()
            .filter(|b| b.motion == BodyMotion::Dynamic)
            .map(|b| -b.state.mass * b.gravity_scale * gravity.dot(b.state.position))
            .sum()
    }

    /// Elastic energy of the ropes at the last evaluation, `k s^2 / 2`, J.
    pub fn rope_energy(&self) -> f64 {
        self.bodies
            .iter()
            .filter(|b| b.motion == BodyMotion::Dynamic)
            .flat_map(|b| &b.ropes)
            .map(|r| 0.5 * r.stiffness * r.stretch * r.stretch)
            .sum()
    }

    /// Body forces at the current state (contact loads of the last evaluation, ropes, gravity,
    /// external).
    pub fn body_forces(&mut self, t: f64, gravity: D::Vector) {
        for b in &mut self.bodies {
            let mut f = D::Vector::ZERO;
            let mut tq = D::AngVector::ZERO;
            for &m in &b.walls {
                f += self.meshes[m].force;
                tq += self.meshes[m].torque;
            }
            b.contact_force = f;
            b.contact_torque = tq;
            if b.motion == BodyMotion::Dynamic {
                let q = b.state.orientation;
                for k in 0..b.ropes.len() {
                    let arm = D::rotate(q, b.to_principal(b.ropes[k].body_point));
                    let r = &mut b.ropes[k];
                    let d = r.anchor - (b.state.position + arm);
                    let l = d.length();
                    let l0 = (r.rest_length + r.winch_speed * t).max(0.0);
                    r.tension = 0.0;
                    r.stretch = 0.0;
                    r.rate = 0.0;
                    if l > l0 && l > 0.0 {
                        let u = d / l;
                        let ldot = -b.state.point_velocity(arm).dot(u);
                        // the dashpot acts on the stretch rate
                        let sdot = ldot - r.reel_speed(t);
                        let tn = (r.stiffness * (l - l0) + r.damping * sdot).max(0.0);
                        r.tension = tn;
                        r.stretch = l - l0;
                        r.rate = sdot;
                        f += u * tn;
                        tq += D::cross(arm, u * tn);
                    }
                }
                b.state.force = f + gravity * (b.state.mass * b.gravity_scale) + b.external_force;
                b.state.torque = tq + b.external_torque;
                b.resultant = (b.state.force, b.state.torque);
            } else {
                // a prescribed body feels only the contacts (its driver takes the rest)
                b.resultant = (f, tq);
            }
        }
    }

    fn update_servos(&mut self, dt: f64, walls: &mut [Wall<D>]) {
        for s in &mut self.servos {
            let mut measured = 0.0;
            let mut n_c = 0;
            for w in &s.walls {
                let (f, n) = match *w {
                    WallRef::Plain(i) => (walls[i].force, walls[i].contacts),
                    WallRef::Mesh(i) => (self.meshes[i].force, self.meshes[i].contacts),
                };
                measured -= f.dot(s.direction);
                n_c += n;
            }
            // the mean of this step's and the last step's load: the wall's own speed feeds back
            // through the contact dashpots one step later (loop gain G N_c c_n, above 1 for a
            // damped contact at alpha = 0.5), which excites an alternating (period-2) mode;
            // the two-step mean cancels that mode and keeps the loop stable up to twice the gain
            let prev = if s.previous.is_nan() {
                measured
            } else {
                s.previous
            };
            s.previous = measured;
            s.measured = measured;
            let measured = 0.5 * (measured + prev);
            let g = s
                .gain
                .unwrap_or(s.alpha / (s.stiffness * n_c.max(1) as f64 * dt));
            let speed = (g * (s.target_force() - measured)).clamp(-s.max_speed, s.max_speed);
            let v = s.direction * speed;
            for w in &s.walls {
                match *w {
                    WallRef::Plain(i) => walls[i].velocity = v,
                    WallRef::Mesh(i) => self.meshes[i].velocity = v,
                }
            }
        }
    }

    /// Attaches mesh `m` to body `b`: its geometry is re-expressed in the body frame so that
    /// its world placement is unchanged.
    pub fn attach(&mut self, b: usize, m: usize) -> Result<(), SimulationError> {
        let body = &self.bodies[b];
        let mesh = &self.meshes[m];
        let probe = MeshWall::<D>::new(mesh.geometry.clone(), mesh.material)?
            .with_pose(body.state.position, body.state.orientation)?;
        let g = mesh
            .geometry
            .map_vertices(|v| probe.to_local(mesh.point_to_world(v)))?;
        let mesh = &mut self.meshes[m];
        mesh.geometry = Arc::new(g);
        mesh.set_pose(body.state.position, body.state.orientation);
        mesh.schedule = None;
        self.bodies[b].walls.push(m);
        self.carried[m] = true;
        Ok(())
    }
}
