//! Test helpers shared by the integration tests: dimension-generic vector construction and
//! rotation, history rotation, and a small velocity-Verlet integrator of one ball against a
//! fixed flat wall (or, with `m*`, `R*`, the relative coordinate of two balls).
#![allow(dead_code)]

use dem_contact::prelude::*;
use dem_core::prelude::*;

/// Builds vectors and rotations of either dimension from plain numbers.
pub trait TestDim: Dim {
    /// `(a0, a1[, a2])`.
    fn vec(a: [f64; 3]) -> Self::Vector;
    /// 2D: `a2`; 3D: `(a0, a1, a2)`.
    fn ang(a: [f64; 3]) -> Self::AngVector;
    /// 2D: angle `a0`; 3D: rotation vector `a`.
    fn rot(a: [f64; 3]) -> Self::Rotation;
    /// Rotates an angular vector (identity in 2D).
    fn rotate_ang(q: Self::Rotation, w: Self::AngVector) -> Self::AngVector;
    /// A unit vector along `a` (or `up` when `a` is too short).
    fn unit(a: [f64; 3]) -> Self::Vector {
        let v = Self::vec(a);
        let l = v.length();
        if l > 1e-3 {
            v / l
        } else {
            Self::up()
        }
    }
}

impl TestDim for D2 {
    fn vec(a: [f64; 3]) -> DVec2 {
        DVec2::new(a[0], a[1])
    }
    fn ang(a: [f64; 3]) -> f64 {
        a[2]
    }
    fn rot(a: [f64; 3]) -> f64 {
        a[0]
    }
    fn rotate_ang(_q: f64, w: f64) -> f64 {
        w
    }
}

impl TestDim for D3 {
    fn vec(a: [f64; 3]) -> DVec3 {
        DVec3::from_array(a)
    }
    fn ang(a: [f64; 3]) -> DVec3 {
        DVec3::from_array(a)
    }
    fn rot(a: [f64; 3]) -> DQuat {
        DQuat::from_scaled_axis(DVec3::from_array(a))
    }
    fn rotate_ang(q: DQuat, w: DVec3) -> DVec3 {
        q * w
    }
}

/// A history whose single vector can be rotated and compared.
pub trait TestHistory<D: TestDim>: Copy {
    /// The stored vector.
    fn vector(&self) -> D::Vector;
    /// The history rotated by `q`.
    fn rotated(&self, q: D::Rotation) -> Self;
}

impl<D: TestDim> TestHistory<D> for LinearHistory<D> {
    fn vector(&self) -> D::Vector {
        self.shear_force
    }
    fn rotated(&self, q: D::Rotation) -> Self {
        LinearHistory {
            shear_force: D::rotate(q, self.shear_force),
        }
    }
}

impl<D: TestDim> TestHistory<D> for HertzHistory<D> {
    fn vector(&self) -> D::Vector {
        self.shear_displacement
    }
    fn rotated(&self, q: D::Rotation) -> Self {
        HertzHistory {
            shear_displacement: D::rotate(q, self.shear_displacement),
        }
    }
}

/// What one impact measured.
#[derive(Clone, Debug, Default)]
pub struct Impact<D: Dim> {
    /// Time with overlap > 0, s (zero crossings linearly interpolated).
    pub duration: f64,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Largest normal force, N.
    pub max_force: f64,
    /// Velocity after the contact, m/s.
    pub velocity_after: D::Vector,
    /// Largest |E(t) - E(0)| / E(0) of the ledger KE + elastic + dissipated.
    pub energy_error: f64,
    /// Steps in contact.
    pub steps: usize,
}

/// A point mass `m` (kg) of contact radius `r` (m) hits the fixed plane `x . up = 0` from just
/// out of contact with velocity `v0`. Velocity Verlet (kick-drift-kick); the law sees the
/// half-step velocity, as LAMMPS does. For two balls use `m = m*`, `r = R*`: the relative
/// coordinate obeys the same equation. Rotation is not integrated.
pub fn impact<D: Dim, L: ContactLaw<D>>(
    law: &L,
    params: &L::Params,
    m: f64,
    r: f64,
    v0: D::Vector,
    dt: f64,
) -> Impact<D> {
    let up = D::up();
    let mut x = up * r;
    let mut v = v0;
    let mut f = D::Vector::ZERO;
    let mut h = L::History::default();
    let mut dissipated = 0.0;
    let e0 = 0.5 * m * v0.length_squared();
    let mut res = Impact::<D>::default();
    let mut t = 0.0;
    let mut d_prev = 0.0;
    let mut started = false;
    for _ in 0..10_000_000 {
        let elastic_now;
        let vh = v + f * (0.5 * dt / m);
        x += vh * dt;
        t += dt;
        let d = r - x.dot(up);
        if d > 0.0 {
            if !started {
                started = true;
                // entry crossing: interpolate
                res.duration -= t - dt + dt * (-d_prev) / (d - d_prev);
            }
            let input = ContactInput::<D> {
                normal: -up,
                overlap: d,
                relative_velocity: vh,
                relative_omega: D::AngVector::ZERO,
                effective_mass: m,
                effective_radius: r,
                dt,
            };
            let out = law.compute(params, &input, &mut h);
            f = out.force;
            elastic_now = out.elastic_energy;
            dissipated += out.damping_dissipation + out.slip_dissipation + out.rolling_dissipation;
            res.max_overlap = res.max_overlap.max(d);
            res.max_force = res.max_force.max(out.normal_force);
            res.steps += 1;
        } else {
            f = D::Vector::ZERO;
            elastic_now = 0.0;
            if started {
                res.duration += t - dt + dt * d_prev / (d_prev - d);
                v = vh;
                res.velocity_after = v;
                return res;
            }
        }
        v = vh + f * (0.5 * dt / m);
        let e = 0.5 * m * v.length_squared() + elastic_now + dissipated;
        res.energy_error = res.energy_error.max((e - e0).abs() / e0);
        d_prev = d;
    }
    panic!("the contact never ended");
}
