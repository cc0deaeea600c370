//! The hand-written 3D sphere caster against parry3d's `cast_shapes` on the same random
//! rays (issue 12's ns per cast). Run with `cargo bench -p reppo-sim --bench caster3d`.

use parry3d::math::{Pose as PPose, Vector as PVec};
use parry3d::query::{cast_shapes, ShapeCastOptions};
use parry3d::shape::Ball;

#[path = "../tests/support/parry3d_ref.rs"]
mod parry3d_ref;
use parry3d_ref::parry_of;
use rand::SeedableRng;
use reppo_sim::geometry3::{Solid, Vec3};
use reppo_sim::rng::uniform;
use reppo_sim::{SimRng, Vec2};
use std::time::Instant;

fn solids(rng: &mut SimRng, kind: usize) -> Vec<Solid> {
    (0..64)
        .map(|_| {
            let center = Vec2::new(uniform(rng, -8.0, 8.0), uniform(rng, -8.0, 8.0));
            match kind {
                0 => Solid::Prism {
                    center,
                    half: Vec2::new(uniform(rng, 0.75, 2.0), uniform(rng, 0.75, 2.0)),
                    yaw: uniform(rng, -3.1, 3.1),
                    z0: 0.0,
                    z1: uniform(rng, 3.0, 20.0),
                },
                1 => Solid::Cylinder {
                    center,
                    radius: uniform(rng, 0.2, 1.2),
                    z0: 0.0,
                    z1: uniform(rng, 3.0, 20.0),
                },
                _ => Solid::Ball {
                    center: Vec3::new(center.x, center.y, uniform(rng, 3.0, 12.0)),
                    radius: uniform(rng, 0.5, 2.5),
                },
            }
        })
        .collect()
}

fn main() {
    let mut rng = SimRng::seed_from_u64(9);
    let dirs: Vec<Vec3> = (0..1024)
        .map(|_| Vec3::from_angles(uniform(&mut rng, -3.1, 3.1), uniform(&mut rng, -0.6, 0.6)))
        .collect();
    let origin = Vec3::new(0.0, 0.0, 6.0);
    for (kind, name) in ["turned prism", "vertical cylinder", "ball"]
        .iter()
        .enumerate()
    {
        let set = solids(&mut rng, kind);
        let n = 2_000_000usize;
        let t0 = Instant::now();
        let mut hits = 0usize;
        for i in 0..n {
            if set[i & 63]
                .cast_sphere(origin, dirs[i & 1023], 0.5, 13.0)
                .is_some()
            {
                hits += 1;
            }
        }
        let ours = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
        let parry: Vec<_> = set.iter().map(parry_of).collect();
        let ball = Ball::new(0.5);
        let at = PPose::new(PVec::new(origin.x, origin.y, origin.z), PVec::ZERO);
        let opts = ShapeCastOptions {
            max_time_of_impact: 13.0,
            stop_at_penetration: false,
            ..Default::default()
        };
        let m = n / 10;
        let t0 = Instant::now();
        let mut hits_p = 0usize;
        for i in 0..m {
            let (pose, shape) = &parry[i & 63];
            let d = dirs[i & 1023];
            if cast_shapes(
                &at,
                PVec::new(d.x, d.y, d.z),
                &ball,
                pose,
                PVec::ZERO,
                shape.as_ref(),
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
            "sphere cast vs {name}, random rays, 1 thread: ours {ours:.1} ns, parry3d {theirs:.1} ns ({:.1}x); hit rate {:.3} / {:.3}",
            theirs / ours,
            hits as f64 / n as f64,
            hits_p as f64 / m as f64
        );
    }
}
