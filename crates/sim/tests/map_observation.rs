//! The map observation (`[map]`, issue 42 item 2): off by default (the paper's
//! observation unchanged), a window of a map built only from what the observation showed,
//! inside the spec's bounds, resumed byte-identical from a snapshot, refused where it
//! does not fit.

use reppo_sim::map::{MapObsConfig, OccupancyMap, Scan, WINDOW_CHANNELS};
use reppo_sim::noise::NoiseConfig;
use reppo_sim::{ObsMode, ScenarioKind, SimConfig, UavEnv, VecEnv, VecEnvError};

fn with_map(scenario: ScenarioKind) -> SimConfig {
    let mut cfg = SimConfig::for_scenario(scenario);
    cfg.map = Some(MapObsConfig::default());
    cfg.validate().unwrap();
    cfg.check_feasible().unwrap();
    cfg
}

#[path = "support/resume.rs"]
mod resume;
use resume::action;

#[test]
fn the_map_observation_is_off_by_default_and_the_paper_observation_unchanged() {
    let cfg = SimConfig::for_scenario(ScenarioKind::B);
    assert!(cfg.map.is_none());
    let spec = cfg.spec(ObsMode::Absolute);
    assert_eq!(
        (spec.map_window, spec.map_dim(), spec.obs_dim()),
        (0, 0, 64)
    );
    assert!(!cfg.to_toml().contains("[map]"));
    assert!(!serde_json::to_string(&spec).unwrap().contains("map"));
    // With it, the window follows the state: 4 channels of 9 x 9 cells.
    let spec = with_map(ScenarioKind::B).spec(ObsMode::Absolute);
    assert_eq!(
        (spec.map_window, spec.map_dim(), spec.obs_dim()),
        (9, 324, 388)
    );
    assert_eq!(spec.net_state_dim(), 4 + 324);
}

#[test]
fn every_map_observation_lies_inside_the_spec_bounds_and_its_flags_are_0_or_1() {
    for scenario in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
        for mode in [ObsMode::Absolute, ObsMode::Relative] {
            let cfg = with_map(scenario);
            let spec = cfg.spec(mode);
            let (low, high) = spec.obs_bounds();
            assert_eq!(low.len(), spec.obs_dim());
            let mut env = UavEnv::new(&cfg, 3);
            let mut obs = vec![0.0; spec.obs_dim()];
            for k in 0..300 {
                let info = env.step(&action(k));
                env.observe(mode, &mut obs);
                for (i, v) in obs.iter().enumerate() {
                    assert!(
                        low[i] <= *v && *v <= high[i],
                        "{scenario:?} {mode:?} number {i} = {v}"
                    );
                }
                let map = &obs[spec.ray_dim() + spec.state_dim..];
                assert!(map.iter().all(|&v| v == 0.0 || v == 1.0));
                if info.terminated || info.truncated {
                    env.reset(k as u64 + 100);
                }
            }
        }
    }
}

#[test]
fn the_map_is_built_only_from_the_readings_the_observation_showed() {
    // Under sensor noise the map must hold the perturbed readings (what the pilot saw),
    // never the true ones: rebuild it from the observation's own numbers and compare.
    let mut cfg = with_map(ScenarioKind::B);
    cfg.noise = NoiseConfig {
        distance_sd: 0.2,
        dropout: 0.2,
        ..Default::default()
    };
    cfg.validate().unwrap();
    let spec = cfg.spec(ObsMode::Absolute);
    let mut env = UavEnv::new(&cfg, 11);
    let (f, n) = (spec.ray_features, spec.rays);
    let length = cfg.sensor.length;
    let mut mine = OccupancyMap::new(env.layout().half_size, MapObsConfig::default().cell);
    let mut obs = vec![0.0; spec.obs_dim()];
    let half = cfg.position_scale();
    for k in 0..200 {
        env.observe(ObsMode::Absolute, &mut obs);
        let hits: Vec<_> = (0..n)
            .map(|r| {
                let o = &obs[f * r..f * (r + 1)];
                let kind = if o[2] > 0.5 {
                    reppo_sim::HitKind::Target
                } else if o[1] > 0.5 {
                    reppo_sim::HitKind::Obstacle
                } else {
                    reppo_sim::HitKind::Void
                };
                reppo_sim::RayHit {
                    kind,
                    distance: if kind == reppo_sim::HitKind::Void {
                        length
                    } else {
                        o[3] * length
                    },
                }
            })
            .collect();
        // The pose as the env holds it (the observation's is the same divided by its
        // scales; the map is kept in metres).
        let pose = env.pose();
        assert!((obs[f * n] * half - pose.pos.x).abs() < 1e-3);
        mine.integrate(&Scan {
            pos: pose.pos,
            heading: pose.heading,
            offsets: env.sensor().offsets(),
            hits: &hits,
            length,
            cast_radius: cfg.sensor.cast_radius,
            target_radius: cfg.target.radius,
        });
        let theirs = env.map().expect("a map observation has a map");
        // Distances go through the observation's `d / length`: compare the cells.
        let differ = mine
            .cells()
            .iter()
            .zip(theirs.cells())
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            differ <= 2,
            "step {k}: {differ} cells differ from the map of the observation's readings"
        );
        let info = env.step(&action(k));
        if info.terminated || info.truncated {
            break;
        }
    }
    // And not from the true readings: dropout hides obstacles the truth shows.
    let truth = {
        let mut c = cfg.clone();
        c.noise = NoiseConfig::default();
        let mut e = UavEnv::new(&c, 11);
        for k in 0..50 {
            if e.step(&action(k)).terminated {
                break;
            }
        }
        e.map().unwrap().cells().to_vec()
    };
    let noisy = {
        let mut e = UavEnv::new(&cfg, 11);
        for k in 0..50 {
            if e.step(&action(k)).terminated {
                break;
            }
        }
        e.map().unwrap().cells().to_vec()
    };
    assert_ne!(truth, noisy, "the noisy observation's map is the truth's");
}

#[test]
fn the_first_window_shows_only_the_start_visited() {
    let cfg = with_map(ScenarioKind::B);
    let spec = cfg.spec(ObsMode::Absolute);
    let env = UavEnv::new(&cfg, 5);
    let mut obs = vec![0.0; spec.obs_dim()];
    env.observe(ObsMode::Absolute, &mut obs);
    let k = spec.map_window as usize;
    let visited = &obs[spec.ray_dim() + spec.state_dim + 2 * k * k..][..k * k];
    let c = k / 2;
    assert_eq!(visited[c * k + c], 1.0, "the UAV's own cell");
    // The window is rotated into the heading frame, so a neighbour of the centre can
    // sample the same map cell (a 2 m cell's diagonal is 2.8 m); nothing further can.
    for (i, v) in visited.iter().enumerate() {
        let (r, col) = (i / k, i % k);
        if r.abs_diff(c) > 1 || col.abs_diff(c) > 1 {
            assert_eq!(*v, 0.0, "visited cell {i}");
        }
    }
    // Nothing is occupied, free or a target but what the first scan reached.
    assert!(obs[spec.ray_dim() + spec.state_dim..][..2 * k * k].contains(&1.0));
    assert_eq!(WINDOW_CHANNELS[2], "visited");
}

#[test]
fn a_slot_with_a_map_resumes_byte_identical_through_json() {
    let snap = resume::assert_slot_resumes_byte_identical(&with_map(ScenarioKind::B));
    assert!(snap.map.is_some() && snap.guide.is_none());
}

#[test]
fn a_snapshot_whose_map_does_not_fit_is_refused_naming_the_env() {
    let cfg = with_map(ScenarioKind::B);
    let mut v = VecEnv::new(&cfg, 2, 7, ObsMode::Absolute, 1).unwrap();
    let mut snap = v.snapshot();
    snap.envs[1].map = None;
    let err = v.restore(&snap).unwrap_err();
    assert!(
        matches!(err, VecEnvError::SnapshotMap { env: 1, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("[map]"), "{err}");
    let mut snap = v.snapshot();
    snap.envs[0].map.as_mut().unwrap().cells.pop();
    let err = v.restore(&snap).unwrap_err();
    assert!(err.to_string().contains("cells"), "{err}");
    let mut snap = v.snapshot();
    snap.envs[0]
        .map
        .as_mut()
        .unwrap()
        .cells
        .replace_range(0..1, "z");
    assert!(v.restore(&snap).unwrap_err().to_string().contains("hex"));
    // A world without a map refuses a snapshot that has one.
    let plain = SimConfig::for_scenario(ScenarioKind::B);
    let mut w = VecEnv::new(&plain, 2, 7, ObsMode::Absolute, 1).unwrap();
    let err = w.restore(&v.snapshot()).unwrap_err();
    assert!(err.to_string().contains("without a map"), "{err}");
}

#[test]
fn a_bad_map_setting_is_refused_naming_its_field() {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    for (window, cell, field) in [
        (4, 2.0, "map.window"),
        (1, 2.0, "map.window"),
        (9, 0.1, "map.cell"),
    ] {
        cfg.map = Some(MapObsConfig { window, cell });
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
    let mut space = SimConfig::for_scenario(ScenarioKind::B3d);
    space.map = Some(MapObsConfig::default());
    let e = space.validate().unwrap_err();
    assert_eq!(e.field, "map.window");
    assert!(e.reason.contains("planar"), "{e}");
    // From a file, the section's own names.
    let toml = "scenario = \"b\"\n[map]\nwindow = 7\ncell = 1.5\n";
    let cfg = SimConfig::from_toml(toml).unwrap();
    assert_eq!(
        cfg.map,
        Some(MapObsConfig {
            window: 7,
            cell: 1.5
        })
    );
    assert!(SimConfig::from_toml("scenario = \"b\"\n[map]\nsize = 7\n").is_err());
}
