//! Domain randomisation (issue 25, item 3): sensor noise, dropout, actuation noise and
//! wind are pure functions of the episode seed and step, perturb what they say they do,
//! leave the rewards on the true readings, and survive a snapshot and restore.

use rand::SeedableRng;
use reppo_sim::noise::NoiseConfig;
use reppo_sim::{
    AutoReset, HitKind, ObsMode, Pose, ScenarioKind, SimConfig, SimRng, Slot, UavEnv, Vec2,
};

fn noisy(noise: NoiseConfig) -> SimConfig {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    cfg.noise = noise;
    cfg.check_feasible().unwrap();
    cfg
}

/// Observations and rewards of `steps` steps of a fixed action sequence.
fn fly(cfg: &SimConfig, seed: u64, steps: usize) -> (Vec<Vec<f32>>, Vec<f32>) {
    let mut env = UavEnv::new(cfg, seed);
    let mut obs = vec![0.0; 64];
    let (mut all, mut rewards) = (Vec::new(), Vec::new());
    for k in 0..steps {
        let turn = ((k % 7) as f32 - 3.0) / 3.0;
        let info = env.step(&[0.2, turn]);
        env.observe(ObsMode::Absolute, &mut obs);
        all.push(obs.clone());
        rewards.push(info.reward);
        if info.terminated || info.truncated {
            break;
        }
    }
    (all, rewards)
}

#[test]
fn noise_is_a_pure_function_of_the_episode_and_off_changes_nothing() {
    let cfg = noisy(NoiseConfig {
        distance_sd: 0.3,
        dropout: 0.1,
        action_sd: 0.2,
        wind: 0.5,
    });
    assert_eq!(fly(&cfg, 4, 60), fly(&cfg, 4, 60));
    assert_ne!(
        fly(&cfg, 4, 60).0,
        fly(&noisy(NoiseConfig::default()), 4, 60).0
    );
    // Off is the paper's world: the config is written as before, without `[noise]`.
    let plain = SimConfig::for_scenario(ScenarioKind::B);
    assert_eq!(plain.noise, NoiseConfig::default());
    assert!(!plain.to_toml().contains("[noise]"));
    assert!(cfg.to_toml().contains("[noise]"));
    assert_eq!(SimConfig::from_toml(&cfg.to_toml()).unwrap(), cfg);
}

#[test]
fn full_dropout_blinds_the_observation_but_not_the_reward() {
    let cfg = noisy(NoiseConfig {
        dropout: 1.0,
        ..NoiseConfig::default()
    });
    let mut env = UavEnv::new(&cfg, 2);
    // Along the north wall: the true readings see it within the safe distance.
    env.set_state(
        Pose {
            pos: Vec2::new(0.0, 19.0),
            heading: 0.0,
            speed: 0.0,
        },
        Vec2::new(-15.0, -15.0),
    );
    let info = env.step(&[-1.0, 0.0]);
    assert!(info.components.avoidance < 0.0, "the reward reads the wall");
    assert!(env.hits().iter().any(|h| h.kind == HitKind::Obstacle));
    let mut obs = vec![0.0; 64];
    env.observe(ObsMode::Absolute, &mut obs);
    for ray in obs[..60].chunks(4) {
        assert_eq!(&ray[..3], &[1.0, 0.0, 0.0], "every ray reads void");
    }
}

#[test]
fn distance_noise_is_unbiased_bounded_and_keeps_the_kind() {
    let sd = 0.5;
    let cfg = noisy(NoiseConfig {
        distance_sd: sd,
        ..NoiseConfig::default()
    });
    let truth = noisy(NoiseConfig::default());
    let (mut sum, mut sq, mut n) = (0.0f64, 0.0f64, 0usize);
    for seed in 0..40 {
        let (a, _) = fly(&cfg, seed, 40);
        let (b, _) = fly(&truth, seed, 40);
        for (oa, ob) in a.iter().zip(&b) {
            for (ra, rb) in oa[..60].chunks(4).zip(ob[..60].chunks(4)) {
                assert_eq!(&ra[..3], &rb[..3], "the one-hot kind is kept");
                assert!((0.0..=1.0).contains(&ra[3]));
                // Rays well inside the sensor's range (clipping aside), in metres.
                if rb[0] == 0.0 && rb[3] > 0.3 && rb[3] < 0.7 {
                    let e = f64::from(ra[3] - rb[3]) * 13.0;
                    sum += e;
                    sq += e * e;
                    n += 1;
                }
            }
        }
    }
    assert!(n > 500, "{n} rays");
    let mean = sum / n as f64;
    let sd_hat = (sq / n as f64 - mean * mean).sqrt();
    assert!(mean.abs() < 0.05, "mean error {mean}");
    assert!((sd_hat - f64::from(sd)).abs() < 0.05, "sd {sd_hat}");
}

#[test]
fn a_hovering_uav_drifts_with_a_steady_wind() {
    let cfg = noisy(NoiseConfig {
        wind: 2.0,
        ..NoiseConfig::default()
    });
    let mut drifted = 0;
    for seed in 0..10 {
        let wind = cfg.noise.wind_of(seed);
        assert!(wind.length() <= 2.0);
        let mut env = UavEnv::new(&cfg, seed);
        env.set_state(
            Pose {
                pos: Vec2::new(0.0, 0.0),
                heading: 0.0,
                speed: 0.0,
            },
            Vec2::new(15.0, 15.0),
        );
        let p0 = env.pose().pos;
        let info = env.step(&[-1.0, 0.0]); // speed 0: only the wind moves it
        if info.outcome == reppo_sim::Outcome::Running {
            let moved = env.pose().pos - p0;
            let want = wind.scale(cfg.uav.dt);
            assert!((moved - want).length() < 1e-4, "{moved:?} vs {want:?}");
            drifted += 1;
        }
    }
    assert!(drifted >= 5, "{drifted} of 10 episodes drifted freely");
}

#[test]
fn actuation_noise_moves_the_same_action_differently_but_stays_clipped() {
    let cfg = noisy(NoiseConfig {
        action_sd: 0.5,
        ..NoiseConfig::default()
    });
    let mut env = UavEnv::new(&cfg, 5);
    let mut headings = Vec::new();
    for _ in 0..10 {
        env.step(&[0.0, 0.0]);
        let p = env.pose();
        assert!(p.speed >= 0.0 && p.speed <= cfg.uav.max_speed);
        headings.push(p.heading);
    }
    headings.dedup();
    assert!(headings.len() > 5, "{headings:?}");
}

#[test]
fn a_restored_slot_continues_the_same_noisy_episode() {
    let cfg = noisy(NoiseConfig {
        distance_sd: 0.3,
        dropout: 0.2,
        action_sd: 0.3,
        wind: 1.0,
    });
    let mut a = Slot::new(&cfg, SimRng::seed_from_u64(9));
    let (mut o, mut f) = (vec![0.0; 64], vec![0.0; 64]);
    for _ in 0..7 {
        a.step(
            &[0.3, 0.1],
            AutoReset::SameStep,
            ObsMode::Relative,
            &mut o,
            &mut f,
        );
    }
    let snap = a.snapshot();
    let mut b = Slot::new(&cfg, SimRng::seed_from_u64(1));
    b.restore(&snap);
    let (mut ob, mut fb) = (vec![0.0; 64], vec![0.0; 64]);
    for _ in 0..20 {
        let sa = a.step(
            &[0.3, -0.2],
            AutoReset::SameStep,
            ObsMode::Relative,
            &mut o,
            &mut f,
        );
        let sb = b.step(
            &[0.3, -0.2],
            AutoReset::SameStep,
            ObsMode::Relative,
            &mut ob,
            &mut fb,
        );
        assert_eq!(sa, sb);
        assert_eq!(o, ob);
    }
}

#[test]
fn bad_noise_names_its_field() {
    for (noise, field) in [
        (
            NoiseConfig {
                distance_sd: -1.0,
                ..NoiseConfig::default()
            },
            "noise.distance_sd",
        ),
        (
            NoiseConfig {
                dropout: 1.5,
                ..NoiseConfig::default()
            },
            "noise.dropout",
        ),
        (
            NoiseConfig {
                action_sd: f32::NAN,
                ..NoiseConfig::default()
            },
            "noise.action_sd",
        ),
        (
            NoiseConfig {
                wind: 1000.0,
                ..NoiseConfig::default()
            },
            "noise.wind",
        ),
    ] {
        let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
        cfg.noise = noise;
        assert_eq!(cfg.validate().unwrap_err().field, field);
    }
    let mut n = NoiseConfig::default();
    assert_eq!(n.set("gust", 1.0).unwrap_err().field, "noise.gust");
}
