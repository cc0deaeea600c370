//! The hand-written disc caster against parry2d's `cast_shapes` on the same random rays
//! (why the simulator does not call parry in its hot loop). Run with
//! `cargo bench -p reppo-sim --bench caster`.

use parry2d::math::{Pose as PPose, Vector as PVec};
use parry2d::query::{cast_shapes, ShapeCastOptions};
use parry2d::shape::{Ball, Cuboid};
use rand::SeedableRng;
use reppo_sim::rng::uniform;
use reppo_sim::{Shape, SimRng, Vec2};
use std::time::Instant;

fn main() {
    let mut rng = SimRng::seed_from_u64(9);
    let shapes: Vec<Shape> = (0..64)
        .map(|_| Shape::Box {
            center: Vec2::new(uniform(&mut rng, -8.0, 8.0), uniform(&mut rng, -8.0, 8.0)),
            half: Vec2::new(uniform(&mut rng, 0.75, 2.0), uniform(&mut rng, 0.75, 2.0)),
            yaw: uniform(&mut rng, -3.1, 3.1),
        })
        .collect();
    let prepared: Vec<_> = shapes.iter().map(Shape::prepare).collect();
    let dirs: Vec<Vec2> = (0..1024)
        .map(|_| Vec2::from_angle(uniform(&mut rng, -3.1, 3.1)))
        .collect();
    let n = 2_000_000usize;

    let t0 = Instant::now();
    let mut hits = 0usize;
    for i in 0..n {
        if prepared[i & 63]
            .cast_disc(Vec2::new(0.0, 0.0), dirs[i & 1023], 0.5, 13.0)
            .is_some()
        {
            hits += 1;
        }
    }
    let ours = t0.elapsed().as_secs_f64() * 1e9 / n as f64;

    let ball = Ball::new(0.5);
    let opts = ShapeCastOptions {
        max_time_of_impact: 13.0,
        stop_at_penetration: false,
        ..Default::default()
    };
    let poses: Vec<(PPose, Cuboid)> = shapes
        .iter()
        .map(|s| match *s {
            Shape::Box { center, half, yaw } => (
                PPose::new(PVec::new(center.x, center.y), yaw),
                Cuboid::new(PVec::new(half.x, half.y)),
            ),
            _ => unreachable!(),
        })
        .collect();
    let m = n / 10;
    let t0 = Instant::now();
    let mut hits_p = 0usize;
    let origin = PPose::new(PVec::new(0.0, 0.0), 0.0);
    for i in 0..m {
        let (pose, cub) = &poses[i & 63];
        let d = dirs[i & 1023];
        if cast_shapes(
            &origin,
            PVec::new(d.x, d.y),
            &ball,
            pose,
            PVec::ZERO,
            cub,
            opts,
        )
        .unwrap()
        .is_some()
        {
            hits_p += 1;
        }
    }
    let theirs = t0.elapsed().as_secs_f64() * 1e9 / m as f64;
    println!(
        "disc cast vs rotated box, random rays, 1 thread ({} rays, hit rate {:.2} / {:.2})",
        n,
        hits as f64 / n as f64,
        hits_p as f64 / m as f64
    );
    println!("  hand-written : {ours:8.1} ns/cast");
    println!(
        "  parry2d 0.31 : {theirs:8.1} ns/cast  ({:.1}x slower)",
        theirs / ours
    );
}
