//! The hand-written 3D sphere caster (`reppo_sim::geometry3`) against `parry3d` on 10^5
//! seeded random casts: turned prisms, vertical cylinders and balls, from origins near
//! and far, aimed and random. As in the plane, parry's GJK stops within a tolerance of
//! contact, so a disagreement in distance is accepted only when our point touches
//! exactly and parry's stops short by less than its tolerance; a hit/miss disagreement
//! only at a graze (the closest pass within 1 mm of contact).

use parry3d::math::{Pose as PPose, Vector as PVec};
use parry3d::query::{cast_shapes, ShapeCastOptions};
use parry3d::shape::Ball;

#[path = "support/parry3d_ref.rs"]
mod parry3d_ref;
use parry3d_ref::parry_of;
use rand::{Rng, SeedableRng};
use reppo_sim::geometry3::{Solid, Vec3};
use reppo_sim::{SimRng, Vec2};

const PARRY_TOL: f32 = 1e-2;

fn random_solid(rng: &mut SimRng) -> Solid {
    let center = Vec2::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0));
    let z0 = if rng.random_bool(0.5) {
        0.0
    } else {
        rng.random_range(0.0..6.0)
    };
    match rng.random_range(0..3) {
        0 => Solid::Prism {
            center,
            half: Vec2::new(rng.random_range(0.2..3.0), rng.random_range(0.2..3.0)),
            yaw: rng.random_range(-3.2..3.2),
            z0,
            z1: z0 + rng.random_range(1.0..20.0),
        },
        1 => Solid::Cylinder {
            center,
            radius: rng.random_range(0.1..2.0),
            z0,
            z1: z0 + rng.random_range(0.5..20.0),
        },
        _ => Solid::Ball {
            center: Vec3::new(center.x, center.y, rng.random_range(1.0..15.0)),
            radius: rng.random_range(0.3..3.0),
        },
    }
}

fn parry_cast(s: &Solid, o: Vec3, d: Vec3, r: f32, max_t: f32) -> Option<f32> {
    let ball = Ball::new(r);
    let at = PPose::new(PVec::new(o.x, o.y, o.z), PVec::ZERO);
    let vel = PVec::new(d.x, d.y, d.z);
    let opts = ShapeCastOptions {
        max_time_of_impact: max_t,
        stop_at_penetration: false,
        ..Default::default()
    };
    let (pose, shape) = parry_of(s);
    let hit = cast_shapes(&at, vel, &ball, &pose, PVec::ZERO, shape.as_ref(), opts);
    hit.expect("supported shapes").map(|h| h.time_of_impact)
}

fn unit(v: Vec3) -> Vec3 {
    let l = v.length();
    if l < 1e-6 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        v.scale(1.0 / l)
    }
}

/// The closest the sphere's centre comes to the solid's surface along the cast, minus r.
fn closest_gap(s: &Solid, o: Vec3, d: Vec3, r: f32, max_t: f32) -> f32 {
    (0..=4000)
        .map(|k| s.signed_distance(o + d.scale(max_t * k as f32 / 4000.0)) - r)
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn sphere_casts_match_parry3d_over_100k_random_casts() {
    let mut rng = SimRng::seed_from_u64(3033);
    let (mut hits, mut misses, mut grazes, mut near) = (0usize, 0usize, 0usize, 0usize);
    let mut max_err = 0.0f32;
    let casts = 100_000;
    for _ in 0..casts {
        let s = random_solid(&mut rng);
        let (bc, br) = s.bounding_ball();
        let r = if rng.random_bool(0.5) { 0.5 } else { 0.3 };
        // Half the origins within 1 m of the surface (outside), half anywhere around.
        let o = if rng.random_bool(0.5) {
            loop {
                let q = bc
                    + Vec3::new(
                        rng.random_range(-1.5..1.5) * (br + 1.0),
                        rng.random_range(-1.5..1.5) * (br + 1.0),
                        rng.random_range(-1.5..1.5) * (br + 1.0),
                    );
                let sd = s.signed_distance(q);
                if sd > r + 1e-3 && sd < r + 1.0 {
                    break q;
                }
            }
        } else {
            loop {
                let q = Vec3::new(
                    rng.random_range(-12.0..12.0),
                    rng.random_range(-12.0..12.0),
                    rng.random_range(0.0..25.0),
                );
                if s.signed_distance(q) > r + 1e-3 {
                    break q;
                }
            }
        };
        let d = if rng.random_bool(0.6) {
            unit(
                bc + Vec3::new(
                    rng.random_range(-1.0..1.0) * br,
                    rng.random_range(-1.0..1.0) * br,
                    rng.random_range(-1.0..1.0) * br,
                ) - o,
            )
        } else {
            unit(Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ))
        };
        let max_t = 13.0;
        let ours = s.cast_sphere(o, d, r, max_t);
        let theirs = parry_cast(&s, o, d, r, max_t);
        match (ours, theirs) {
            (Some(a), Some(b)) => {
                hits += 1;
                let err = (a - b).abs();
                if err >= PARRY_TOL + 1e-3 * b {
                    // Ours must touch exactly, parry's stop just short of contact.
                    let g_ours = s.signed_distance(o + d.scale(a)) - r;
                    let g_parry = s.signed_distance(o + d.scale(b)) - r;
                    assert!(
                        b < a && g_ours.abs() < 1e-3 && (-1e-3..PARRY_TOL).contains(&g_parry),
                        "{s:?} from {o:?} along {d:?} r {r}: ours {a} (gap {g_ours}), parry {b} (gap {g_parry})"
                    );
                    near += 1;
                } else {
                    max_err = max_err.max(err);
                }
            }
            (None, None) => misses += 1,
            (a, b) => {
                let gap = closest_gap(&s, o, d, r, max_t);
                assert!(
                    gap.abs() < 1e-2,
                    "{s:?} from {o:?} along {d:?} r {r}: ours {a:?} parry {b:?}, closest gap {gap}"
                );
                grazes += 1;
            }
        }
    }
    eprintln!(
        "{casts} casts: {hits} hits (max distance difference {max_err:.2e} m; {near} beyond parry's tolerance, ours exact), {misses} misses, {grazes} grazes"
    );
    assert!(
        hits > 30_000 && misses > 20_000,
        "{hits} hits, {misses} misses"
    );
    assert!(grazes * 1000 < casts, "{grazes} grazing disagreements");
    assert!(max_err < PARRY_TOL + 1e-2);
}

/// Our hits touch exactly: at the reported distance the sphere's centre is `r` from the
/// surface, and no earlier sample along the cast is closer (dense sampling, the tight
/// reference where parry's tolerance is loose).
#[test]
fn sphere_casts_touch_exactly_and_never_late() {
    let mut rng = SimRng::seed_from_u64(77);
    let mut checked = 0;
    for _ in 0..20_000 {
        let s = random_solid(&mut rng);
        let (bc, _) = s.bounding_ball();
        let r = 0.5;
        let o = Vec3::new(
            rng.random_range(-12.0..12.0),
            rng.random_range(-12.0..12.0),
            rng.random_range(0.0..25.0),
        );
        if s.signed_distance(o) <= r {
            continue;
        }
        let d = unit(
            bc - o
                + Vec3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                ),
        );
        if let Some(t) = s.cast_sphere(o, d, r, 13.0) {
            let gap = s.signed_distance(o + d.scale(t)) - r;
            assert!(gap.abs() < 2e-4, "{s:?}: gap {gap} at {t}");
            let steps = 400;
            for k in 0..steps {
                let u = t * k as f32 / steps as f32;
                assert!(
                    s.signed_distance(o + d.scale(u)) - r > -2e-4,
                    "{s:?}: passed inside before {t}"
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 5000, "{checked}");
}
