//! The [`Dim`] trait: one source for 2D discs and 3D spheres.

use glam::{DQuat, DVec2, DVec3};
use serde::{de::DeserializeOwned, Serialize};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Arithmetic shared by linear vectors (`DVec2`, `DVec3`) and angular vectors (`f64` in 2D,
/// `DVec3` in 3D), so generic code can treat a 2D spin and a 3D spin alike.
pub trait VecOps:
    Copy
    + Debug
    + Default
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
    + Serialize
    + DeserializeOwned
{
    /// Number of components (1, 2 or 3).
    const COMPONENTS: usize;
    /// The zero vector.
    const ZERO: Self;
    /// Scalar product.
    fn dot(self, other: Self) -> f64;
    /// Squared Euclidean norm.
    #[inline]
    fn length_squared(self) -> f64 {
        self.dot(self)
    }
    /// Euclidean norm.
    #[inline]
    fn length(self) -> f64 {
        self.length_squared().sqrt()
    }
    /// True when every component is finite.
    fn is_finite_vec(self) -> bool;
    /// Component-wise product.
    fn mul_elem(self, other: Self) -> Self;
    /// Component-wise sign: +1, -1, or 0 for an exact zero (PFC local damping needs sign(0) = 0).
    fn sign_or_zero(self) -> Self;
    /// Component-wise absolute value.
    fn abs_elem(self) -> Self;
    /// Component `i` (0-based); panics if `i >= COMPONENTS` (a programming error, not user input).
    fn get(self, i: usize) -> f64;
    /// Builds from components; `None` when the slice length is not `COMPONENTS`.
    fn from_components(c: &[f64]) -> Option<Self>;
    /// The components as a `Vec` (for reports and CSV).
    fn to_vec(self) -> Vec<f64> {
        (0..Self::COMPONENTS).map(|i| self.get(i)).collect()
    }
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl VecOps for f64 {
    const COMPONENTS: usize = 1;
    const ZERO: Self = 0.0;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        self * o
    }
    fn is_finite_vec(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn mul_elem(self, o: Self) -> Self {
        self * o
    }
    #[inline]
    fn sign_or_zero(self) -> Self {
        sgn(self)
    }
    #[inline]
    fn abs_elem(self) -> Self {
        self.abs()
    }
    fn get(self, i: usize) -> f64 {
        assert!(i == 0, "component {i} of a scalar");
        self
    }
    fn from_components(c: &[f64]) -> Option<Self> {
        (c.len() == 1).then(|| c[0])
    }
}

impl VecOps for DVec2 {
    const COMPONENTS: usize = 2;
    const ZERO: Self = DVec2::ZERO;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        DVec2::dot(self, o)
    }
    fn is_finite_vec(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn mul_elem(self, o: Self) -> Self {
        self * o
    }
    #[inline]
    fn sign_or_zero(self) -> Self {
        DVec2::new(sgn(self.x), sgn(self.y))
    }
    #[inline]
    fn abs_elem(self) -> Self {
        self.abs()
    }
    fn get(self, i: usize) -> f64 {
        self[i]
    }
    fn from_components(c: &[f64]) -> Option<Self> {
        (c.len() == 2).then(|| DVec2::new(c[0], c[1]))
    }
}

impl VecOps for DVec3 {
    const COMPONENTS: usize = 3;
    const ZERO: Self = DVec3::ZERO;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    fn is_finite_vec(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn mul_elem(self, o: Self) -> Self {
        self * o
    }
    #[inline]
    fn sign_or_zero(self) -> Self {
        DVec3::new(sgn(self.x), sgn(self.y), sgn(self.z))
    }
    #[inline]
    fn abs_elem(self) -> Self {
        self.abs()
    }
    fn get(self, i: usize) -> f64 {
        self[i]
    }
    fn from_components(c: &[f64]) -> Option<Self> {
        (c.len() == 3).then(|| DVec3::new(c[0], c[1], c[2]))
    }
}

/// An orientation: a rotation angle in 2D (radians, counter-clockwise positive), a unit
/// quaternion mapping body to world in 3D.
pub trait Rotation:
    Copy + Debug + PartialEq + Send + Sync + 'static + Serialize + DeserializeOwned
{
    /// No rotation.
    const IDENTITY: Self;
}

impl Rotation for f64 {
    const IDENTITY: Self = 0.0;
}

impl Rotation for DQuat {
    const IDENTITY: Self = DQuat::IDENTITY;
}

/// A spatial dimension. Implemented by [`D2`] and [`D3`]; `DVec2`/`DVec3` appear only in
/// those two impls, so everything written against `Dim` runs in both.
pub trait Dim: Copy + Clone + Debug + Default + PartialEq + Send + Sync + 'static {
    /// 2 or 3.
    const N: usize;
    /// Linear vectors: positions (m), velocities (m/s), forces (N).
    type Vector: VecOps;
    /// Angular vectors: spins (rad/s), torques (N m). A scalar in 2D (counter-clockwise
    /// positive about +z), a vector in 3D.
    type AngVector: VecOps;
    /// Orientation (see [`Rotation`]).
    type Rotation: Rotation;

    /// `a x b`: the torque of force `b` applied at lever arm `a` (2D: the z component).
    fn cross(a: Self::Vector, b: Self::Vector) -> Self::AngVector;
    /// `w x r`: the velocity of a point at offset `r` on a body spinning at `w`.
    fn ang_cross(w: Self::AngVector, r: Self::Vector) -> Self::Vector;
    /// Rotates a body-frame vector into the world frame.
    fn rotate(q: Self::Rotation, v: Self::Vector) -> Self::Vector;
    /// A rotation prepared for rotating many vectors: 2D its sine and cosine, 3D its matrix.
    type Frame: Copy + Send + Sync;
    /// Prepares `q` for [`Dim::rotate_in`].
    fn frame(q: Self::Rotation) -> Self::Frame;
    /// Rotates a body-frame vector into the world frame with a prepared rotation (the same
    /// rotation as [`Dim::rotate`], to rounding; in 2D the same bits).
    fn rotate_in(f: &Self::Frame, v: Self::Vector) -> Self::Vector;
    /// Rotates a world angular vector into the body frame.
    fn inverse_rotate_ang(q: Self::Rotation, w: Self::AngVector) -> Self::AngVector;
    /// Advances an orientation by a constant spin `w` (rad/s) over `dt` (s) with the exact
    /// exponential map (unit quaternion kept normalised in 3D).
    fn integrate_rotation(q: Self::Rotation, w: Self::AngVector, dt: f64) -> Self::Rotation;
    /// Torque-free rotation over `dt` (s) of a rigid body with world angular momentum
    /// `l_world` (kg m^2/s, constant in a torque-free drift) and inverse principal moments
    /// `inv_principal` (1/(kg m^2); 0 locks rotation about that principal axis). `q` maps the
    /// body's principal frame to the world.
    ///
    /// 2D: `q + L/I dt`, exact. 3D: the symmetric splitting of Dullweber, Leimkuhler &
    /// McLachlan (1997, J. Chem. Phys. 107, 5840), the rotation part of NO_SQUISH (Miller et
    /// al. 2002): `R1(dt/2) R2(dt/2) R3(dt) R2(dt/2) R1(dt/2)`, each `Rk` the exact free rotation
    /// about principal axis k alone. Second order, symplectic, time-reversible; it conserves the
    /// world angular momentum to round-off and keeps the kinetic energy error bounded, for any
    /// (asymmetric) inertia. A symmetric top (two inverse moments equal within 1e-12 relative:
    /// every clump of two spheres or of spheres on a line, a regular tetrahedron, a sphere) takes
    /// the exact solution instead, `q(dt) = exp(a L dt) q exp((c - a) (L . n) dt e_k)` (`a` the
    /// two equal inverse moments, `c` the third, about body axis `e_k`, `n = q e_k`): a rotation
    /// about `L` in the world and a spin about the symmetry axis in the body, cheaper than the
    /// five sub-rotations and without their splitting error.
    fn free_rotation(
        q: Self::Rotation,
        l_world: Self::AngVector,
        inv_principal: Self::AngVector,
        dt: f64,
    ) -> Self::Rotation;
    /// World angular velocity (rad/s) of a body with orientation `q`, world angular momentum
    /// `l_world` and inverse principal moments `inv_principal`: `q (I^-1 (q^-1 L))`.
    fn body_omega(
        q: Self::Rotation,
        l_world: Self::AngVector,
        inv_principal: Self::AngVector,
    ) -> Self::AngVector;
    /// A body's inverse principal moments classified once, for [`Dim::free_rotation_of`] and
    /// [`Dim::body_omega_of`] (the classification never changes while the moments do not):
    /// 2D the inverse moment itself, 3D a [`Rotor`].
    type Inertia: Copy + Send + Sync + std::fmt::Debug + PartialEq;
    /// Classifies inverse principal moments `inv_principal` (1/(kg m^2)) for
    /// [`Dim::free_rotation_of`] and [`Dim::body_omega_of`].
    fn classify_inertia(inv_principal: Self::AngVector) -> Self::Inertia;
    /// [`Dim::free_rotation`] with the inverse moments classified by [`Dim::classify_inertia`]
    /// (the same bits).
    fn free_rotation_of(
        q: Self::Rotation,
        l_world: Self::AngVector,
        inertia: Self::Inertia,
        dt: f64,
    ) -> Self::Rotation;
    /// [`Dim::body_omega`] with the inverse moments classified by [`Dim::classify_inertia`]
    /// (the same bits).
    fn body_omega_of(
        q: Self::Rotation,
        l_world: Self::AngVector,
        inertia: Self::Inertia,
    ) -> Self::AngVector;
    /// World angular momentum (kg m^2/s) of a body with orientation `q`, principal moments
    /// `principal` and world angular velocity `omega`: `q (I (q^-1 w))`.
    fn body_angular_momentum(
        q: Self::Rotation,
        omega: Self::AngVector,
        principal: Self::AngVector,
    ) -> Self::AngVector;
    /// The unit vector "up", opposite to gravity by default: +y in 2D, +z in 3D.
    fn up() -> Self::Vector;
    /// Volume of a ball (m^3): a sphere 4/3 pi r^3, or a disc of out-of-plane depth `depth`
    /// (m), pi r^2 depth. `depth` is ignored in 3D.
    fn ball_volume(radius: f64, depth: f64) -> f64;
    /// `I = factor * m * r^2` about a centroidal axis: 2/5 for a solid sphere, 1/2 for a disc
    /// (a cylinder spinning about its axis).
    const BALL_INERTIA_FACTOR: f64;
    /// Builds a linear vector from x, y (and z in 3D; ignored in 2D).
    fn vector(x: f64, y: f64, z: f64) -> Self::Vector;
    /// The 3D embedding of a vector (z = 0 in 2D), for output.
    fn to_3d(v: Self::Vector) -> DVec3;
    /// The 3D embedding of an angular vector (about +z in 2D), for output.
    fn ang_to_3d(w: Self::AngVector) -> DVec3;
}

/// Two dimensions: discs in the x-y plane with an out-of-plane depth.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct D2;

/// Three dimensions: spheres.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct D3;

impl Dim for D2 {
    const N: usize = 2;
    type Vector = DVec2;
    type AngVector = f64;
    type Rotation = f64;
    const BALL_INERTIA_FACTOR: f64 = 0.5;

    #[inline]
    fn cross(a: DVec2, b: DVec2) -> f64 {
        a.x * b.y - a.y * b.x
    }
    #[inline]
    fn ang_cross(w: f64, r: DVec2) -> DVec2 {
        DVec2::new(-w * r.y, w * r.x)
    }
    #[inline]
    fn rotate(q: f64, v: DVec2) -> DVec2 {
        let (s, c) = q.sin_cos();
        DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }
    type Frame = (f64, f64);
    #[inline]
    fn frame(q: f64) -> (f64, f64) {
        q.sin_cos()
    }
    #[inline]
    fn rotate_in(&(s, c): &(f64, f64), v: DVec2) -> DVec2 {
        DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }
    #[inline]
    fn inverse_rotate_ang(_q: f64, w: f64) -> f64 {
        w
    }
    #[inline]
    fn integrate_rotation(q: f64, w: f64, dt: f64) -> f64 {
        q + w * dt
    }
    fn free_rotation(q: f64, l_world: f64, inv_principal: f64, dt: f64) -> f64 {
        q + l_world * inv_principal * dt
    }
    fn body_omega(_q: f64, l_world: f64, inv_principal: f64) -> f64 {
        l_world * inv_principal
    }
    type Inertia = f64;
    #[inline]
    fn classify_inertia(inv_principal: f64) -> f64 {
        inv_principal
    }
    #[inline]
    fn free_rotation_of(q: f64, l_world: f64, inv_principal: f64, dt: f64) -> f64 {
        q + l_world * inv_principal * dt
    }
    #[inline]
    fn body_omega_of(_q: f64, l_world: f64, inv_principal: f64) -> f64 {
        l_world * inv_principal
    }
    fn body_angular_momentum(_q: f64, omega: f64, principal: f64) -> f64 {
        omega * principal
    }
    fn up() -> DVec2 {
        DVec2::Y
    }
    fn ball_volume(radius: f64, depth: f64) -> f64 {
        std::f64::consts::PI * radius * radius * depth
    }
    fn vector(x: f64, y: f64, _z: f64) -> DVec2 {
        DVec2::new(x, y)
    }
    fn to_3d(v: DVec2) -> DVec3 {
        v.extend(0.0)
    }
    fn ang_to_3d(w: f64) -> DVec3 {
        DVec3::new(0.0, 0.0, w)
    }
}

/// The kind of a body's inertia that has a closed-form torque-free rotation
/// ([`D3::symmetric_top`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Top {
    /// All three inverse principal moments equal (1/(kg m^2)).
    Spherical(f64),
    /// Two inverse moments equal (`a`, 1/(kg m^2)), the third (`c`) about body axis `axis`.
    Symmetric {
        /// The symmetry axis: 0, 1 or 2 of the principal frame.
        axis: usize,
        /// The two equal inverse moments (their mean), 1/(kg m^2).
        a: f64,
        /// The inverse moment about the symmetry axis, 1/(kg m^2).
        c: f64,
    },
}

/// The inverse principal moments of a 3D body classified once ([`Dim::classify_inertia`]):
/// a spherical or symmetric top ([`D3::symmetric_top`]), or an asymmetric body.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Rotor {
    /// A spherical or symmetric top: the closed-form free rotation.
    Top(Top),
    /// Asymmetric inverse principal moments (1/(kg m^2)): the NO_SQUISH splitting.
    Asymmetric(DVec3),
}

impl D3 {
    /// Whether inverse principal moments `inv` (1/(kg m^2)) make a spherical or a symmetric
    /// top: two moments count as equal when they differ by at most 1e-12 of the larger (a
    /// template's symmetric moments agree to a few units in the last place). `None`: asymmetric.
    #[inline]
    pub fn symmetric_top(inv: DVec3) -> Option<Top> {
        let eq = |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(y.abs());
        let (e01, e12, e02) = (eq(inv.x, inv.y), eq(inv.y, inv.z), eq(inv.x, inv.z));
        if e01 && e12 && e02 {
            Some(Top::Spherical((inv.x + inv.y + inv.z) / 3.0))
        } else if e12 {
            Some(Top::Symmetric {
                axis: 0,
                a: 0.5 * (inv.y + inv.z),
                c: inv.x,
            })
        } else if e02 {
            Some(Top::Symmetric {
                axis: 1,
                a: 0.5 * (inv.x + inv.z),
                c: inv.y,
            })
        } else if e01 {
            Some(Top::Symmetric {
                axis: 2,
                a: 0.5 * (inv.x + inv.y),
                c: inv.z,
            })
        } else {
            None
        }
    }

    /// Body axis `k` (0, 1, 2) of the unit quaternion `q` in the world: column `k` of its
    /// rotation matrix.
    #[inline]
    pub fn body_axis(q: DQuat, k: usize) -> DVec3 {
        let (x, y, z, w) = (q.x, q.y, q.z, q.w);
        match k {
            0 => DVec3::new(
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y + w * z),
                2.0 * (x * z - w * y),
            ),
            1 => DVec3::new(
                2.0 * (x * y - w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z + w * x),
            ),
            _ => DVec3::new(
                2.0 * (x * z + w * y),
                2.0 * (y * z - w * x),
                1.0 - 2.0 * (x * x + y * y),
            ),
        }
    }

    /// The five-sub-rotation splitting of [`Dim::free_rotation`] (NO_SQUISH's rotation part)
    /// for any inertia: second order in `dt` (s). `free_rotation` takes it for asymmetric bodies.
    pub fn no_squish(q: DQuat, l_world: DVec3, inv_principal: DVec3, dt: f64) -> DQuat {
        let mut q = q;
        let mut l = q.inverse() * l_world;
        let h = 0.5 * dt;
        for (axis, t) in [(0, h), (1, h), (2, dt), (1, h), (0, h)] {
            // free rotation about body axis `axis` at rate w = L_k / I_k: the body turns by
            // +w t about the axis, so its body-frame angular momentum turns by -w t
            let angle = l[axis] * inv_principal[axis] * t;
            if angle == 0.0 {
                continue;
            }
            // one sine and cosine of the half angle serve the quaternion and, by the double
            // angle formulas, the rotation of L
            let (sh, ch) = D3::small_sin_cos(0.5 * angle);
            let (s, c) = (2.0 * sh * ch, (ch - sh) * (ch + sh));
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let (la, lb) = (l[a], l[b]);
            l[a] = c * la + s * lb;
            l[b] = -s * la + c * lb;
            q = D3::mul_axis(q, axis, sh, ch);
        }
        D3::unit(q)
    }

    /// `q (sh e_axis + ch)`: the Hamilton product of `q` with the quaternion of a rotation about
    /// its body axis `axis` (0, 1, 2) whose half angle has sine `sh` and cosine `ch`.
    #[inline]
    pub fn mul_axis(q: DQuat, axis: usize, sh: f64, ch: f64) -> DQuat {
        let (v, w) = (DVec3::new(q.x, q.y, q.z), q.w);
        let (x, y, z, w) = match axis {
            0 => (
                ch * v.x + sh * w,
                ch * v.y + sh * v.z,
                ch * v.z - sh * v.y,
                ch * w - sh * v.x,
            ),
            1 => (
                ch * v.x - sh * v.z,
                ch * v.y + sh * w,
                ch * v.z + sh * v.x,
                ch * w - sh * v.y,
            ),
            _ => (
                ch * v.x + sh * v.y,
                ch * v.y - sh * v.x,
                ch * v.z + sh * w,
                ch * w - sh * v.z,
            ),
        };
        DQuat::from_xyzw(x, y, z, w)
    }

    /// `q` brought back to unit length. A rotation step leaves a unit quaternion's squared
    /// length within a few units of the last place of 1 (`n2 = 1 + e`); there one Newton step
    /// of the inverse square root from 1, `1 - e/2`, is exact to `3 e^2 / 8` (below 4e-19 for
    /// `|e| < 1e-9`, far under the last place) and needs neither the square root nor the
    /// division of [`DQuat::normalize`], whose latency led the clump drift's profile. Farther
    /// from unit length, `normalize`.
    #[inline]
    pub fn unit(q: DQuat) -> DQuat {
        let e = q.length_squared() - 1.0;
        if e.abs() < 1e-9 {
            q * (1.0 - 0.5 * e)
        } else {
            q.normalize()
        }
    }

    /// The exponential map of a rotation vector `theta` (rad) as a unit quaternion.
    ///
    /// For the small angles of one time step (|theta| < 1e-2 rad) the Taylor series
    /// `(cos(a/2), sin(a/2) theta/a)` to `a^4` is used: its truncation error is below 1e-13,
    /// and it needs no trigonometric call in the hot drift loop.
    #[inline]
    pub fn quat_exp(theta: DVec3) -> DQuat {
        let a2 = theta.length_squared();
        if a2 < 1e-4 {
            // cos(a/2) = 1 - a^2/8 + a^4/384; sin(a/2)/a = 1/2 - a^2/48 + a^4/3840
            // (Horner with the reciprocal factorials: multiplications, no divisions)
            let c = 1.0 + a2 * (-1.0 / 8.0 + a2 * (1.0 / 384.0));
            let s = 0.5 + a2 * (-1.0 / 48.0 + a2 * (1.0 / 3840.0));
            DQuat::from_xyzw(theta.x * s, theta.y * s, theta.z * s, c)
        } else {
            let angle = a2.sqrt();
            DQuat::from_axis_angle(theta / angle, angle)
        }
    }
    /// `(sin x, cos x)` of an angle `x` (rad): for |x| < 1e-2 (the rotations of one time
    /// step) the Taylor series to x^7 and x^8, whose truncation error (below x^9/9! and
    /// x^10/10!, 3e-24 and 3e-27) is far under one unit in the last place, without a call to the
    /// trigonometric library; above, `f64::sin_cos`.
    #[inline]
    pub fn small_sin_cos(x: f64) -> (f64, f64) {
        if x.abs() < 1e-2 {
            let x2 = x * x;
            // Horner with the reciprocal factorials (multiplications, no divisions)
            const S3: f64 = -1.0 / 6.0;
            const S5: f64 = 1.0 / 120.0;
            const S7: f64 = -1.0 / 5040.0;
            const C4: f64 = 1.0 / 24.0;
            const C6: f64 = -1.0 / 720.0;
            const C8: f64 = 1.0 / 40320.0;
            let s = x + x * x2 * (S3 + x2 * (S5 + x2 * S7));
            let c = 1.0 + x2 * (-0.5 + x2 * (C4 + x2 * (C6 + x2 * C8)));
            (s, c)
        } else {
            x.sin_cos()
        }
    }
}

impl Dim for D3 {
    const N: usize = 3;
    type Vector = DVec3;
    type AngVector = DVec3;
    type Rotation = DQuat;
    const BALL_INERTIA_FACTOR: f64 = 0.4;

    #[inline]
    fn cross(a: DVec3, b: DVec3) -> DVec3 {
        a.cross(b)
    }
    #[inline]
    fn ang_cross(w: DVec3, r: DVec3) -> DVec3 {
        w.cross(r)
    }
    #[inline]
    fn rotate(q: DQuat, v: DVec3) -> DVec3 {
        q * v
    }
    type Frame = glam::DMat3;
    #[inline]
    fn frame(q: DQuat) -> glam::DMat3 {
        glam::DMat3::from_quat(q)
    }
    #[inline]
    fn rotate_in(f: &glam::DMat3, v: DVec3) -> DVec3 {
        *f * v
    }
    #[inline]
    fn inverse_rotate_ang(q: DQuat, w: DVec3) -> DVec3 {
        q.inverse() * w
    }
    #[inline]
    fn integrate_rotation(q: DQuat, w: DVec3, dt: f64) -> DQuat {
        D3::unit(D3::quat_exp(w * dt) * q)
    }
    fn free_rotation(q: DQuat, l_world: DVec3, inv_principal: DVec3, dt: f64) -> DQuat {
        D3::free_rotation_of(q, l_world, D3::classify_inertia(inv_principal), dt)
    }
    fn body_omega(q: DQuat, l_world: DVec3, inv_principal: DVec3) -> DVec3 {
        D3::body_omega_of(q, l_world, D3::classify_inertia(inv_principal))
    }
    type Inertia = Rotor;
    #[inline]
    fn classify_inertia(inv_principal: DVec3) -> Rotor {
        match D3::symmetric_top(inv_principal) {
            Some(top) => Rotor::Top(top),
            None => Rotor::Asymmetric(inv_principal),
        }
    }
    #[inline]
    fn free_rotation_of(q: DQuat, l_world: DVec3, inertia: Rotor, dt: f64) -> DQuat {
        match inertia {
            Rotor::Top(Top::Spherical(a)) => D3::unit(D3::quat_exp(l_world * (a * dt)) * q),
            Rotor::Top(Top::Symmetric { axis, a, c }) => {
                let n = D3::body_axis(q, axis);
                let spin = (c - a) * l_world.dot(n) * dt;
                let (sh, ch) = D3::small_sin_cos(0.5 * spin);
                D3::unit(D3::mul_axis(
                    D3::quat_exp(l_world * (a * dt)) * q,
                    axis,
                    sh,
                    ch,
                ))
            }
            Rotor::Asymmetric(inv_principal) => D3::no_squish(q, l_world, inv_principal, dt),
        }
    }
    // always: the clump stages call it once per body and stage, and a call (with the
    // classified inertia passed through memory) took 11 % of a clump scene's step (perf)
    #[inline(always)]
    fn body_omega_of(q: DQuat, l_world: DVec3, inertia: Rotor) -> DVec3 {
        match inertia {
            Rotor::Top(Top::Spherical(a)) => l_world * a,
            // w = a L + (c - a) (L . n) n, n the symmetry axis in the world
            Rotor::Top(Top::Symmetric { axis, a, c }) => {
                let n = D3::body_axis(q, axis);
                l_world * a + n * ((c - a) * l_world.dot(n))
            }
            Rotor::Asymmetric(inv_principal) => q * ((q.inverse() * l_world) * inv_principal),
        }
    }
    fn body_angular_momentum(q: DQuat, omega: DVec3, principal: DVec3) -> DVec3 {
        q * ((q.inverse() * omega) * principal)
    }
    fn up() -> DVec3 {
        DVec3::Z
    }
    fn ball_volume(radius: f64, _depth: f64) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * radius * radius * radius
    }
    fn vector(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }
    fn to_3d(v: DVec3) -> DVec3 {
        v
    }
    fn ang_to_3d(w: DVec3) -> DVec3 {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Which inertias are tops: equal within 1e-12 relative, and which axis is the odd one.
    #[test]
    fn symmetric_tops_are_recognised() {
        let s = 1.0 + 4e-16; // one unit in the last place, as a template's moments can differ
        assert_eq!(
            D3::symmetric_top(DVec3::new(2.0, 2.0 * s, 2.0)),
            Some(Top::Spherical((2.0 + 2.0 * s + 2.0) / 3.0))
        );
        for (inv, axis) in [
            (DVec3::new(3.0, 1.0, 1.0 * s), 0),
            (DVec3::new(1.0, 3.0, 1.0), 1),
            (DVec3::new(1.0, 1.0, 3.0), 2),
        ] {
            match D3::symmetric_top(inv) {
                Some(Top::Symmetric { axis: k, c, .. }) => {
                    assert_eq!((k, c), (axis, 3.0), "{inv:?}")
                }
                t => panic!("{inv:?}: {t:?}"),
            }
        }
        assert_eq!(D3::symmetric_top(DVec3::new(1.0, 1.0 + 1e-9, 3.0)), None);
        // locked rotation (inverse moment 0) about two axes: a top about the third
        assert!(matches!(
            D3::symmetric_top(DVec3::new(0.0, 0.0, 5.0)),
            Some(Top::Symmetric { axis: 2, .. })
        ));
    }

    /// The closed-form rotation of a symmetric top is the limit of the (second-order) NO_SQUISH
    /// splitting: over 1 s of a fast, tumbling top, the splitting's orientation error against
    /// the closed form (one call) falls by 4x (3.9-4.1) per halving of dt and is below 1e-6 at
    /// dt = 1/1600 s. Its world angular velocity equals the general `q I^-1 q^-1 L` to 1e-14.
    #[test]
    fn symmetric_top_rotation_is_the_splittings_limit() {
        let q0 = DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.9);
        let l = DVec3::new(0.3, -0.7, 1.1);
        for inv in [
            DVec3::new(2.5, 1.0, 1.0),
            DVec3::new(1.0, 0.4, 1.0),
            DVec3::new(0.7, 0.7, 3.0),
        ] {
            let exact = D3::free_rotation(q0, l, inv, 1.0);
            let mut errors = Vec::new();
            for n in [200usize, 400, 800, 1600] {
                let dt = 1.0 / n as f64;
                let mut q = q0;
                for _ in 0..n {
                    q = D3::no_squish(q, l, inv, dt);
                }
                // the angle of the rotation between the two (rad): 2 asin |vector part|
                let d = exact.inverse() * q;
                errors.push(2.0 * DVec3::new(d.x, d.y, d.z).length().min(1.0).asin());
            }
            for w in errors.windows(2) {
                let ratio = w[0] / w[1];
                assert!((3.9..4.1).contains(&ratio), "{inv:?}: {errors:?}");
            }
            assert!(errors[3] < 1e-6, "{inv:?}: {errors:?}");
            let general = q0 * ((q0.inverse() * l) * inv);
            assert!(
                (D3::body_omega(q0, l, inv) - general).length() < 1e-14,
                "{inv:?}"
            );
            // a spherical body turns about L at |L| / I
            let sph = D3::free_rotation(q0, l, DVec3::splat(inv.x), 1.0);
            let want = DQuat::from_axis_angle(l.normalize(), l.length() * inv.x) * q0;
            assert!(sph.dot(want).abs() > 1.0 - 1e-15);
        }
    }

    #[test]
    fn cross_2d_is_z_of_3d_cross() {
        let a = DVec2::new(1.5, -0.3);
        let b = DVec2::new(0.2, 2.0);
        assert_eq!(D2::cross(a, b), a.extend(0.0).cross(b.extend(0.0)).z);
        let w = 0.7;
        let v3 = DVec3::new(0.0, 0.0, w).cross(a.extend(0.0));
        assert!((D2::ang_cross(w, a) - v3.truncate()).length() < 1e-15);
    }

    #[test]
    fn quaternion_integration_matches_axis_angle() {
        let w = DVec3::new(0.0, 0.0, 2.0);
        let q = D3::integrate_rotation(DQuat::IDENTITY, w, 0.25);
        let v = D3::rotate(q, DVec3::X);
        assert!((v - DVec3::new(0.5f64.cos(), 0.5f64.sin(), 0.0)).length() < 1e-14);
        let tiny = D3::integrate_rotation(DQuat::IDENTITY, DVec3::new(1e-14, 0.0, 0.0), 1.0);
        assert!((tiny.length() - 1.0).abs() < 1e-15);
        // the Taylor branch agrees with the trigonometric one near its switch-over
        for a in [1e-6, 1e-3, 9.9e-3] {
            let t = DVec3::new(0.3, -0.5, 0.8).normalize() * a;
            let exact = DQuat::from_axis_angle(t / a, a);
            let q = D3::quat_exp(t);
            assert!(
                (q - exact).length() < 1e-15,
                "angle {a}: {q:?} vs {exact:?}"
            );
        }
    }

    /// `D3::unit` agrees with `normalize` within 2 units of the last place for quaternions a
    /// few units of the last place off unit length (the Newton branch), equals it farther off,
    /// and keeps a NaN (so the drift's non-finite check still fires).
    #[test]
    fn unit_renormalises_like_normalize() {
        let base = DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.5).normalize(), 0.7);
        for k in -8i32..=8 {
            let q = base * (1.0 + k as f64 * f64::EPSILON);
            let (a, b) = (D3::unit(q), q.normalize());
            assert!(
                (a - b).length() <= 2.0 * f64::EPSILON,
                "{k}: {a:?} vs {b:?}"
            );
            assert!(
                (a.length_squared() - 1.0).abs() <= 4.0 * f64::EPSILON,
                "{k}"
            );
        }
        let far = base * 1.5;
        assert_eq!(D3::unit(far), far.normalize());
        assert!(D3::unit(DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0))
            .x
            .is_nan());
    }

    #[test]
    fn small_sin_cos_matches_the_library_to_rounding() {
        // relative error within 2 units of the last place across the Taylor branch, and the
        // library's values above it
        for k in 0..=2000 {
            let x = (k as f64 - 1000.0) * 1.0e-5 * 0.9999;
            let (s, c) = D3::small_sin_cos(x);
            let (se, ce) = x.sin_cos();
            assert!(
                (s - se).abs() <= 2.0 * f64::EPSILON * se.abs(),
                "sin {x}: {s} vs {se}"
            );
            assert!((c - ce).abs() <= 2.0 * f64::EPSILON, "cos {x}: {c} vs {ce}");
        }
        assert_eq!(D3::small_sin_cos(0.3), 0.3f64.sin_cos());
    }

    #[test]
    fn prepared_frames_rotate_as_the_rotation() {
        let q = DQuat::from_axis_angle(DVec3::new(0.2, -1.0, 0.6).normalize(), 2.1);
        let v = DVec3::new(0.3, 0.01, -0.7);
        assert!((D3::rotate_in(&D3::frame(q), v) - D3::rotate(q, v)).length() < 1e-15);
        let u = DVec2::new(0.3, -0.7);
        assert_eq!(D2::rotate_in(&D2::frame(1.3), u), D2::rotate(1.3, u));
    }

    #[test]
    fn free_rotation_sub_steps_compose_as_quaternion_products() {
        // one sub-rotation about each body axis in turn equals the general Hamilton product
        let q0 = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        for axis in 0..3 {
            let mut l = DVec3::ZERO;
            l[axis] = 2.0;
            let mut inv = DVec3::ZERO;
            inv[axis] = 0.25;
            // only `axis` turns (the others have zero rate): total angle 0.5 rad over dt = 1
            let q = D3::free_rotation(q0, q0 * l, inv, 1.0);
            let mut e = DVec3::ZERO;
            e[axis] = 1.0;
            let exact = (q0 * DQuat::from_axis_angle(e, 0.5)).normalize();
            assert!(
                (q - exact).length() < 1e-15,
                "axis {axis}: {q:?} vs {exact:?}"
            );
        }
    }

    #[test]
    fn free_rotation_about_a_principal_axis_is_exact() {
        // spin about body axis 2 (I = 2): angle = L/I t = 3/2 * 0.4 = 0.6 rad
        let l = DVec3::new(0.0, 3.0, 0.0);
        let inv = DVec3::new(1.0, 0.5, 1.0 / 3.0);
        let q = D3::free_rotation(DQuat::IDENTITY, l, inv, 0.4);
        let exact = DQuat::from_axis_angle(DVec3::Y, 0.6);
        assert!((q - exact).length() < 1e-15, "{q:?}");
        assert!((D2::free_rotation(0.1, 3.0, 0.5, 0.4) - 0.7).abs() < 1e-15);
    }

    #[test]
    fn classified_inertia_gives_the_same_bits_and_kind() {
        let q = DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.5).normalize(), 0.7);
        let l = DVec3::new(0.02, -0.05, 0.03);
        let dt = 1e-3;
        for (inv, kind) in [
            (DVec3::splat(2.0), "spherical"),
            (DVec3::new(3.0, 1.5, 1.5), "symmetric"),
            (DVec3::new(1.0, 2.0, 4.0), "asymmetric"),
        ] {
            let class = D3::classify_inertia(inv);
            let found = match class {
                Rotor::Top(Top::Spherical(_)) => "spherical",
                Rotor::Top(Top::Symmetric { .. }) => "symmetric",
                Rotor::Asymmetric(_) => "asymmetric",
            };
            assert_eq!(found, kind);
            let (a, b) = (
                D3::free_rotation(q, l, inv, dt),
                D3::free_rotation_of(q, l, class, dt),
            );
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits)
            );
            let (a, b) = (D3::body_omega(q, l, inv), D3::body_omega_of(q, l, class));
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits)
            );
        }
        assert_eq!(
            D2::free_rotation_of(0.5, 2.0, D2::classify_inertia(0.25), dt),
            0.5005
        );
    }

    #[test]
    fn free_rotation_conserves_world_momentum_and_bounds_energy() {
        // asymmetric body tumbling: L_world is invariant of every sub-rotation
        let inv = DVec3::new(1.0, 0.5, 0.25);
        let q0 = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let l = q0 * DVec3::new(0.3, 2.0, 0.1);
        let energy = |q: DQuat| {
            let lb = q.inverse() * l;
            0.5 * (lb * lb * inv).element_sum()
        };
        let e0 = energy(q0);
        let mut q = q0;
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            q = D3::free_rotation(q, l, inv, 1e-3);
            worst = worst.max((energy(q) / e0 - 1.0).abs());
        }
        // world momentum from the body frame: q (q^-1 L) must give back L
        let w = D3::body_omega(q, l, inv);
        let back = D3::body_angular_momentum(q, w, DVec3::ONE / inv);
        assert!((back - l).length() < 1e-12 * l.length());
        // O(dt^2) energy error, bounded (no drift) over 10 s of tumbling
        assert!(worst < 1e-5, "energy error {worst:e}");
    }

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(
            DVec3::new(-2.0, 0.0, 3.0).sign_or_zero(),
            DVec3::new(-1.0, 0.0, 1.0)
        );
        assert_eq!(0.0f64.sign_or_zero(), 0.0);
    }
}
