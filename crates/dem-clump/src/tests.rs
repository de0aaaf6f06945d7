//! Mass properties against closed forms.

use crate::builtin;
use crate::prelude::*;
use crate::MassAccuracy;
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// One sphere: V = 4/3 pi r^3, I = 2/5 m r^2; one disc of depth t: m = rho pi r^2 t,
/// J = m r^2 / 2 (exact; 1e-14 relative).
#[test]
fn single_ball_is_exact() {
    let t = ClumpTemplate::<D3>::new("s", vec![DVec3::new(0.1, 0.2, 0.3)], vec![0.05]).unwrap();
    let p = t.mass_properties(2500.0, 1.0, MassMethod::Union).unwrap();
    let m = 2500.0 * 4.0 / 3.0 * PI * 0.05f64.powi(3);
    assert_eq!(p.accuracy, MassAccuracy::Exact);
    assert!(rel(p.mass, m) < 1e-14);
    for k in 0..3 {
        assert!(rel(p.principal_inertia[k], 0.4 * m * 0.0025) < 1e-13);
    }
    assert!((p.centre_of_mass - DVec3::new(0.1, 0.2, 0.3)).length() < 1e-15);
    assert!((p.sieve_size() - 0.1).abs() < 1e-15);
    let t = ClumpTemplate::<D2>::new("d", vec![DVec2::new(1.0, -2.0)], vec![0.02]).unwrap();
    let p = t.mass_properties(800.0, 0.3, MassMethod::Union).unwrap();
    let m = 800.0 * PI * 4e-4 * 0.3;
    assert!(rel(p.mass, m) < 1e-14);
    assert!(rel(p.principal_inertia, 0.5 * m * 4e-4) < 1e-12);
}

/// Lens of two spheres (MathWorld, "Sphere-Sphere Intersection"):
/// `V = pi (r1 + r2 - d)^2 (d^2 + 2 d (r1 + r2) - 3 (r1 - r2)^2) / (12 d)`; the union is
/// `V1 + V2 - V`. Lens of two circles (MathWorld, "Circle-Circle Intersection"):
/// `A = r1^2 acos((d^2 + r1^2 - r2^2)/(2 d r1)) + r2^2 acos((d^2 + r2^2 - r1^2)/(2 d r2))
///  - sqrt((-d + r1 + r2)(d + r1 - r2)(d - r1 + r2)(d + r1 + r2)) / 2`. Tolerance 1e-13.
#[test]
fn two_ball_union_matches_lens_formulas() {
    let (r1, r2, d) = (1.0, 0.6, 1.1);
    let t = ClumpTemplate::<D3>::new(
        "p",
        vec![DVec3::ZERO, DVec3::new(0.0, d, 0.0)],
        vec![r1, r2],
    )
    .unwrap();
    let p = t.mass_properties(1.0, 1.0, MassMethod::Union).unwrap();
    let lens = PI * (r1 + r2 - d).powi(2) * (d * d + 2.0 * d * (r1 + r2) - 3.0 * (r1 - r2).powi(2))
        / (12.0 * d);
    let v = 4.0 / 3.0 * PI * (r1.powi(3) + r2.powi(3)) - lens;
    assert!(rel(p.volume, v) < 1e-13, "{} vs {v}", p.volume);
    let t =
        ClumpTemplate::<D2>::new("p", vec![DVec2::ZERO, DVec2::new(d, 0.0)], vec![r1, r2]).unwrap();
    let p = t.mass_properties(1.0, 1.0, MassMethod::Union).unwrap();
    let a = r1 * r1 * ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1)).acos()
        + r2 * r2 * ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2)).acos()
        - 0.5 * ((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)).sqrt();
    assert!(rel(p.volume, PI * (r1 * r1 + r2 * r2) - a) < 1e-13);
}

/// The exact two-ball inertia against the independent column quadrature (3D 512 cells per
/// axis, 2D 8192 strips): agreement within 2e-5 relative for the volume, centre of mass and
/// every principal moment (measured: 3D 9.5e-6 at worst, 2D 7.7e-7), and the quadrature's
/// true error below its own estimate.
#[test]
fn exact_inertia_agrees_with_quadrature_and_its_error_estimate_holds() {
    for planar in [false, true] {
        let (exact, quad) = if planar {
            let t = ClumpTemplate::<D2>::new(
                "p",
                vec![DVec2::new(0.1, 0.0), DVec2::new(0.8, 0.5)],
                vec![0.7, 0.45],
            )
            .unwrap();
            let e = t.mass_properties(3.0, 0.5, MassMethod::Union).unwrap();
            let q = t
                .mass_properties(3.0, 0.5, MassMethod::UnionQuadrature { cells: 8192 })
                .unwrap();
            (
                vec![e.volume, e.principal_inertia, e.centre_of_mass.x],
                (
                    vec![q.volume, q.principal_inertia, q.centre_of_mass.x],
                    q.accuracy,
                ),
            )
        } else {
            let t = ClumpTemplate::<D3>::new(
                "p",
                vec![DVec3::ZERO, DVec3::new(0.6, 0.3, -0.2)],
                vec![0.7, 0.45],
            )
            .unwrap();
            let e = t.mass_properties(3.0, 1.0, MassMethod::Union).unwrap();
            let q = t
                .mass_properties(3.0, 1.0, MassMethod::UnionQuadrature { cells: 512 })
                .unwrap();
            let v = |p: &MassProperties<D3>| {
                vec![
                    p.volume,
                    p.principal_inertia.x,
                    p.principal_inertia.y,
                    p.principal_inertia.z,
                    p.centre_of_mass.x,
                ]
            };
            (v(&e), (v(&q), q.accuracy))
        };
        let MassAccuracy::Quadrature {
            relative_error_estimate: est,
            ..
        } = quad.1
        else {
            panic!("quadrature expected")
        };
        for (k, (a, b)) in exact.iter().zip(&quad.0).enumerate() {
            let err = rel(*b, *a);
            assert!(
                err < 2e-5,
                "planar {planar} quantity {k}: {b} vs {a} ({err:e})"
            );
            if k < 2 {
                assert!(
                    err <= est,
                    "planar {planar}: error {err:e} above estimate {est:e}"
                );
            }
        }
    }
}

/// Union against sum of members for two unit spheres at centre distance 1 (lens 5/12 pi):
/// the sum is heavier by the factor (8/3) / (8/3 - 5/12) = 32/27, and its moments are the
/// members' `2/5 m r^2` plus the parallel-axis terms `m (d/2)^2` (exact, 1e-13).
#[test]
fn union_against_sum_of_members() {
    let t = ClumpTemplate::<D3>::new("p", vec![DVec3::ZERO, DVec3::X], vec![1.0, 1.0]).unwrap();
    let u = t.mass_properties(1.0, 1.0, MassMethod::Union).unwrap();
    let s = t
        .mass_properties(1.0, 1.0, MassMethod::SumOfMembers)
        .unwrap();
    assert!(rel(s.mass / u.mass, 32.0 / 27.0) < 1e-13);
    let m = 4.0 / 3.0 * PI;
    assert!(rel(s.principal_inertia.x, 2.0 * 0.4 * m) < 1e-13);
    assert!(rel(s.principal_inertia.y, 2.0 * (0.4 * m + 0.25 * m)) < 1e-13);
    assert!(u.principal_inertia.x < s.principal_inertia.x);
    assert_eq!(s.accuracy, MassAccuracy::SumOfMembers);
}

/// Three spheres in a triangle: with centre spacing 1.8 r no point lies in all three (face
/// circumradius 1.04 r > r), the union is exact and the quadrature at 256 cells agrees within
/// its estimate (measured: errors 3.2e-5 in volume, 6.3e-5 in I3, estimate 5.5e-4); with 1.5 r
/// they share a point and the union falls back to the quadrature. A ball inside another adds
/// nothing.
#[test]
fn triple_overlaps_are_detected() {
    let tri = |s: f64| {
        let c: Vec<DVec3> = (0..3)
            .map(|k| {
                let a = k as f64 * 2.0 * PI / 3.0;
                DVec3::new(a.cos(), a.sin(), 0.0) * (s / 3f64.sqrt())
            })
            .collect();
        ClumpTemplate::<D3>::new("tri", c, vec![1.0; 3]).unwrap()
    };
    let e = tri(1.8)
        .mass_properties(1.0, 1.0, MassMethod::Union)
        .unwrap();
    assert_eq!(e.accuracy, MassAccuracy::Exact);
    let q = tri(1.8)
        .mass_properties(1.0, 1.0, MassMethod::UnionQuadrature { cells: 256 })
        .unwrap();
    let MassAccuracy::Quadrature {
        relative_error_estimate: est,
        ..
    } = q.accuracy
    else {
        panic!("quadrature expected")
    };
    assert!(est < 1e-3, "{est:e}");
    assert!(rel(q.volume, e.volume) < est);
    assert!(rel(q.principal_inertia.z, e.principal_inertia.z) < est);
    let f = tri(1.5)
        .mass_properties(1.0, 1.0, MassMethod::Union)
        .unwrap();
    assert!(matches!(f.accuracy, MassAccuracy::Quadrature { .. }));
    let t =
        ClumpTemplate::<D3>::new("in", vec![DVec3::ZERO, DVec3::X * 0.3], vec![1.0, 0.5]).unwrap();
    let p = t.mass_properties(1.0, 1.0, MassMethod::Union).unwrap();
    assert!(rel(p.volume, 4.0 / 3.0 * PI) < 1e-14);
}

/// The principal frame maps body offsets back to the template: `R_p b + c = offset`; a rotated
/// copy of a template has the same principal moments (1e-12).
#[test]
fn principal_frame_round_trips() {
    let t = builtin::gravel_pyramid();
    let p = t.mass_properties(2650.0, 1.0, MassMethod::Union).unwrap();
    let r = glam::DMat3::from_quat(p.principal_orientation);
    for (b, o) in p.body_offsets.iter().zip(t.offsets()) {
        assert!((r * *b + p.centre_of_mass - *o).length() < 1e-15);
    }
    let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 1.0, -2.0);
    let rt = ClumpTemplate::<D3>::new(
        "rot",
        t.offsets().iter().map(|o| q * *o).collect(),
        t.radii().to_vec(),
    )
    .unwrap();
    let pr = rt.mass_properties(2650.0, 1.0, MassMethod::Union).unwrap();
    for k in 0..3 {
        assert!(rel(pr.principal_inertia[k], p.principal_inertia[k]) < 1e-12);
    }
    let s = p.scaled(2.0).unwrap();
    assert!(
        rel(s.mass, 8.0 * p.mass) < 1e-15
            && rel(s.principal_inertia.z, 32.0 * p.principal_inertia.z) < 1e-15
    );
}

/// The built-in shapes have the aspect ratios the paper asks for (section 6.1) and the corn its
/// 12 x 8 mm (to round-off).
#[test]
fn builtin_shapes_have_the_papers_aspect_ratios() {
    let props = |t: ClumpTemplate<D3>| t.mass_properties(2650.0, 1.0, MassMethod::Union).unwrap();
    let e = props(builtin::gravel_elongated());
    assert!(
        (e.aspect_length_width() - 2.2).abs() < 1e-12,
        "{}",
        e.aspect_length_width()
    );
    let f = props(builtin::gravel_flat());
    assert!(f.aspect_length_width() < 2.0 && f.aspect_length_height() > 2.0);
    assert!((f.aspect_length_height() - (3f64.sqrt() * 1.8 + 2.0) / 2.0).abs() < 1e-12);
    let p = props(builtin::gravel_pyramid());
    assert!(p.aspect_length_width() < 1.2);
    for t in [
        builtin::gravel_elongated(),
        builtin::gravel_pyramid(),
        builtin::gravel_flat(),
    ] {
        assert_eq!(props(t).accuracy, MassAccuracy::Exact);
    }
    let c = builtin::corn()
        .mass_properties(855.0, 0.01, MassMethod::Union)
        .unwrap();
    let [l, w, _] = c.dimensions();
    assert!(
        (l - 12e-3).abs() < 1e-15 && (w - 8e-3).abs() < 1e-15,
        "{l} {w}"
    );
}

#[test]
fn bad_templates_name_the_problem() {
    let e = ClumpTemplate::<D3>::new("x", vec![DVec3::ZERO], vec![-1.0]).unwrap_err();
    assert!(e.to_string().contains("member radius = -1"), "{e}");
    let e = ClumpTemplate::<D3>::new("x", vec![DVec3::ZERO], vec![1.0, 2.0]).unwrap_err();
    assert!(e.to_string().contains("1 offsets but 2 radii"), "{e}");
    assert!(ClumpTemplate::<D2>::new("x", vec![], vec![]).is_err());
    let t = builtin::corn();
    assert!(t.mass_properties(-1.0, 1.0, MassMethod::Union).is_err());
    assert!(t.mass_properties(1.0, 0.0, MassMethod::Union).is_err());
}

/// `min_contact_mass` bounds `1 / (1/M + (c x n) . I^-1 (c x n))` from below over the surface:
/// checked against 20000 sampled surface points and directions on each gravel template and the
/// corn (all above the bound; 1e-12 relative slack). One sphere has the closed form `M / 3.5`
/// (`|c x n| <= r`, `I = 2/5 M r^2`), which sampling reaches within 1 %, and three aligned
/// spheres of radius `r` `1 / (1/M + r^2/I_1 + 8 r^2/I_2)` (the lever `3 r` split as `r` along
/// the rod axis and the rest across), which is above the old `1 / (1/M + l^2 / I_min)`.
#[test]
fn min_contact_mass_is_a_lower_bound_with_known_values() {
    fn sampled_min<D: crate::ClumpDim>(p: &MassProperties<D>) -> f64 {
        let inertia = D::ang_to_3d(p.principal_inertia);
        let mut x = 0x9e3779b97f4a7c15u64;
        let mut unit = || {
            // xorshift, then a point on the unit sphere (or circle in 2D)
            let mut next = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            };
            loop {
                let v = DVec3::new(next(), next(), if D::N == 3 { next() } else { 0.0 });
                if v.length_squared() > 1e-6 && v.length_squared() <= 1.0 {
                    return v.normalize();
                }
            }
        };
        let mut best = f64::INFINITY;
        for i in 0..20000 {
            let m = i % p.radii.len();
            let c = D::to_3d(p.body_offsets[m]) + unit() * p.radii[m];
            let v = c.cross(unit());
            let q: f64 = (0..3)
                .filter(|&k| inertia[k] > 0.0)
                .map(|k| v[k] * v[k] / inertia[k])
                .sum();
            best = best.min(1.0 / (1.0 / p.mass + q));
        }
        best
    }
    for t in [
        builtin::gravel_elongated(),
        builtin::gravel_pyramid(),
        builtin::gravel_flat(),
        builtin::gravel_sphere(),
    ] {
        let p = t.mass_properties(1518.0, 1.0, MassMethod::Union).unwrap();
        let (bound, seen) = (p.min_contact_mass(), sampled_min(&p));
        assert!(
            seen >= bound * (1.0 - 1e-12),
            "{}: {seen} < {bound}",
            t.name()
        );
    }
    let corn = builtin::corn()
        .mass_properties(855.0, 1.0, MassMethod::Union)
        .unwrap();
    let l = corn.bounding_radius();
    let old = 1.0 / (1.0 / corn.mass + l * l / corn.min_principal_inertia());
    assert!(
        rel(corn.min_contact_mass(), old) < 1e-14,
        "2D keeps l^2 / I"
    );
    assert!(sampled_min(&corn) >= corn.min_contact_mass() * (1.0 - 1e-12));

    let one = ClumpTemplate::<D3>::new("s", vec![DVec3::ZERO], vec![0.01]).unwrap();
    let p = one.mass_properties(1000.0, 1.0, MassMethod::Union).unwrap();
    assert!(rel(p.min_contact_mass(), p.mass / 3.5) < 1e-13);
    assert!(rel(sampled_min(&p), p.mass / 3.5) < 1e-2);

    let r = 0.01;
    let rod = ClumpTemplate::<D3>::new(
        "rod",
        vec![
            DVec3::new(-2.0 * r, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::new(2.0 * r, 0.0, 0.0),
        ],
        vec![r; 3],
    )
    .unwrap();
    let p = rod.mass_properties(1000.0, 1.0, MassMethod::Union).unwrap();
    let (i1, i2) = (p.principal_inertia[0], p.principal_inertia[1]);
    let expect = 1.0 / (1.0 / p.mass + r * r / i1 + 8.0 * r * r / i2);
    assert!(rel(p.min_contact_mass(), expect) < 1e-12);
    let old = 1.0 / (1.0 / p.mass + 9.0 * r * r / i1);
    assert!(
        p.min_contact_mass() > 3.0 * old,
        "{} vs {old}",
        p.min_contact_mass()
    );
    assert!(sampled_min(&p) >= p.min_contact_mass() * (1.0 - 1e-12));
}
