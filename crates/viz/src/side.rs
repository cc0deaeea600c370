//! The side view of a space world's episode (free altitude): looking north, x across and
//! height up, with the ground, the ceiling, every solid's silhouette, the target ball,
//! the flown path in (x, z), and the UAV at the end.

use crate::canvas;
use crate::error::VizError;
use crate::palette;
use plotters::prelude::*;
use reppo_sim::geometry3::Solid;
use reppo_sim::Trace;
use std::path::Path;

/// Draws the side view of `trace` (a space world's; an error for a planar one) as a PNG
/// of `width` x `height` pixels.
pub fn render_side_view(
    trace: &Trace,
    width: u32,
    height: u32,
    out: &Path,
) -> Result<(), VizError> {
    let Some(space) = &trace.scene.space else {
        return Err(VizError::Invalid(
            "a side view needs a space world's trace (b3d, city3d)".into(),
        ));
    };
    canvas::prepare_output(out, "png")?;
    let h = trace.scene.half_size as f64;
    let top = space.ceiling as f64;
    let buf = canvas::draw_rgb(width, height, &out.display().to_string(), |area| {
        area.fill(&palette::BACKGROUND)?;
        let title = if trace.steps.is_empty() {
            "side view (looking north): the episode's start".to_string()
        } else {
            format!(
                "side view (looking north): {} after {} steps",
                trace.summary.outcome.name(),
                trace.summary.length
            )
        };
        let area = area.titled(&title, canvas::text_style(18.0))?;
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(-h..h, 0.0..top)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("z (m)")
            .label_style(canvas::text_style(13.0))
            .draw()?;
        // Solids, farthest (north) first, so nearer ones are drawn over them.
        let mut solids: Vec<&Solid> = space.solids.iter().collect();
        solids.sort_by(|a, b| {
            let y = |s: &Solid| s.bounding_ball().0.y;
            y(b).total_cmp(&y(a))
        });
        for s in solids {
            match *s {
                Solid::Prism {
                    center,
                    half,
                    yaw,
                    z0,
                    z1,
                } => {
                    let (sn, cs) = yaw.sin_cos();
                    let ex = (cs.abs() * half.x + sn.abs() * half.y) as f64;
                    let cx = center.x as f64;
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(cx - ex, z0 as f64), (cx + ex, (z1 as f64).min(top))],
                        palette::OBSTACLE.mix(0.55).filled(),
                    )))?;
                }
                Solid::Cylinder {
                    center,
                    radius,
                    z0,
                    z1,
                } => {
                    let (cx, r) = (center.x as f64, radius as f64);
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(cx - r, z0 as f64), (cx + r, z1 as f64)],
                        palette::OBSTACLE.mix(0.8).filled(),
                    )))?;
                }
                Solid::Ball { center, radius } => {
                    chart.draw_series(std::iter::once(Polygon::new(
                        circle(center.x as f64, center.z as f64, radius as f64),
                        palette::TREE.mix(0.7).filled(),
                    )))?;
                }
            }
        }
        let t = &trace.scene.target;
        chart.draw_series(std::iter::once(Polygon::new(
            circle(
                t.center.x as f64,
                space.target_z as f64,
                t.radius.max(0.3) as f64,
            ),
            palette::TARGET.filled(),
        )))?;
        let mut path = vec![(
            trace.initial.pose.pos.x as f64,
            trace.initial.altitude.map_or(0.0, |a| a[0]) as f64,
        )];
        path.extend(
            trace
                .steps
                .iter()
                .map(|s| (s.pose.pos.x as f64, s.altitude.map_or(0.0, |a| a[0]) as f64)),
        );
        chart.draw_series(std::iter::once(PathElement::new(
            path.clone(),
            palette::PATH.stroke_width(2),
        )))?;
        if let Some(&(x, z)) = path.last() {
            chart.draw_series(std::iter::once(Polygon::new(
                circle(x, z, trace.scene.uav_radius.max(0.3) as f64),
                palette::UAV.filled(),
            )))?;
        }
        let (x0, z0) = path[0];
        chart.draw_series(std::iter::once(PathElement::new(
            vec![
                (x0 - 0.6, z0 - 0.6),
                (x0 + 0.6, z0 - 0.6),
                (x0 + 0.6, z0 + 0.6),
                (x0 - 0.6, z0 + 0.6),
                (x0 - 0.6, z0 - 0.6),
            ],
            palette::START.stroke_width(2),
        )))?;
        Ok(())
    })?;
    canvas::save_png(&buf.0, width, height, out)
}

fn circle(x: f64, z: f64, r: f64) -> Vec<(f64, f64)> {
    (0..36)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 36.0;
            (x + r * a.cos(), z + r * a.sin())
        })
        .collect()
}
