//! Rigid bodies (clumps, buckets): translation by velocity Verlet, rotation by the symmetric
//! NO_SQUISH splitting of [`Dim::free_rotation`].

use crate::IntegratorError;
use dem_core::{check_positive, check_vector, Dim, VecOps};
use serde::{Deserialize, Serialize};

/// The state of one rigid body.
///
/// The rotational state is the *world* angular momentum `L` and the orientation `q` of the
/// principal frame, not the angular velocity: torque changes `L` directly (`dL/dt = T`), a
/// torque-free drift leaves `L` unchanged and turns `q` exactly about each principal axis in
/// turn. This is what makes the scheme right for asymmetric inertia (the angular velocity
/// `w = q I^-1 q^-1 L` then wanders as Euler's equations say it must).
///
/// One velocity-Verlet step: [`RigidBody::kick`]`(dt/2)`, [`RigidBody::drift`]`(dt)`, new
/// force and torque, `kick(dt/2)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct RigidBody<D: Dim> {
    /// Centre of mass, m.
    pub position: D::Vector,
    /// Velocity of the centre of mass, m/s.
    pub velocity: D::Vector,
    /// Orientation: maps the body's principal frame to the world.
    pub orientation: D::Rotation,
    /// Angular momentum about the centre of mass, world frame, kg m^2/s.
    pub angular_momentum: D::AngVector,
    /// Mass, kg.
    pub mass: f64,
    /// 1/mass, 1/kg; 0 holds the translation fixed.
    pub inv_mass: f64,
    /// Principal moments of inertia about the centre of mass, kg m^2 (a scalar in 2D).
    pub principal_inertia: D::AngVector,
    /// Inverse principal moments, 1/(kg m^2); a zero component locks rotation about that axis.
    pub inv_principal_inertia: D::AngVector,
    /// Resultant force on the body, N (set by the caller before each kick).
    pub force: D::Vector,
    /// Resultant torque about the centre of mass, world frame, N m.
    pub torque: D::AngVector,
}

impl<D: Dim> RigidBody<D> {
    /// A body at rest with mass `mass` (kg, > 0), principal moments `principal_inertia`
    /// (kg m^2, each > 0), centre of mass `position` (m) and orientation `orientation`.
    pub fn new(
        mass: f64,
        principal_inertia: D::AngVector,
        position: D::Vector,
        orientation: D::Rotation,
    ) -> Result<Self, IntegratorError> {
        check_positive("rigid body mass", mass)?;
        check_vector("rigid body position", position)?;
        let mut inv = D::AngVector::ZERO.to_vec();
        for (c, v) in inv.iter_mut().enumerate() {
            *v = 1.0 / check_positive("rigid body principal inertia", principal_inertia.get(c))?;
        }
        let inv = D::AngVector::from_components(&inv).unwrap_or(D::AngVector::ZERO);
        Ok(Self {
            position,
            velocity: D::Vector::ZERO,
            orientation,
            angular_momentum: D::AngVector::ZERO,
            mass,
            inv_mass: 1.0 / mass,
            principal_inertia,
            inv_principal_inertia: inv,
            force: D::Vector::ZERO,
            torque: D::AngVector::ZERO,
        })
    }

    /// World angular velocity, rad/s.
    pub fn omega(&self) -> D::AngVector {
        D::body_omega(
            self.orientation,
            self.angular_momentum,
            self.inv_principal_inertia,
        )
    }

    /// The inverse principal moments classified for [`RigidBody::omega_of`] and
    /// [`RigidBody::drift_of`] (valid until `inv_principal_inertia` changes).
    pub fn inertia_class(&self) -> D::Inertia {
        D::classify_inertia(self.inv_principal_inertia)
    }

    /// [`RigidBody::omega`] with the body's [`RigidBody::inertia_class`] (the same bits).
    #[inline]
    pub fn omega_of(&self, inertia: D::Inertia) -> D::AngVector {
        D::body_omega_of(self.orientation, self.angular_momentum, inertia)
    }

    /// Sets the world angular velocity (rad/s), i.e. `L = q I q^-1 w`.
    pub fn set_omega(&mut self, w: D::AngVector) {
        self.angular_momentum =
            D::body_angular_momentum(self.orientation, w, self.principal_inertia);
    }

    /// Velocity (m/s) of the body point at world offset `r` (m) from the centre of mass.
    pub fn point_velocity(&self, r: D::Vector) -> D::Vector {
        self.velocity + D::ang_cross(self.omega(), r)
    }

    /// `v += F/m h`, `L += T h` (`h` is usually dt/2, s).
    pub fn kick(&mut self, h: f64) {
        self.velocity += self.force * (self.inv_mass * h);
        self.angular_momentum += self.torque * h;
    }

    /// `x += v dt`, and the torque-free rotation of `q` over `dt` (s).
    pub fn drift(&mut self, dt: f64) {
        self.position += self.velocity * dt;
        self.orientation = D::free_rotation(
            self.orientation,
            self.angular_momentum,
            self.inv_principal_inertia,
            dt,
        );
    }

    /// [`RigidBody::drift`] with the body's [`RigidBody::inertia_class`] (the same bits).
    #[inline]
    pub fn drift_of(&mut self, dt: f64, inertia: D::Inertia) {
        self.position += self.velocity * dt;
        self.orientation =
            D::free_rotation_of(self.orientation, self.angular_momentum, inertia, dt);
    }

    /// Translational plus rotational kinetic energy, J: `m v^2 / 2 + L . w / 2`.
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.velocity.dot(self.velocity)
            + 0.5 * self.angular_momentum.dot(self.omega())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{D2, D3};
    use glam::{DQuat, DVec2, DVec3};

    #[test]
    fn constant_force_and_torque_are_integrated_exactly_in_2d() {
        // x = F t^2 / 2m, theta = T t^2 / 2I: velocity Verlet is exact for constant loads
        let mut b = RigidBody::<D2>::new(2.0, 0.5, DVec2::ZERO, 0.0).unwrap();
        b.force = DVec2::new(4.0, 0.0);
        b.torque = 1.0;
        let dt = 1e-2;
        for _ in 0..100 {
            b.kick(0.5 * dt);
            b.drift(dt);
            b.kick(0.5 * dt);
        }
        assert!((b.position.x - 1.0).abs() < 1e-12);
        assert!((b.orientation - 1.0).abs() < 1e-12);
        assert!((b.omega() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_refused_by_name() {
        let e = RigidBody::<D3>::new(
            1.0,
            DVec3::new(1.0, -1.0, 1.0),
            DVec3::ZERO,
            DQuat::IDENTITY,
        )
        .unwrap_err();
        assert!(e.to_string().contains("principal inertia"), "{e}");
        let e = RigidBody::<D3>::new(0.0, DVec3::ONE, DVec3::ZERO, DQuat::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("mass"), "{e}");
    }

    #[test]
    fn omega_round_trips_through_angular_momentum() {
        let q = DQuat::from_axis_angle(DVec3::new(0.2, 1.0, -0.4).normalize(), 1.1);
        let mut b = RigidBody::<D3>::new(1.0, DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO, q).unwrap();
        let w = DVec3::new(0.5, -1.0, 2.0);
        b.set_omega(w);
        assert!((b.omega() - w).length() < 1e-14);
        // E = w . I w / 2 in the body frame
        let wb = q.inverse() * w;
        let e = 0.5 * (wb * wb * DVec3::new(1.0, 2.0, 3.0)).element_sum();
        assert!((b.kinetic_energy() - e).abs() < 1e-14);
    }
}
