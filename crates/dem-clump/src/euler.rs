//! The analytic torque-free motion of an asymmetric rigid body: the body-frame angular velocity
//! solving Euler's equations `I_1 w_1' = (I_2 - I_3) w_2 w_3` (and cyclic) in Jacobi elliptic
//! functions (Landau & Lifshitz, Mechanics, section 37).
//!
//! With the moments sorted `I_1 < I_2 < I_3`, `L^2 = sum I_i^2 w_i^2`, `2E = sum I_i w_i^2`, and
//! `L^2 > 2 E I_2` (the body tumbles about axis 3):
//!
//! ```text
//! w_1 = a cn(tau | m), w_2 = b sn(tau | m), w_3 = c dn(tau | m), tau = lambda t + tau_0
//! a^2 = (2E I_3 - L^2) / (I_1 (I_3 - I_1)),  b^2 = (2E I_3 - L^2) / (I_2 (I_3 - I_2)),
//! c^2 = (L^2 - 2E I_1) / (I_3 (I_3 - I_1)),  lambda^2 = (I_3 - I_2)(L^2 - 2E I_1) / (I_1 I_2 I_3),
//! m = (I_2 - I_1)(2E I_3 - L^2) / ((I_3 - I_2)(L^2 - 2E I_1)).
//! ```
//!
//! For `L^2 < 2 E I_2` the indices 1 and 3 are exchanged (and, the moments then being in
//! descending order, `lambda` changes sign). Other sign patterns and orderings
//! follow from symmetries of Euler's equations: an even permutation of the axes leaves them
//! unchanged, an odd one is undone by negating one component, and `(w_1, -w_2, -w_3)` solves
//! them when `w` does. The phase `tau_0 = F(atan2(w_2/b, w_1/a) | m)` matches the initial value.

use crate::elliptic::{incomplete_f, jacobi};
use crate::ClumpError;

/// The analytic solution for one initial condition (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TorqueFreeSolution {
    order: [usize; 3],
    odd: bool,
    swapped: bool,
    flipped: bool,
    amp: [f64; 3],
    lambda: f64,
    m: f64,
    tau0: f64,
}

impl TorqueFreeSolution {
    /// The solution for principal moments `inertia` (kg m^2, > 0 and pairwise distinct) and the
    /// initial body-frame angular velocity `omega0` (rad/s, finite).
    pub fn new(inertia: [f64; 3], omega0: [f64; 3]) -> Result<Self, ClumpError> {
        for (k, &i) in inertia.iter().enumerate() {
            dem_core::check_positive(["I1", "I2", "I3"][k], i)?;
            dem_core::check_finite(["w1", "w2", "w3"][k], omega0[k])?;
        }
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| inertia[i].total_cmp(&inertia[j]));
        let mut i = order.map(|k| inertia[k]);
        if (i[1] - i[0]) <= 1e-12 * i[2] || (i[2] - i[1]) <= 1e-12 * i[2] {
            return Err(ClumpError::EulerSolution {
                reason: format!("principal moments {inertia:?} must be pairwise distinct"),
            });
        }
        // parity of the sorting permutation
        let odd = order == [0, 2, 1] || order == [1, 0, 2] || order == [2, 1, 0];
        let mut w = order.map(|k| omega0[k]);
        if odd {
            w[1] = -w[1];
        }
        let l2: f64 = (0..3).map(|k| (i[k] * w[k]).powi(2)).sum();
        let e2: f64 = (0..3).map(|k| i[k] * w[k] * w[k]).sum();
        let swapped = l2 < e2 * i[1];
        if swapped {
            w = [w[2], -w[1], w[0]];
            i = [i[2], i[1], i[0]];
        }
        let flipped = w[2] < 0.0;
        if flipped {
            w = [w[0], -w[1], -w[2]];
        }
        let a_num = e2 * i[2] - l2;
        let b_num = l2 - e2 * i[0];
        let amp = [
            (a_num / (i[0] * (i[2] - i[0]))).max(0.0).sqrt(),
            (a_num / (i[1] * (i[2] - i[1]))).max(0.0).sqrt(),
            (b_num / (i[2] * (i[2] - i[0]))).max(0.0).sqrt(),
        ];
        // with the moments in descending order (the swapped case) the same amplitudes solve
        // Euler's equations backwards in time: lambda changes sign
        let lambda = ((i[2] - i[1]) * b_num / (i[0] * i[1] * i[2]))
            .max(0.0)
            .sqrt()
            * if swapped { -1.0 } else { 1.0 };
        let m = if b_num == 0.0 {
            0.0
        } else {
            ((i[1] - i[0]) * a_num / ((i[2] - i[1]) * b_num)).clamp(0.0, 1.0)
        };
        let tau0 = if amp[0] > 0.0 && amp[1] > 0.0 {
            incomplete_f((w[1] / amp[1]).atan2(w[0] / amp[0]), m)
        } else {
            0.0
        };
        Ok(Self {
            order,
            odd,
            swapped,
            flipped,
            amp,
            lambda,
            m,
            tau0,
        })
    }

    /// The elliptic parameter `m` (0: steady spin; near 1: near the separatrix).
    pub fn parameter(&self) -> f64 {
        self.m
    }

    /// The period of the body-frame angular velocity, s: `4 K(m) / lambda`.
    pub fn period(&self) -> f64 {
        4.0 * crate::elliptic::complete_k(self.m) / self.lambda.abs()
    }

    /// Body-frame angular velocity at time `t` (s), rad/s, in the caller's axis order.
    pub fn omega(&self, t: f64) -> [f64; 3] {
        let (sn, cn, dn) = jacobi(self.lambda * t + self.tau0, self.m);
        let mut w = [self.amp[0] * cn, self.amp[1] * sn, self.amp[2] * dn];
        if self.flipped {
            w = [w[0], -w[1], -w[2]];
        }
        if self.swapped {
            w = [w[2], -w[1], w[0]];
        }
        if self.odd {
            w[1] = -w[1];
        }
        let mut out = [0.0; 3];
        for k in 0..3 {
            out[self.order[k]] = w[k];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rhs(i: [f64; 3], w: [f64; 3]) -> [f64; 3] {
        [
            (i[1] - i[2]) * w[1] * w[2] / i[0],
            (i[2] - i[0]) * w[2] * w[0] / i[1],
            (i[0] - i[1]) * w[0] * w[1] / i[2],
        ]
    }

    /// The solution must start at the initial value (1e-13), satisfy Euler's equations
    /// (central difference with h = 1e-5 s: truncation ~1e-9 relative) and conserve |L| and E
    /// (1e-13), for both regimes, unsorted moments (odd and even orderings) and negative spins.
    #[test]
    fn solves_eulers_equations_in_every_case() {
        let cases: [([f64; 3], [f64; 3]); 6] = [
            ([1.0, 2.0, 3.0], [0.3, 0.2, 2.0]),   // about axis 3
            ([1.0, 2.0, 3.0], [2.0, 0.3, 0.2]),   // about axis 1
            ([3.0, 1.0, 2.0], [0.1, -0.5, 0.7]),  // even permutation
            ([2.0, 1.0, 3.0], [0.4, 1.3, -0.6]),  // odd permutation
            ([1.0, 3.0, 2.0], [-1.0, 0.1, 0.5]),  // odd, negative
            ([0.7, 1.9, 2.3], [0.01, 1.5, 0.01]), // near the intermediate axis
        ];
        for (inertia, w0) in cases {
            let s = TorqueFreeSolution::new(inertia, w0).unwrap();
            let w = s.omega(0.0);
            for k in 0..3 {
                assert!((w[k] - w0[k]).abs() < 1e-13, "{inertia:?} {w0:?}: {w:?}");
            }
            let l2 = |w: [f64; 3]| (0..3).map(|k| (inertia[k] * w[k]).powi(2)).sum::<f64>();
            let e2 = |w: [f64; 3]| (0..3).map(|k| inertia[k] * w[k] * w[k]).sum::<f64>();
            for t in [0.3, 1.7, 5.2, 11.0] {
                let h = 1e-5;
                let (wp, wm, w) = (s.omega(t + h), s.omega(t - h), s.omega(t));
                let f = rhs(inertia, w);
                for k in 0..3 {
                    let d = (wp[k] - wm[k]) / (2.0 * h);
                    assert!(
                        (d - f[k]).abs() < 1e-8 * (1.0 + f[k].abs()),
                        "{inertia:?} {w0:?} t {t} axis {k}: {d} vs {}",
                        f[k]
                    );
                }
                assert!((l2(w) - l2(w0)).abs() < 1e-13 * l2(w0));
                assert!((e2(w) - e2(w0)).abs() < 1e-13 * e2(w0));
            }
        }
        assert!(TorqueFreeSolution::new([1.0, 1.0, 2.0], [1.0, 0.0, 0.0]).is_err());
    }
}
