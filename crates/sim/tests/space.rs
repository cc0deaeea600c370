//! Free altitude (`b3d`, `city3d`): the 3D sensor against `parry3d` on 10^5 casts in
//! seeded random scenes, no tunnelling over 10^5 fast random steps, the state and
//! DRPAR's relative altitude, determinism and checkpoint restore.

use parry3d::math::{Pose as PPose, Vector as PVec};
use parry3d::query::{cast_shapes, ShapeCastOptions};
use parry3d::shape::{Ball, Cuboid, Shape};

#[path = "support/parry3d_ref.rs"]
mod parry3d_ref;
use parry3d_ref::parry_of;
use rand::{Rng, SeedableRng};
use reppo_sim::geometry3::Vec3;
use reppo_sim::{
    HitKind, ObsMode, Outcome, Pose, ScenarioKind, SimConfig, SimRng, Slot, UavEnv, Vec2,
};

/// The walls, ground and ceiling as thick parry boxes just outside the flying volume.
fn boundary(h: f32, ceiling: f32) -> Vec<(PPose, Box<dyn Shape>)> {
    let slab = |c: [f32; 3], e: [f32; 3]| -> (PPose, Box<dyn Shape>) {
        (
            PPose::new(PVec::new(c[0], c[1], c[2]), PVec::ZERO),
            Box::new(Cuboid::new(PVec::new(e[0], e[1], e[2]))),
        )
    };
    let (w, z) = (h + 2.0, ceiling + 2.0);
    vec![
        slab([h + 1.0, 0.0, 0.5 * ceiling], [1.0, w, z]),
        slab([-h - 1.0, 0.0, 0.5 * ceiling], [1.0, w, z]),
        slab([0.0, h + 1.0, 0.5 * ceiling], [w, 1.0, z]),
        slab([0.0, -h - 1.0, 0.5 * ceiling], [w, 1.0, z]),
        slab([0.0, 0.0, -1.0], [w, w, 1.0]),
        slab([0.0, 0.0, ceiling + 1.0], [w, w, 1.0]),
    ]
}

fn parry_ray(
    shapes: &[(PPose, Box<dyn Shape>)],
    o: Vec3,
    d: Vec3,
    r: f32,
    max_t: f32,
) -> Option<f32> {
    let ball = Ball::new(r);
    let at = PPose::new(PVec::new(o.x, o.y, o.z), PVec::ZERO);
    let opts = ShapeCastOptions {
        max_time_of_impact: max_t,
        stop_at_penetration: false,
        ..Default::default()
    };
    shapes
        .iter()
        .filter_map(|(pose, s)| {
            cast_shapes(
                &at,
                PVec::new(d.x, d.y, d.z),
                &ball,
                pose,
                PVec::ZERO,
                s.as_ref(),
                opts,
            )
            .unwrap()
            .map(|h| h.time_of_impact)
        })
        .fold(None, |m: Option<f32>, t| Some(m.map_or(t, |m| m.min(t))))
}

/// Signed clearance of a point from everything solid in the env's layout.
fn clearance(env: &UavEnv, p: Vec3) -> f32 {
    let cfg = env.config();
    let h = env.layout().half_size;
    let wall = h - p.x.abs().max(p.y.abs());
    let floor = p.z.min(cfg.space().ceiling - p.z);
    env.solids()
        .iter()
        .fold(wall.min(floor), |m, s| m.min(s.signed_distance(p)))
}

#[test]
fn the_3d_sensor_matches_parry3d_over_100k_casts() {
    let mut rng = SimRng::seed_from_u64(12);
    let (mut casts, mut labels_compared, mut label_agree) = (0usize, 0usize, 0usize);
    let mut max_err = 0.0f32;
    let mut grazes = 0usize;
    let mut beyond = 0usize;
    for (scenario, poses) in [(ScenarioKind::B3d, 1400), (ScenarioKind::City3d, 900)] {
        let cfg = SimConfig::for_scenario(scenario);
        let mut env = UavEnv::new(&cfg, 1);
        for k in 0..poses {
            if k % 50 == 0 {
                env.reset(rng.random());
            }
            let h = env.layout().half_size - 1.0;
            let ceiling = cfg.space().ceiling;
            // A pose in free space (clear of everything by more than the cast radius).
            let (pos, z) = loop {
                let p = Vec2::new(rng.random_range(-h..h), rng.random_range(-h..h));
                let z = rng.random_range(1.0..ceiling - 1.0);
                if clearance(&env, Vec3::new(p.x, p.y, z)) > cfg.sensor.cast_radius + 0.01 {
                    break (p, z);
                }
            };
            let heading = rng.random_range(-3.1..3.1);
            let target = env.target();
            env.set_state(
                Pose {
                    pos,
                    heading,
                    speed: 0.0,
                },
                target,
            );
            env.restore_altitude(z, 0.0);
            let (_, tz) = env.space_heights().unwrap();
            let mut world = boundary(env.layout().half_size, ceiling);
            world.extend(env.solids().iter().map(parry_of));
            let tball: Vec<(PPose, Box<dyn Shape>)> = vec![(
                PPose::new(PVec::new(target.x, target.y, tz), PVec::ZERO),
                Box::new(Ball::new(cfg.target.radius)),
            )];
            let o = Vec3::new(pos.x, pos.y, z);
            let n = cfg.sensor.rays as usize;
            for (i, hit) in env.hits().iter().enumerate() {
                let (j, kk) = (i / n, i % n);
                let e = cfg.space().elevations_deg[j].to_radians();
                let phi = env.sensor().offsets()[kk];
                let d = Vec3::from_angles(heading + phi, e);
                let len = cfg.sensor.length;
                let r = cfg.sensor.cast_radius;
                let obstacle = parry_ray(&world, o, d, r, len);
                let tgt = parry_ray(&tball, o, d, r, len);
                casts += 1;
                let (kind, dist) = match (obstacle, tgt) {
                    (Some(a), Some(b)) if b < a => (HitKind::Target, b),
                    (Some(a), _) => (HitKind::Obstacle, a),
                    (None, Some(b)) => (HitKind::Target, b),
                    (None, None) => (HitKind::Void, len),
                };
                // Labels are decided unless an obstacle and the target are within
                // parry's tolerance of each other or a hit is within it of the ray's end.
                let near_end = |t: f32| (len - t).abs() < 0.05;
                let tie = matches!((obstacle, tgt), (Some(a), Some(b)) if (a - b).abs() < 0.05)
                    || (kind != HitKind::Void && near_end(dist))
                    || (hit.kind != HitKind::Void && near_end(hit.distance));
                if !tie {
                    labels_compared += 1;
                    if kind == hit.kind {
                        label_agree += 1;
                        let err = (dist - hit.distance).abs();
                        if err < 0.02 + 1e-3 * dist || kind == HitKind::Void {
                            max_err = max_err.max(err);
                        } else {
                            // At grazing incidence parry's tolerance is amplified along
                            // the ray: ours must touch exactly, parry's stop short.
                            let gap = |t: f32| {
                                let q = o + d.scale(t);
                                match kind {
                                    HitKind::Target => {
                                        (q - Vec3::new(target.x, target.y, tz)).length()
                                            - cfg.target.radius
                                    }
                                    _ => clearance(&env, q),
                                }
                            };
                            let (g_ours, g_parry) = (gap(hit.distance) - r, gap(dist) - r);
                            assert!(
                                dist < hit.distance && g_ours.abs() < 1e-3 && (-1e-3..0.02).contains(&g_parry),
                                "{scenario:?} ray {i} from {o:?} along {d:?}: ours {} (gap {g_ours}), parry {dist} (gap {g_parry})",
                                hit.distance
                            );
                            beyond += 1;
                        }
                    } else {
                        grazes += 1;
                    }
                }
            }
        }
    }
    eprintln!(
        "{casts} casts, {labels_compared} decided labels: {label_agree} agree, {grazes} differ (grazes); max distance difference {max_err:.2e} m ({beyond} further, at grazing incidence, where ours touches exactly and parry stops within its tolerance)"
    );
    assert!(casts >= 100_000, "{casts}");
    assert!(
        grazes * 1000 <= labels_compared,
        "{grazes} label disagreements"
    );
    assert!(max_err < 0.05, "{max_err}");
}

#[test]
fn no_tunnelling_at_top_speed_and_climb() {
    let mut rng = SimRng::seed_from_u64(21);
    let mut collisions = 0;
    let mut arrivals = 0;
    for (scenario, total) in [
        (ScenarioKind::B3d, 60_000usize),
        (ScenarioKind::City3d, 40_000),
    ] {
        let cfg = SimConfig::for_scenario(scenario);
        let r = cfg.uav.radius;
        let mut env = UavEnv::new(&cfg, rng.random());
        for _ in 0..total {
            let z0 = env.altitude().unwrap().0;
            let p0 = env.pose().pos;
            let climb = if rng.random_bool(0.5) {
                rng.random_range(-1.0..1.0)
            } else {
                0.0
            };
            let info = env.step(&[1.0, rng.random_range(-1.0..1.0), climb]);
            let (z1, _) = env.altitude().unwrap();
            let p1 = env.pose().pos;
            let a = Vec3::new(p0.x, p0.y, z0);
            let b = Vec3::new(p1.x, p1.y, z1);
            match info.outcome {
                Outcome::Running | Outcome::Timeout => {
                    for k in 0..=32 {
                        let q = a + (b - a).scale(k as f32 / 32.0);
                        let gap = clearance(&env, q);
                        assert!(gap > r - 1e-3, "{scenario:?}: overlap at {q:?} (gap {gap})");
                    }
                }
                Outcome::Collision => {
                    collisions += 1;
                    let gap = clearance(&env, b);
                    assert!(
                        (gap - r).abs() < 5e-3,
                        "{scenario:?}: collision must stop at contact, gap {gap}"
                    );
                }
                Outcome::Success => arrivals += 1,
            }
            if info.terminated || info.truncated {
                env.reset(rng.random());
            }
        }
    }
    assert!(collisions > 1000, "{collisions}");
    assert!(arrivals > 5, "{arrivals}");
}

#[test]
fn the_state_carries_altitude_and_drpar_is_relative_to_the_start() {
    let cfg = SimConfig::for_scenario(ScenarioKind::B3d);
    let spec = cfg.spec(ObsMode::Relative);
    assert_eq!((spec.rays, spec.state_dim, spec.action_dim), (45, 6, 3));
    let mut env = UavEnv::new(&cfg, 5);
    let mut obs = vec![0.0; spec.obs_dim()];
    env.observe(ObsMode::Relative, &mut obs);
    assert_eq!(&obs[180..183], &[0.0, 0.0, 0.0]);
    let (z0, _) = env.altitude().unwrap();
    // Climb straight up at full climb, standing still: +1.5 m in one step.
    let info = env.step(&[-1.0, 0.0, 1.0]);
    let (z1, vz) = env.altitude().unwrap();
    if info.outcome == Outcome::Running {
        assert!((z1 - z0 - 1.5).abs() < 1e-5, "{z0} -> {z1}");
        assert_eq!(vz, 1.5);
        env.observe(ObsMode::Relative, &mut obs);
        assert!((obs[182] - 1.5 / cfg.space().ceiling).abs() < 1e-6);
        assert_eq!(obs[185], 1.0);
        env.observe(ObsMode::Absolute, &mut obs);
        assert!((obs[182] - z1 / cfg.space().ceiling).abs() < 1e-6);
    }
}

#[test]
fn space_episodes_are_deterministic_and_restore_from_a_snapshot() {
    let cfg = SimConfig::for_scenario(ScenarioKind::City3d);
    let fly = |slot: &mut Slot, steps: usize, rng: &mut SimRng| -> Vec<f32> {
        let spec = cfg.spec(ObsMode::Relative);
        let (mut obs, mut fin) = (vec![0.0; spec.obs_dim()], vec![0.0; spec.obs_dim()]);
        let mut trace = Vec::new();
        for _ in 0..steps {
            let a = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            slot.step(
                &a,
                reppo_sim::AutoReset::SameStep,
                ObsMode::Relative,
                &mut obs,
                &mut fin,
            );
            trace.extend_from_slice(&obs);
        }
        trace
    };
    let mut a = Slot::new(&cfg, SimRng::seed_from_u64(4));
    let mut ra = SimRng::seed_from_u64(9);
    let first = fly(&mut a, 300, &mut ra);
    let snap = a.snapshot();
    assert!(snap.altitude.is_some());
    let mut rb = ra.clone();
    let rest_a = fly(&mut a, 300, &mut ra);
    let mut b = Slot::new(&cfg, SimRng::seed_from_u64(4));
    let again = fly(&mut b, 300, &mut SimRng::seed_from_u64(9));
    assert_eq!(first, again);
    let mut c = Slot::new(&cfg, SimRng::seed_from_u64(77));
    c.restore(&snap);
    let rest_c = fly(&mut c, 300, &mut rb);
    assert_eq!(rest_a, rest_c);
}

#[test]
fn bad_space_settings_name_the_field() {
    type Case = (&'static str, Box<dyn Fn(&mut SimConfig)>);
    let cases: Vec<Case> = vec![
        ("space.ceiling", Box::new(|c| c.space_mut().ceiling = 0.5)),
        (
            "space.climb_speed",
            Box::new(|c| c.space_mut().climb_speed = 0.0),
        ),
        (
            "space.elevations_deg",
            Box::new(|c| c.space_mut().elevations_deg.clear()),
        ),
        (
            "space.elevations_deg",
            Box::new(|c| c.space_mut().elevations_deg = vec![100.0]),
        ),
        (
            "space.pillar_min_height",
            Box::new(|c| c.space_mut().pillar_min_height = 30.0),
        ),
        (
            "space.start_min_altitude",
            Box::new(|c| c.space_mut().start_max_altitude = 40.0),
        ),
        (
            "sensor.rays",
            Box::new(|c| {
                c.sensor.rays = 20;
                c.space_mut().elevations_deg = (0..16).map(|i| i as f32).collect();
            }),
        ),
    ];
    for (field, mutate) in cases {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::B3d);
        mutate(&mut cfg);
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.field, field, "{err}");
    }
    // The planar worlds do not write [space] and are unchanged by it.
    let b = SimConfig::for_scenario(ScenarioKind::B);
    assert!(!b.to_toml().contains("[space]"));
}

/// `space.climb_held` (issue 44, item 3): the climb action is ignored, so every episode
/// keeps its start altitude and reports `v_z = 0`, `climb_speed` may be 0, episodes
/// repeat and resume from a snapshot exactly, and the field is not written when off.
#[test]
fn a_held_climb_keeps_the_start_altitude_and_resumes_exactly() {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B3d);
    cfg.space_mut().climb_held = true;
    cfg.space_mut().climb_speed = 0.0;
    cfg.validate().expect("a held climb needs no climb speed");
    let spec = cfg.spec(ObsMode::Absolute);
    let (mut obs, mut fin) = (vec![0.0; spec.obs_dim()], vec![0.0; spec.obs_dim()]);
    let mut slot = Slot::new(&cfg, SimRng::seed_from_u64(3));
    let mut rng = SimRng::seed_from_u64(5);
    let (mut episodes, mut start_z) = (0, slot.env().altitude().unwrap().0);
    let mut trace = Vec::new();
    for _ in 0..3000 {
        let a = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            if rng.random_bool(0.5) { 1.0 } else { -1.0 },
        ];
        let st = slot.step(
            &a,
            reppo_sim::AutoReset::SameStep,
            ObsMode::Absolute,
            &mut obs,
            &mut fin,
        );
        trace.extend_from_slice(&obs);
        // The state's last entry is v_z / C_z.
        assert_eq!(obs[spec.obs_dim() - 1], 0.0);
        if st.terminated || st.truncated {
            episodes += 1;
            start_z = slot.env().altitude().unwrap().0;
        } else {
            assert_eq!(slot.env().altitude().unwrap(), (start_z, 0.0));
        }
    }
    assert!(episodes >= 10, "{episodes} episodes");
    // Off by default and then not written; without the hold a zero climb speed is refused.
    let plain = SimConfig::for_scenario(ScenarioKind::B3d);
    assert!(!plain.space().climb_held);
    assert!(!serde_json::to_string(&plain)
        .unwrap()
        .contains("climb_held"));
    let mut zero = plain.clone();
    zero.space_mut().climb_speed = 0.0;
    assert!(zero
        .validate()
        .unwrap_err()
        .to_string()
        .contains("space.climb_speed"));
    // Snapshot mid-run, restore elsewhere: the same continuation.
    let snap = slot.snapshot();
    let mut other = Slot::new(&cfg, SimRng::seed_from_u64(99));
    other.restore(&snap);
    let mut ra = SimRng::seed_from_u64(8);
    let mut rb = ra.clone();
    let (mut oa, mut ob) = (obs.clone(), obs.clone());
    for _ in 0..500 {
        let a = [
            ra.random_range(-1.0..1.0),
            ra.random_range(-1.0..1.0),
            ra.random_range(-1.0..1.0),
        ];
        let b = [
            rb.random_range(-1.0..1.0),
            rb.random_range(-1.0..1.0),
            rb.random_range(-1.0..1.0),
        ];
        slot.step(
            &a,
            reppo_sim::AutoReset::SameStep,
            ObsMode::Absolute,
            &mut oa,
            &mut fin,
        );
        other.step(
            &b,
            reppo_sim::AutoReset::SameStep,
            ObsMode::Absolute,
            &mut ob,
            &mut fin,
        );
        assert_eq!(oa, ob);
    }
}
