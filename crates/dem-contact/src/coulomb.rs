//! The Coulomb friction cap ([`CoulombCap`]) and the tangential update shared by the laws.

use dem_core::VecOps;
use serde::{Deserialize, Serialize};

/// Which tangential force the Coulomb limit `|F_t| <= mu F_n` bounds.
///
/// Default [`CoulombCap::Total`]: LAMMPS `gran/hooke/history`, LIGGGHTS and the published
/// impact benchmarks, and what the `impact` program of the experiment contract fixes.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CoulombCap {
    /// `F_n` is the whole normal force (elastic plus viscous, never negative) and `F_t` the
    /// total tangential force, spring plus dashpot. When `|F_t| > mu F_n` the total is scaled back
    /// to the cap and the stored spring is reset so that spring + dashpot equals the capped
    /// force (LAMMPS: `shear = (cap/|ft|)(shear + dashpot/kt) - dashpot/kt`).
    ///
    /// One departure from LAMMPS, for energy consistency: when the shear dashpot alone reaches
    /// the cap (`c_t |v_t| >= mu F_n`, e.g. at first touch or as `F_n -> 0` at separation) the
    /// LAMMPS reset would store a spring force of `c_t |v_t| - mu F_n` pointing against the
    /// dashpot, energy that no work supplied. Here the spring is emptied instead and the capped
    /// force is all dashpot, so the energy ledger closes.
    #[default]
    Total,
    /// PFC: `F_n` is the elastic normal force `k_n overlap` and only the shear spring is capped;
    /// while the contact slides the shear dashpot is inactive (PFC's convention), so the bound
    /// holds for the total tangential force against the elastic normal force.
    Elastic,
}

/// The tangential part of one contact update.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Tangential<V> {
    /// Total tangential force on `i`, N.
    pub force: V,
    /// The spring force to store, N.
    pub spring: V,
    /// `0.5 |spring|^2 / k_t`, J.
    pub elastic: f64,
    /// Dashpot dissipation of the step, J.
    pub damping: f64,
    /// Slip dissipation of the step, J.
    pub slip: f64,
}

/// Rotates a stored tangential vector into the plane normal to `n` (unit): removes the normal
/// component and rescales to the old magnitude, so a rigid rotation of the pair does not change
/// the spring's energy.
#[inline]
pub(crate) fn rotate_into_plane<V: VecOps>(s: V, n: V) -> V {
    let p = s - n * s.dot(n);
    let l2 = p.length_squared();
    let s2 = s.length_squared();
    // a stored vector almost along the new normal has no meaningful tangential direction
    if l2 > 1e-24 * s2 {
        p * (s2 / l2).sqrt()
    } else {
        p
    }
}

/// Coulomb-capped tangential force.
///
/// `spring_before`: the stored spring force rotated into the current plane (N), for the energy
/// balance; `spring_trial`: the elastic trial force after this step's increment (N); `v_t`: the
/// tangential relative velocity (m/s); `c_t`: the dashpot coefficient (N s/m); `k_t`: the
/// tangential stiffness (N/m) that converts force to energy; `f_total`, `f_elastic`: the normal
/// forces (N) that the two cap modes use.
///
/// Energy: without slip the dashpot dissipates `c_t |v_t|^2 dt`; in a slipping step the whole
/// tangential dissipation is the work delivered to the contact `-F_t . v_t dt` minus the change
/// of the spring's energy (so a ledger closes in that step), split into a dashpot share (at most
/// `c_t |v_t|^2 dt`) and the slip remainder.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn tangential<V: VecOps>(
    mode: CoulombCap,
    spring_before: V,
    spring_trial: V,
    v_t: V,
    c_t: f64,
    k_t: f64,
    mu: f64,
    f_total: f64,
    f_elastic: f64,
    dt: f64,
) -> Tangential<V> {
    let inv_2k = 0.5 / k_t.max(f64::MIN_POSITIVE);
    let dash = v_t * (-c_t);
    let dash_power = c_t * v_t.length_squared();
    let (cap, capped) = match mode {
        CoulombCap::Total => (mu * f_total.max(0.0), spring_trial + dash),
        CoulombCap::Elastic => (mu * f_elastic.max(0.0), spring_trial),
    };
    let c2 = capped.length_squared();
    if c2 <= cap * cap {
        return Tangential {
            force: spring_trial + dash,
            spring: spring_trial,
            elastic: spring_trial.length_squared() * inv_2k,
            damping: dash_power * dt,
            slip: 0.0,
        };
    }
    // slipping: c2 > cap^2 >= 0, so the division is safe
    if let CoulombCap::Total = mode {
        let d2 = dash.length_squared();
        if d2 >= cap * cap {
            // the dashpot alone saturates the cap: empty the spring (see `CoulombCap::Total`)
            let force = if d2 > 0.0 {
                dash * (cap / d2.sqrt())
            } else {
                V::ZERO
            };
            let e_before = spring_before.length_squared() * inv_2k;
            let total = (-force.dot(v_t) * dt + e_before).max(0.0);
            let damping = (dash_power * dt).min(total);
            return Tangential {
                force,
                spring: V::ZERO,
                elastic: 0.0,
                damping,
                slip: total - damping,
            };
        }
    }
    let scaled = capped * (cap / c2.sqrt());
    let (force, spring, dash_share) = match mode {
        CoulombCap::Total => (scaled, scaled - dash, dash_power * dt),
        CoulombCap::Elastic => (scaled, scaled, 0.0),
    };
    let elastic = spring.length_squared() * inv_2k;
    let e_before = spring_before.length_squared() * inv_2k;
    let total = (-force.dot(v_t) * dt - (elastic - e_before)).max(0.0);
    let damping = dash_share.min(total);
    Tangential {
        force,
        spring,
        elastic,
        damping,
        slip: total - damping,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::DVec3;

    #[test]
    fn rotation_keeps_magnitude_and_removes_normal_part() {
        let s = DVec3::new(1.0, 0.2, 0.5);
        let n = DVec3::new(0.0, 0.0, 1.0);
        let r = rotate_into_plane(s, n);
        assert!(r.z.abs() < 1e-15);
        assert!((r.length() - s.length()).abs() < 1e-14);
        assert_eq!(rotate_into_plane(DVec3::ZERO, n), DVec3::ZERO);
    }

    #[test]
    fn steady_sliding_dissipates_cap_times_distance() {
        // spring already at the cap, sliding at constant speed: slip = mu F_n |v| dt, elastic
        // energy unchanged (Coulomb friction work)
        let (mu, fnorm, k, v, dt) = (0.5, 10.0, 1e4, 0.3, 1e-4);
        let s = DVec3::new(-mu * fnorm, 0.0, 0.0);
        let vt = DVec3::new(v, 0.0, 0.0);
        let t = tangential(
            CoulombCap::Total,
            s,
            s - vt * (k * dt),
            vt,
            0.0,
            k,
            mu,
            fnorm,
            fnorm,
            dt,
        );
        assert!((t.force.length() - mu * fnorm).abs() < 1e-12);
        assert!((t.slip - mu * fnorm * v * dt).abs() < 1e-15);
        assert_eq!(t.damping, 0.0);
    }
}
