//! `reppo scene ...`: scene files (docs/SCENES.md): check one, or make one from real
//! building footprints.

use crate::util::load_sim_config;
use anyhow::{bail, Context, Result};
use clap::Subcommand;
use reppo_ppo::io::write_atomic;
use reppo_run::check_output_path;
use reppo_scene_import::{import_geojson, ImportOptions};
use reppo_sim::scene::Obstacle;
use std::path::PathBuf;

/// Scene subcommands.
#[derive(Subcommand)]
pub enum SceneCommand {
    /// Check a scene file under the default simulator settings (or --config's) and
    /// print what it holds.
    Check {
        /// The scene file (TOML, or JSON by extension).
        file: PathBuf,
        /// A simulator config TOML whose UAV, sensor and spawn settings apply.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Turn GeoJSON building footprints (Polygon / MultiPolygon features in WGS84, holes
    /// included) into a scene in local metres.
    Import {
        /// The GeoJSON file.
        #[arg(long)]
        geojson: PathBuf,
        /// Local origin as LAT,LON in degrees (default: the centre of the footprints'
        /// bounding box).
        #[arg(long, allow_hyphen_values = true)]
        origin: Option<String>,
        /// Free room between the footprints and the arena walls, metres.
        #[arg(long, default_value_t = 10.0)]
        arena_margin: f64,
        /// Scene name (default: the GeoJSON file's stem).
        #[arg(long)]
        name: Option<String>,
        /// Output scene TOML (not overwritten if it exists).
        #[arg(long)]
        out: PathBuf,
    },
}

fn parse_origin(s: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || {
        anyhow::anyhow!("invalid --origin {s}: expected LAT,LON in degrees, e.g. 47.3769,8.5417")
    };
    if parts.len() != 2 {
        return Err(bad());
    }
    let lat: f64 = parts[0].parse().map_err(|_| bad())?;
    let lon: f64 = parts[1].parse().map_err(|_| bad())?;
    if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
        return Err(bad());
    }
    Ok((lat, lon))
}

/// Runs a scene subcommand.
pub fn run(cmd: SceneCommand) -> Result<()> {
    match cmd {
        SceneCommand::Check { file, config } => {
            let cfg = load_sim_config(config.as_deref(), None, Some(&file))?;
            let scene = cfg.scene.as_ref().expect("a scene was loaded");
            let count = |k: &str| scene.obstacles.iter().filter(|o| o.kind() == k).count();
            let vertices: usize = scene
                .obstacles
                .iter()
                .map(|o| match o {
                    Obstacle::Polygon { points, .. } => points.len(),
                    _ => 0,
                })
                .sum();
            let arena = match (&scene.arena.size, &scene.arena.polygon) {
                (Some([w, h]), _) => format!("{w} m x {h} m rectangle"),
                (_, Some(p)) => format!("polygon of {} vertices", p.len()),
                _ => "none".into(),
            };
            let sp = &scene.spawn;
            let spawn = if !sp.pairs.is_empty() {
                format!("{} fixed start/target pairs", sp.pairs.len())
            } else {
                format!(
                    "starts in {}, targets in {} (spawn.clearance {} m, spawn.min_distance {} m)",
                    if sp.start_regions.is_empty() {
                        "the arena".to_string()
                    } else {
                        format!("{} regions", sp.start_regions.len())
                    },
                    if sp.target_regions.is_empty() {
                        "the arena".to_string()
                    } else {
                        format!("{} regions", sp.target_regions.len())
                    },
                    cfg.spawn.clearance,
                    cfg.spawn.min_distance
                )
            };
            let r = &scene.randomize;
            println!(
                "{}: ok\n  name: {}\n  arena: {arena} (positions observed divided by {} m)\n  obstacles: {} boxes, {} circles, {} polygons ({vertices} vertices)\n  spawn: {spawn}\n  randomize: jitter {} m, yaw jitter {} deg, drop probability {}",
                file.display(),
                if scene.name.is_empty() { "(none)" } else { &scene.name },
                scene.half_size(),
                count("box"),
                count("circle"),
                count("polygon"),
                r.jitter,
                r.yaw_jitter_deg,
                r.drop_probability
            );
        }
        SceneCommand::Import {
            geojson,
            origin,
            arena_margin,
            name,
            out,
        } => {
            if !(arena_margin.is_finite() && (0.0..=1000.0).contains(&arena_margin)) {
                bail!("invalid --arena-margin {arena_margin}: must be in [0, 1000] metres");
            }
            check_output_path(&out)?;
            if out.exists() {
                bail!(
                    "{} exists; choose another --out or remove it",
                    out.display()
                );
            }
            let text = std::fs::read_to_string(&geojson)
                .with_context(|| format!("cannot read {}", geojson.display()))?;
            let name = name.unwrap_or_else(|| {
                geojson
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            let opts = ImportOptions {
                origin: origin.as_deref().map(parse_origin).transpose()?,
                arena_margin,
                name,
                ..ImportOptions::default()
            };
            let imp = import_geojson(&text, &opts)
                .with_context(|| format!("importing {}", geojson.display()))?;
            let [w, h] = imp.scene.arena.size.unwrap_or([0.0, 0.0]);
            let header = format!(
                "# Imported by `reppo scene import` from {} ({} footprints, {} holes; {} other geometries skipped).\n\
                 # Local metres east (x) and north (y) of {:.7} N {:.7} E: WGS84 tangent-plane projection\n\
                 # (docs/SCENES.md); its largest vertex error against the geodesic is {:.4} m over {:.0} m.\n",
                geojson.display(),
                imp.polygons,
                imp.holes,
                imp.skipped,
                imp.origin.0,
                imp.origin.1,
                imp.max_projection_error,
                imp.extent
            );
            write_atomic(&out, format!("{header}{}", imp.scene.to_toml()).as_bytes())?;
            eprintln!(
                "wrote {}: {} footprints ({} holes) in a {w} m x {h} m arena; origin {:.7}, {:.7}; projection error <= {:.4} m over {:.0} m",
                out.display(),
                imp.polygons,
                imp.holes,
                imp.origin.0,
                imp.origin.1,
                imp.max_projection_error,
                imp.extent
            );
            if imp.skipped > 0 {
                eprintln!("skipped {} geometries that are not polygons", imp.skipped);
            }
            // The UAV-dependent checks (free room, spawns) under the default settings.
            if let Err(e) = load_sim_config(None, None, Some(&out)) {
                eprintln!("warning: under the default settings the scene is refused: {e:#}");
            }
        }
    }
    Ok(())
}
