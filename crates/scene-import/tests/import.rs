//! The GeoJSON import of a hand-checked footprint: a 0.0003 deg x 0.0002 deg block at
//! 47 N with a courtyard, whose metric size was worked out by hand from the WGS84 radii
//! of curvature at its centre (47.0001 N): east-west 22.8168 m, north-south 22.2342 m,
//! 507.31 m^2 less the courtyard. The exact geodesic (geographiclib) is the second,
//! independent reference for every vertex.

use geographiclib_rs::{Geodesic, InverseGeodesic};
use reppo_scene_import::{import_geojson, ImportError, ImportOptions, LocalProjection};
use reppo_sim::scene::{polygon_area, Obstacle};
use reppo_sim::Vec2;

const BLOCK: &str = r#"{"type": "FeatureCollection", "features": [
  {"type": "Feature", "properties": {"name": "block"}, "geometry": {"type": "Polygon", "coordinates": [
    [[8.5, 47.0], [8.5003, 47.0], [8.5003, 47.0002], [8.5, 47.0002], [8.5, 47.0]],
    [[8.5001, 47.00005], [8.5002, 47.00005], [8.5002, 47.00015], [8.5001, 47.00015], [8.5001, 47.00005]]
  ]}},
  {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [8.5, 47.0]}}
]}"#;

fn ring(points: &[[f32; 2]]) -> Vec<Vec2> {
    let mut r: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    if r.first() == r.last() {
        r.pop();
    }
    r
}

#[test]
fn a_hand_checked_footprint_has_its_size_area_and_vertices_within_a_decimetre() {
    let imp = import_geojson(BLOCK, &ImportOptions::default()).unwrap();
    assert_eq!((imp.polygons, imp.holes, imp.skipped), (1, 1, 1));
    assert!((imp.origin.0 - 47.0001).abs() < 1e-12 && (imp.origin.1 - 8.50015).abs() < 1e-12);
    let Obstacle::Polygon { points, holes } = &imp.scene.obstacles[0] else {
        panic!("a polygon")
    };
    let outer = ring(points);
    assert_eq!(outer.len(), 4);
    // By hand: half extents 11.4084 m east, 11.1171 m north of the centre.
    let (hx, hy) = (22.816_757 / 2.0, 22.234_169 / 2.0);
    let expect = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)];
    for (p, (x, y)) in outer.iter().zip(expect) {
        assert!(
            (p.x as f64 - x).abs() < 0.1 && (p.y as f64 - y).abs() < 0.1,
            "{p:?} vs ({x}, {y})"
        );
    }
    let courtyard = ring(&holes[0]);
    let area = polygon_area(&outer) - polygon_area(&courtyard);
    // 507.31 m^2 less the courtyard (a third of the width, half the height).
    let expect_area = 507.311_62 * (1.0 - 1.0 / 6.0);
    assert!((area - expect_area).abs() < 0.5, "{area} vs {expect_area}");
    // Every vertex against the exact geodesic from the origin.
    let g = Geodesic::wgs84();
    let corners = [
        (47.0, 8.5),
        (47.0, 8.5003),
        (47.0002, 8.5003),
        (47.0002, 8.5),
    ];
    for (p, (lat, lon)) in outer.iter().zip(corners) {
        let (s, azi, _, _): (f64, f64, f64, f64) = g.inverse(imp.origin.0, imp.origin.1, lat, lon);
        let (gx, gy) = (s * azi.to_radians().sin(), s * azi.to_radians().cos());
        assert!((p.x as f64 - gx).hypot(p.y as f64 - gy) < 0.1);
    }
    assert!(
        imp.max_projection_error < 0.01,
        "{}",
        imp.max_projection_error
    );
    // The arena holds it with the margin, centred on the origin.
    let [w, h] = imp.scene.arena.size.unwrap();
    assert!(
        (w as f64 - (22.8168 + 20.0)).abs() < 0.01 && (h as f64 - (22.2342 + 20.0)).abs() < 0.01
    );
    imp.scene.check().unwrap();
}

#[test]
fn the_projection_error_grows_as_documented() {
    // 1 km from the origin at 47 N: under 0.2 m; 100 m: under 2 mm.
    let p = LocalProjection::new(47.0, 8.5);
    for (dlat, dlon, bound) in [
        (0.0009, 0.0, 0.002),
        (0.0, 0.0013, 0.002),
        (0.006, 0.009, 0.2),
    ] {
        let (x, y) = p.project(47.0 + dlat, 8.5 + dlon);
        let (gx, gy) = p.geodesic(47.0 + dlat, 8.5 + dlon);
        let err = (x - gx).hypot(y - gy);
        assert!(err < bound, "{dlat} {dlon}: {err}");
    }
}

#[test]
fn bad_input_names_the_feature() {
    let bowtie = r#"{"type": "Feature", "properties": {"name": "knot"}, "geometry": {"type": "Polygon", "coordinates": [
      [[8.5, 47.0], [8.5003, 47.0002], [8.5003, 47.0], [8.5, 47.0002], [8.5, 47.0]]]}}"#;
    let e = import_geojson(bowtie, &ImportOptions::default()).unwrap_err();
    assert!(
        matches!(e, ImportError::Scene { .. }) && e.to_string().contains("self-intersecting"),
        "{e}"
    );
    let named = format!(r#"{{"type": "FeatureCollection", "features": [{bowtie}]}}"#);
    let e = import_geojson(&named, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("feature 0 (knot)"), "{e}");
    let e = import_geojson(
        r#"{"type": "Point", "coordinates": [8.5, 47.0]}"#,
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, ImportError::NoPolygons { skipped: 1 }), "{e}");
    let e = import_geojson("{not json", &ImportOptions::default()).unwrap_err();
    assert!(matches!(e, ImportError::Parse(_)), "{e}");
    let far = r#"{"type": "Polygon", "coordinates": [[[8.5, 47.0], [8.6, 47.0], [8.6, 47.1], [8.5, 47.0]]]}"#;
    let e = import_geojson(far, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("too large"), "{e}");
    let bad = r#"{"type": "Polygon", "coordinates": [[[8.5, 97.0], [8.6, 47.0], [8.6, 47.1], [8.5, 97.0]]]}"#;
    let e = import_geojson(bad, &ImportOptions::default()).unwrap_err();
    assert!(matches!(e, ImportError::BadPosition { .. }), "{e}");
}

#[test]
fn the_committed_sample_imports_to_the_committed_scene() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
    let text = std::fs::read_to_string(dir.join("footprints.geojson")).unwrap();
    let imp = import_geojson(
        &text,
        &ImportOptions {
            name: "footprints".into(),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    let committed = reppo_sim::Scene::load(&dir.join("footprints.toml")).unwrap();
    assert_eq!(imp.scene.obstacles, committed.obstacles);
    assert_eq!(imp.scene.arena, committed.arena);
    // The L-shaped house was designed 24 m x 20 m.
    let Obstacle::Polygon { points, .. } = &imp.scene.obstacles[0] else {
        panic!()
    };
    let r = ring(points);
    let (lo, hi) = r.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p.x), hi.max(p.x))
    });
    assert!((hi - lo - 24.0).abs() < 0.01, "{}", hi - lo);
    assert!((polygon_area(&r) - (24.0 * 8.0 + 10.0 * 12.0)).abs() < 0.1);
}

/// A 7 m x 5.5 m footprint on Taveuni (Fiji), which the 180th meridian crosses.
const ACROSS_180: &str = r#"{"type": "Feature", "properties": {"name": "hut"}, "geometry": {"type": "Polygon", "coordinates": [
  [[179.999967, -16.80002], [-179.999967, -16.80002], [-179.999967, -16.79997], [179.999967, -16.79997], [179.999967, -16.80002]]]}}"#;

/// The x extent of a scene's first polygon.
fn width(imp: &reppo_scene_import::Imported) -> f32 {
    let Obstacle::Polygon { points, .. } = &imp.scene.obstacles[0] else {
        panic!("a polygon")
    };
    let (lo, hi) = points.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p[0]), hi.max(p[0]))
    });
    hi - lo
}

/// Regression (issue 20): longitudes 179.99995 and -179.99995 were 360 degrees apart, so a
/// few metres' footprint became a 40,075 km arena and was refused as too large.
#[test]
fn a_footprint_across_the_antimeridian_is_metres_wide_not_the_earth() {
    let imp = import_geojson(ACROSS_180, &ImportOptions::default()).unwrap();
    // The default origin is on the footprint, at the antimeridian, not at longitude 0.
    assert!((imp.origin.0 + 16.799_995).abs() < 1e-9, "{:?}", imp.origin);
    assert!(
        (imp.origin.1.abs() - 180.0).abs() < 1e-9,
        "{:?}",
        imp.origin
    );
    // Its width against the exact geodesic along the parallel (0.000066 degrees of
    // longitude: 7.03 m at 16.8 S).
    let (s, _, _, _): (f64, f64, f64, f64) =
        Geodesic::wgs84().inverse(-16.799_995, 179.999_967, -16.799_995, -179.999_967);
    let w = width(&imp);
    assert!((w as f64 - s).abs() < 0.005, "{w} m vs {s} m");
    assert!((6.9..7.1).contains(&w), "{w}");
    let [aw, ah] = imp.scene.arena.size.unwrap();
    assert!((aw - (w + 20.0)).abs() < 0.01 && ah < 30.0, "{aw} x {ah}");
    assert!(imp.extent < 5.0 && imp.max_projection_error < 0.001);
    imp.scene.check().unwrap();
    // Either name of the meridian as the origin, or an origin just west of it, gives the
    // same footprint.
    for lon0 in [180.0, -180.0, 179.99999, -179.99999] {
        let o = ImportOptions {
            origin: Some((-16.8, lon0)),
            ..ImportOptions::default()
        };
        let other = import_geojson(ACROSS_180, &o).unwrap();
        assert!(
            (width(&other) - w).abs() < 0.002,
            "{lon0}: {}",
            width(&other)
        );
    }
}

/// Regression (issue 20): a ring whose last position is not its first (RFC 7946 requires
/// closed rings) was accepted silently.
#[test]
fn an_open_ring_is_refused_naming_its_feature_and_ring() {
    let open_outer = r#"{"type": "FeatureCollection", "features": [
      {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [
        [[8.5, 47.0], [8.5003, 47.0], [8.5003, 47.0002], [8.5, 47.0002], [8.5, 47.0]]]}},
      {"type": "Feature", "properties": {"name": "shed"}, "geometry": {"type": "Polygon", "coordinates": [
        [[8.5, 47.0], [8.5003, 47.0], [8.5003, 47.0002], [8.5, 47.0002]]]}}
    ]}"#;
    let e = import_geojson(open_outer, &ImportOptions::default()).unwrap_err();
    assert!(matches!(e, ImportError::OpenRing { .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("feature 1 (shed)") && text.contains("ring 0 (outer) is not closed"),
        "{text}"
    );
    assert!(
        text.contains("[8.5, 47.0]") && text.contains("[8.5, 47.0002]"),
        "{text}"
    );
    // An open hole, in a feature known by its id.
    let open_hole = r#"{"type": "Feature", "id": 42, "properties": null, "geometry": {"type": "Polygon", "coordinates": [
        [[8.5, 47.0], [8.5003, 47.0], [8.5003, 47.0002], [8.5, 47.0002], [8.5, 47.0]],
        [[8.5001, 47.00005], [8.5002, 47.00005], [8.5002, 47.00015], [8.5001, 47.00015]]]}}"#;
    let e = import_geojson(open_hole, &ImportOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("feature 0 (id 42)") && text.contains("ring 1 (hole 0) is not closed"),
        "{text}"
    );
    // ... or by an `id` property.
    let by_prop = open_hole.replace(
        r#""id": 42, "properties": null"#,
        r#""properties": {"id": "b-7"}"#,
    );
    let e = import_geojson(&by_prop, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("feature 0 (id b-7)"), "{e}");
}

/// Regression (issue 20): the reason was both in the message and the error's source, so
/// `reppo scene import` (anyhow's `{:#}`) printed it twice.
#[test]
fn a_refused_footprint_states_its_reason_once() {
    let bowtie = r#"{"type": "Polygon", "coordinates": [
      [[8.5, 47.0], [8.5003, 47.0002], [8.5003, 47.0], [8.5, 47.0002], [8.5, 47.0]]]}"#;
    let e = import_geojson(bowtie, &ImportOptions::default()).unwrap_err();
    assert_eq!(e.to_string().matches("self-intersecting").count(), 1, "{e}");
    assert!(
        std::error::Error::source(&e).is_none(),
        "the reason is in the message"
    );
}
