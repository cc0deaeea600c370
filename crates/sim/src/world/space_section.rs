//! The free-altitude worlds' config section (`[space]`, shared by `b3d` and `city3d`):
//! the solids' heights, the ceiling, the climb and the sensor's elevations.

use crate::config::SimConfig;
use crate::error::{count, ordered, within, ConfigError};
use serde::{Deserialize, Serialize};

fn is_false(b: &bool) -> bool {
    !*b
}

/// Free altitude (`b3d`, `city3d`): heights of the solids, the ceiling, the climb action
/// and the sensor's elevations. The footprints are Scenario B's and the City's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpaceConfig {
    /// Height of the ceiling, metres (the ground is z = 0; both are obstacles).
    pub ceiling: f32,
    /// Largest climb or descent speed `C_z`, metres per second: `v_z = a2 * C_z`.
    pub climb_speed: f32,
    /// The climb held (issue 44, a learning aid): the climb action is ignored, the UAV
    /// keeps its start altitude and its state reports `v_z = 0` (the action and the state
    /// keep their widths, so a network trained held flies released: a curriculum in stages
    /// with `--init-from`). `climb_speed` may then be 0. Off, and not written, by default.
    #[serde(skip_serializing_if = "is_false")]
    pub climb_held: bool,
    /// Elevations of the sensor's fans, degrees above the horizontal (each fan is the
    /// planar sensor's `sensor.rays` rays).
    pub elevations_deg: Vec<f32>,
    /// Shortest pillar (`b3d`), metres.
    pub pillar_min_height: f32,
    /// Tallest pillar (`b3d`), metres.
    pub pillar_max_height: f32,
    /// Lowest building (`city3d`), metres.
    pub building_min_height: f32,
    /// Tallest building (`city3d`), metres.
    pub building_max_height: f32,
    /// Radius of a tree's trunk (`city3d`), metres; its canopy is a ball of the planar
    /// tree's radius on top.
    pub trunk_radius: f32,
    /// Shortest trunk, metres.
    pub trunk_min_height: f32,
    /// Tallest trunk, metres.
    pub trunk_max_height: f32,
    /// Lowest start altitude, metres.
    pub start_min_altitude: f32,
    /// Highest start altitude, metres.
    pub start_max_altitude: f32,
    /// Lowest target altitude, metres.
    pub target_min_altitude: f32,
    /// Highest target altitude, metres.
    pub target_max_altitude: f32,
}

impl Default for SpaceConfig {
    /// The `low` envelope (issue 44): a ceiling at 8 m (near the obstacles: most pillars
    /// and buildings reach it, so there is no empty sky to wait in), the fans turned down
    /// (-60, -30, 0 degrees) and targets at 1-6 m, where those fans see them.
    fn default() -> Self {
        Self {
            ceiling: 8.0,
            climb_speed: 1.5,
            climb_held: false,
            elevations_deg: vec![-60.0, -30.0, 0.0],
            pillar_min_height: 3.0,
            pillar_max_height: 20.0,
            building_min_height: 5.0,
            building_max_height: 60.0,
            trunk_radius: 0.25,
            trunk_min_height: 2.5,
            trunk_max_height: 4.0,
            start_min_altitude: 1.5,
            start_max_altitude: 6.0,
            target_min_altitude: 1.0,
            target_max_altitude: 6.0,
        }
    }
}

impl SpaceConfig {
    /// The envelope before issue 44's study: a ceiling at 30 m, fans at -30/0/+30 degrees,
    /// targets at 1-12 m, every other field the default's. The world of every
    /// free-altitude result committed before the study (their configs name it in full),
    /// reachable by config (`examples/b3d-open.toml`). Its empty sky above the pillars
    /// was the return-maximising place to wait out the step limit
    /// (docs/results/diagnosis/b3d.md), which the default envelope removed.
    pub fn open() -> Self {
        Self {
            ceiling: 30.0,
            elevations_deg: vec![-30.0, 0.0, 30.0],
            target_max_altitude: 12.0,
            ..Self::default()
        }
    }
}

/// Checks `[space]` (free altitude), naming the field; with the sensor and the UAV, which
/// it constrains.
pub(crate) fn validate_space(cfg: &SimConfig) -> Result<(), ConfigError> {
    let sp = cfg.space();
    within("space.ceiling", sp.ceiling, 2.0, false, 1000.0)?;
    // Held, the climb speed is never used: 0 is allowed.
    within(
        "space.climb_speed",
        sp.climb_speed,
        0.0,
        !sp.climb_held,
        100.0,
    )?;
    if sp.elevations_deg.is_empty() || sp.elevations_deg.len() > 16 {
        return Err(ConfigError::new(
            "space.elevations_deg",
            format!("{:?}", sp.elevations_deg),
            "must list 1 to 16 elevations",
        ));
    }
    for e in &sp.elevations_deg {
        within("space.elevations_deg", *e, -90.0, false, 90.0)?;
    }
    count(
        "sensor.rays",
        cfg.sensor.rays * sp.elevations_deg.len() as u32,
        1,
        256,
    )
    .map_err(|e| ConfigError {
        reason: "sensor.rays x the number of space.elevations_deg must be in 1..=256".into(),
        ..e
    })?;
    let pairs = [
        (
            "space.pillar_min_height",
            sp.pillar_min_height,
            "space.pillar_max_height",
            sp.pillar_max_height,
        ),
        (
            "space.building_min_height",
            sp.building_min_height,
            "space.building_max_height",
            sp.building_max_height,
        ),
        (
            "space.trunk_min_height",
            sp.trunk_min_height,
            "space.trunk_max_height",
            sp.trunk_max_height,
        ),
        (
            "space.start_min_altitude",
            sp.start_min_altitude,
            "space.start_max_altitude",
            sp.start_max_altitude,
        ),
        (
            "space.target_min_altitude",
            sp.target_min_altitude,
            "space.target_max_altitude",
            sp.target_max_altitude,
        ),
    ];
    for (lo_f, lo, hi_f, hi) in pairs {
        within(lo_f, lo, 0.0, true, 1000.0)?;
        within(hi_f, hi, 0.0, true, 1000.0)?;
        ordered(lo_f, lo, hi_f, hi)?;
    }
    within("space.trunk_radius", sp.trunk_radius, 0.01, false, 10.0)?;
    let r = cfg.uav.radius;
    for (f, lo, hi, reach) in [
        (
            "space.start_min_altitude",
            sp.start_min_altitude,
            sp.start_max_altitude,
            r,
        ),
        (
            "space.target_min_altitude",
            sp.target_min_altitude,
            sp.target_max_altitude,
            cfg.target.radius,
        ),
    ] {
        if lo < reach || hi > sp.ceiling - reach {
            return Err(ConfigError::new(
                f,
                lo,
                format!(
                    "the altitudes [{lo}, {hi}] must keep the {} m ball off the ground and below space.ceiling ({})",
                    reach, sp.ceiling
                ),
            ));
        }
    }
    Ok(())
}
