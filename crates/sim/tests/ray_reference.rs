//! The hand-written disc caster against `parry2d` (an independent implementation) and
//! against dense sampling of the inflated shapes, on thousands of seeded random scenes.
//!
//! Parry's GJK-based cast stops within a tolerance of the contact (it reports contact a
//! few millimetres early, e.g. gap 0.4 mm at its time of impact where ours is exact to
//! 1e-6), so the parry comparisons allow `PARRY_TOL` plus 0.1% of the distance; the
//! dense-sampling comparison is the tight one.

/// Allowed difference from parry: its tolerance, not ours.
const PARRY_TOL: f32 = 1e-2;

fn close_to_parry(ours: f32, parry: f32) -> bool {
    (ours - parry).abs() < PARRY_TOL + 1e-3 * parry.abs()
}

/// At grazing incidence parry's distance tolerance is amplified along the ray, so
/// agreement is judged by the gaps: our point must touch exactly, parry's must stop
/// short of contact by no more than its tolerance.
fn agrees_by_gap(
    sdf: impl Fn(Vec2) -> f32,
    o: Vec2,
    d: Vec2,
    r: f32,
    ours: f32,
    parry: f32,
) -> bool {
    if close_to_parry(ours, parry) {
        return true;
    }
    let g_ours = sdf(o + d.scale(ours)) - r;
    let g_parry = sdf(o + d.scale(parry)) - r;
    parry < ours && g_ours.abs() < 1e-4 && (-1e-4..1e-2).contains(&g_parry)
}

use parry2d::math::{Pose as PPose, Vector as PVec};
use parry2d::query::{cast_shapes, ShapeCastOptions};
use parry2d::shape::{Ball, Cuboid};
use rand::{Rng, SeedableRng};
use reppo_sim::geometry::{cast_arena_walls, cast_circle, PreparedShape};
use reppo_sim::{HitKind, RayHit, RaySensor, Shape, SimRng, Vec2};

const HALF: f32 = 20.0;

fn random_shape(rng: &mut SimRng) -> Shape {
    let center = Vec2::new(rng.random_range(-15.0..15.0), rng.random_range(-15.0..15.0));
    if rng.random_bool(0.6) {
        let half = Vec2::new(rng.random_range(0.2..3.0), rng.random_range(0.2..3.0));
        Shape::Box {
            center,
            half,
            yaw: rng.random_range(-3.2..3.2),
        }
    } else {
        Shape::Circle {
            center,
            radius: rng.random_range(0.2..2.0),
        }
    }
}

/// Parry's time of impact of a ball of radius `r` moving from `o` along unit `d`.
fn parry_cast(shape: &Shape, o: Vec2, d: Vec2, r: f32, max_t: f32) -> Option<f32> {
    let ball = Ball::new(r);
    let ball_pose = PPose::new(PVec::new(o.x, o.y), 0.0);
    let opts = ShapeCastOptions {
        max_time_of_impact: max_t,
        stop_at_penetration: false,
        ..Default::default()
    };
    let vel = PVec::new(d.x, d.y);
    let hit = match *shape {
        Shape::Box { center, half, yaw } => {
            let cub = Cuboid::new(PVec::new(half.x, half.y));
            let pose = PPose::new(PVec::new(center.x, center.y), yaw);
            cast_shapes(&ball_pose, vel, &ball, &pose, PVec::ZERO, &cub, opts)
        }
        Shape::Circle { center, radius } => {
            let b = Ball::new(radius);
            let pose = PPose::new(PVec::new(center.x, center.y), 0.0);
            cast_shapes(&ball_pose, vel, &ball, &pose, PVec::ZERO, &b, opts)
        }
        Shape::Segment { a, b } => {
            let seg = parry2d::shape::Segment::new(PVec::new(a.x, a.y), PVec::new(b.x, b.y));
            cast_shapes(
                &ball_pose,
                vel,
                &ball,
                &PPose::IDENTITY,
                PVec::ZERO,
                &seg,
                opts,
            )
        }
    };
    hit.expect("supported shapes").map(|h| h.time_of_impact)
}

/// Whether the case is decided within `eps` of a tangency, where two correct casters
/// may legitimately disagree about hit or miss.
fn near_tangent(shape: &PreparedShape, o: Vec2, d: Vec2, r: f32, max_t: f32, eps: f32) -> bool {
    // Sample the gap along the ray: a minimum within eps of r is a graze.
    let steps = 2000;
    let mut min_gap = f32::INFINITY;
    for k in 0..=steps {
        let t = max_t * k as f32 / steps as f32;
        min_gap = min_gap.min(shape.signed_distance(o + d.scale(t)));
    }
    (min_gap - r).abs() < eps || (shape.signed_distance(o) - r).abs() < eps
}

#[test]
fn disc_cast_matches_parry_on_random_scenes() {
    let mut rng = SimRng::seed_from_u64(2024);
    let (mut compared, mut hits, mut skipped, mut near_starts) = (0, 0, 0, 0);
    for _ in 0..6000 {
        let shape = random_shape(&mut rng);
        let p = shape.prepare();
        let r = if rng.random_bool(0.5) { 0.5 } else { 0.3 };
        // Half the origins are near the surface (within 1 m), some overlapping.
        let o = if rng.random_bool(0.5) {
            loop {
                let c = shape.center()
                    + Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
                let sd = p.signed_distance(c);
                if sd > 0.0 && sd < 1.0 {
                    break c;
                }
            }
        } else {
            Vec2::new(rng.random_range(-19.0..19.0), rng.random_range(-19.0..19.0))
        };
        if p.signed_distance(o) < r {
            near_starts += 1;
        }
        // Aim at the shape half the time so that many rays hit (and graze corners).
        let d = if rng.random_bool(0.5) {
            let to = shape.center()
                + Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0))
                - o;
            if to.length() < 1e-3 {
                Vec2::new(1.0, 0.0)
            } else {
                to.scale(1.0 / to.length())
            }
        } else {
            Vec2::from_angle(rng.random_range(-3.2..3.2))
        };
        let ours = p.cast_disc(o, d, r, 13.0);
        let theirs = parry_cast(&shape, o, d, r, 13.0);
        let agree = match (ours, theirs) {
            (Some(a), Some(b)) => agrees_by_gap(|q| p.signed_distance(q), o, d, r, a, b),
            (None, None) => true,
            _ => false,
        };
        if !agree {
            assert!(
                near_tangent(&p, o, d, r, 13.0, PARRY_TOL),
                "disagreement away from tangency: {shape:?} o={o:?} d={d:?} r={r} ours={ours:?} parry={theirs:?}"
            );
            skipped += 1;
            continue;
        }
        compared += 1;
        hits += ours.is_some() as usize;
    }
    assert!(compared > 5900, "compared {compared}, skipped {skipped}");
    assert!(hits > 1500, "too few hits to mean anything: {hits}");
    assert!(
        near_starts > 300,
        "too few near-surface starts: {near_starts}"
    );
}

#[test]
fn disc_cast_matches_dense_sampling_of_inflated_shapes() {
    let mut rng = SimRng::seed_from_u64(77);
    let mut hits = 0;
    for _ in 0..1500 {
        let shape = random_shape(&mut rng);
        let p = shape.prepare();
        let r = 0.5;
        let o = loop {
            let c = Vec2::new(rng.random_range(-19.0..19.0), rng.random_range(-19.0..19.0));
            if p.signed_distance(c) > r + 0.01 {
                break c;
            }
        };
        let to = shape.center() - o;
        let d = Vec2::from_angle(to.y.atan2(to.x) + rng.random_range(-0.3..0.3));
        let ours = p.cast_disc(o, d, r, 13.0);
        // First sample whose centre is within r of the shape.
        let step = 1e-3;
        let mut sampled = None;
        let mut t = 0.0;
        while t <= 13.0 {
            if p.signed_distance(o + d.scale(t)) <= r {
                sampled = Some(t);
                break;
            }
            t += step;
        }
        match (ours, sampled) {
            (Some(a), Some(b)) => {
                hits += 1;
                assert!(
                    (a - b).abs() < 3e-3,
                    "{shape:?} o={o:?} d={d:?}: {a} vs sampled {b}"
                )
            }
            (None, None) => {}
            _ => assert!(
                near_tangent(&p, o, d, r, 13.0, 3e-3),
                "{shape:?} o={o:?} d={d:?}: {ours:?} vs {sampled:?}"
            ),
        }
    }
    assert!(hits > 400, "{hits}");
}

fn wall_boxes() -> Vec<Shape> {
    let t = 5.0;
    vec![
        Shape::Box {
            center: Vec2::new(HALF + t, 0.0),
            half: Vec2::new(t, HALF + 2.0 * t),
            yaw: 0.0,
        },
        Shape::Box {
            center: Vec2::new(-HALF - t, 0.0),
            half: Vec2::new(t, HALF + 2.0 * t),
            yaw: 0.0,
        },
        Shape::Box {
            center: Vec2::new(0.0, HALF + t),
            half: Vec2::new(HALF + 2.0 * t, t),
            yaw: 0.0,
        },
        Shape::Box {
            center: Vec2::new(0.0, -HALF - t),
            half: Vec2::new(HALF + 2.0 * t, t),
            yaw: 0.0,
        },
    ]
}

#[test]
fn wall_cast_matches_parry() {
    let mut rng = SimRng::seed_from_u64(5);
    let walls = wall_boxes();
    for _ in 0..3000 {
        let r = 0.5;
        let o = Vec2::new(rng.random_range(-19.4..19.4), rng.random_range(-19.4..19.4));
        let d = Vec2::from_angle(rng.random_range(-3.2..3.2));
        let ours = cast_arena_walls(o, d, HALF, r).min(100.0);
        let theirs = walls
            .iter()
            .filter_map(|w| parry_cast(w, o, d, r, 100.0))
            .fold(100.0f32, f32::min);
        let sdf = |p: Vec2| {
            walls
                .iter()
                .map(|w| w.signed_distance(p))
                .fold(f32::INFINITY, f32::min)
        };
        assert!(
            agrees_by_gap(sdf, o, d, r, ours, theirs),
            "o={o:?} d={d:?}: {ours} vs {theirs}"
        );
    }
}

/// The whole sensor (walls + obstacles + target, nearest wins) against per-shape parry
/// casts, including targets hidden behind obstacles.
#[test]
fn sensor_matches_parry_on_random_scenes() {
    let sensor = RaySensor::new(&reppo_sim::config::SensorConfig::default());
    let mut rng = SimRng::seed_from_u64(99);
    let walls = wall_boxes();
    let (mut rays, mut target_hits, mut hidden_targets) = (0, 0, 0);
    let mut out = vec![
        RayHit {
            kind: HitKind::Void,
            distance: 0.0
        };
        15
    ];
    for _ in 0..1000 {
        let shapes: Vec<Shape> = (0..rng.random_range(1..10))
            .map(|_| random_shape(&mut rng))
            .collect();
        let prepared: Vec<PreparedShape> = shapes.iter().map(Shape::prepare).collect();
        let free = |p: Vec2| {
            prepared.iter().all(|s| s.signed_distance(p) > 0.35)
                && p.x.abs() < 19.5
                && p.y.abs() < 19.5
        };
        let o = loop {
            let c = Vec2::new(rng.random_range(-19.0..19.0), rng.random_range(-19.0..19.0));
            if free(c) {
                break c;
            }
        };
        let target = loop {
            let c = o + Vec2::from_angle(rng.random_range(-3.2..3.2))
                .scale(rng.random_range(1.5..12.0));
            if free(c) {
                break c;
            }
        };
        let heading = (target - o).y.atan2((target - o).x) + rng.random_range(-1.0..1.0);
        sensor.sense(o, heading, HALF, &prepared, target, 0.5, &mut out);
        for (k, hit) in out.iter().enumerate() {
            let d = Vec2::from_angle(heading + sensor.offsets()[k]);
            let obst = shapes
                .iter()
                .chain(&walls)
                .filter_map(|s| parry_cast(s, o, d, 0.5, 13.0))
                .fold(f32::INFINITY, f32::min);
            let tgt = parry_cast(
                &Shape::Circle {
                    center: target,
                    radius: 0.5,
                },
                o,
                d,
                0.5,
                13.0,
            )
            .unwrap_or(f32::INFINITY);
            let graze = shapes
                .iter()
                .chain(&walls)
                .any(|s| near_tangent(&s.prepare(), o, d, 0.5, 13.0, PARRY_TOL))
                || (tgt.is_finite() && (tgt - obst).abs() < 2.0 * PARRY_TOL)
                || (obst - 13.0).abs() < 2.0 * PARRY_TOL
                || (tgt - 13.0).abs() < 2.0 * PARRY_TOL
                || near_tangent(
                    &Shape::Circle {
                        center: target,
                        radius: 0.5,
                    }
                    .prepare(),
                    o,
                    d,
                    0.5,
                    13.0,
                    PARRY_TOL,
                );
            if graze {
                continue;
            }
            rays += 1;
            let (kind, dist) = if tgt < obst && tgt <= 13.0 {
                (HitKind::Target, tgt)
            } else if obst <= 13.0 {
                (HitKind::Obstacle, obst)
            } else {
                (HitKind::Void, 13.0)
            };
            if tgt.is_finite() && obst < tgt {
                hidden_targets += 1;
            }
            target_hits += (kind == HitKind::Target) as usize;
            assert_eq!(
                hit.kind, kind,
                "ray {k} o={o:?} target={target:?} shapes={shapes:?}"
            );
            let sdf = |p: Vec2| {
                let s = shapes
                    .iter()
                    .chain(&walls)
                    .map(|w| w.signed_distance(p))
                    .fold(f32::INFINITY, f32::min);
                if kind == HitKind::Target {
                    (p - target).length() - 0.5
                } else {
                    s
                }
            };
            assert!(
                agrees_by_gap(sdf, o, d, 0.5, hit.distance, dist),
                "ray {k}: {} vs {}",
                hit.distance,
                dist
            );
        }
    }
    assert!(rays > 13000, "{rays}");
    assert!(target_hits > 1000, "{target_hits}");
    assert!(
        hidden_targets > 100,
        "targets behind obstacles must be exercised: {hidden_targets}"
    );
}

#[test]
fn circle_cast_agrees_with_parry_ball() {
    let mut rng = SimRng::seed_from_u64(3);
    for _ in 0..2000 {
        let c = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        let o = Vec2::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0));
        let d = Vec2::from_angle(rng.random_range(-3.2..3.2));
        let s = Shape::Circle {
            center: c,
            radius: 0.5,
        };
        let ours = cast_circle(o - c, d, 1.0, 13.0);
        let theirs = parry_cast(&s, o, d, 0.5, 13.0);
        match (ours, theirs) {
            (Some(a), Some(b)) => assert!(close_to_parry(a, b)),
            (None, None) => {}
            _ => assert!(
                near_tangent(&s.prepare(), o, d, 0.5, 13.0, PARRY_TOL),
                "{o:?} {d:?} {ours:?} {theirs:?}"
            ),
        }
    }
}
