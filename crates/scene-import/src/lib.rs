//! Building footprints from GeoJSON (RFC 7946, WGS84 longitude/latitude) into a reppo
//! [`Scene`] in local metres.
//!
//! Every `Polygon` and `MultiPolygon` (outer ring and holes) of the input becomes a
//! polygon obstacle; other geometries are counted and skipped. The arena is a rectangle
//! centred on the origin that holds every footprint with `arena_margin` metres to spare.
//!
//! **Projection.** A local tangent-plane approximation on the WGS84 ellipsoid about the
//! origin `(lat0, lon0)`:
//!
//! ```text
//! x = N(lat0) cos(lat0) (lon - lon0)      (east, metres; angles in radians)
//! y = M(lat0) (lat - lat0)                (north)
//! ```
//!
//! with `M` and `N` the meridian and prime-vertical radii of curvature at `lat0`. Its
//! error grows with the square of the distance from the origin (about `d^2 tan(lat0) /
//! (2 R)`: 1 mm at 100 m, 0.1 m at 1 km at mid latitudes). [`import_geojson`] measures it
//! for every vertex against the exact geodesic (Karney's algorithm, `geographiclib-rs`):
//! the distance and azimuth from the origin give each vertex's true position in the
//! azimuthal-equidistant frame, and the largest gap is reported.
//!
//! **Longitudes** are taken about the origin: a longitude enters as `lon0 + wrap(lon -
//! lon0)` with `wrap` into `(-180, 180]`, so a footprint across the antimeridian
//! (179.99995 and -179.99995) is a few metres wide, not the Earth's circumference. The
//! default origin is the centre of the shortest longitude interval that holds every
//! vertex (the complement of the widest gap between them around the circle).
//!
//! **Rings** must be closed (RFC 7946 section 3.1.6: the last position repeats the
//! first); an open ring is refused, naming its feature and ring.
//!
//! **Errors** carry their cause in their message (`Display`) and expose no
//! [`std::error::Error::source`], so a caller printing the chain (anyhow's `{:#}`)
//! prints each reason once.

use geographiclib_rs::{Geodesic, InverseGeodesic};
use geojson::{GeoJson, Geometry, GeometryValue};
use reppo_sim::scene::{Obstacle, Scene, SceneArena};

/// WGS84 semi-major axis, metres.
const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// How to import.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportOptions {
    /// The local origin `(lat, lon)` in degrees; the centre of the footprints' bounding
    /// box when `None`.
    pub origin: Option<(f64, f64)>,
    /// Free room between the footprints' bounding box and the arena walls, metres.
    pub arena_margin: f64,
    /// The scene's name.
    pub name: String,
    /// Vertices are rounded to this many metres (0 for none).
    pub round_to: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            origin: None,
            arena_margin: 10.0,
            name: String::new(),
            round_to: 0.001,
        }
    }
}

/// What an import produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    /// The scene (checked).
    pub scene: Scene,
    /// The origin used, `(lat, lon)` degrees.
    pub origin: (f64, f64),
    /// Footprints imported (a MultiPolygon counts its parts).
    pub polygons: usize,
    /// Holes kept.
    pub holes: usize,
    /// Features or geometries that are not polygons, skipped.
    pub skipped: usize,
    /// Largest distance between a vertex's projected position and its true position
    /// (geodesic distance and azimuth from the origin), metres.
    pub max_projection_error: f64,
    /// Largest distance of a vertex from the origin, metres.
    pub extent: f64,
}

/// Why an import failed; each names the feature.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The text is not GeoJSON.
    #[error("not valid GeoJSON: {0}")]
    Parse(String),
    /// There is nothing to import.
    #[error("the GeoJSON holds no Polygon or MultiPolygon ({skipped} other geometries skipped)")]
    NoPolygons {
        /// Geometries skipped.
        skipped: usize,
    },
    /// A coordinate is not a longitude/latitude pair in range.
    #[error("feature {feature}: position {position:?} is not [longitude, latitude] in degrees (longitude in [-180, 180], latitude in [-90, 90])")]
    BadPosition {
        /// The feature's index (and name when it has one).
        feature: String,
        /// The position.
        position: Vec<f64>,
    },
    /// A ring is not closed (its last position differs from its first).
    #[error("feature {feature}: {ring} is not closed: it starts at {first:?} but ends at {last:?} (RFC 7946: a ring's last position repeats its first)")]
    OpenRing {
        /// The feature's index (and name or id).
        feature: String,
        /// Which ring: `ring 0 (outer)` or `ring k (hole k-1)`.
        ring: String,
        /// Its first position.
        first: Vec<f64>,
        /// Its last position.
        last: Vec<f64>,
    },
    /// A ring is not a simple polygon, or the scene is refused.
    // The reason is in the message and not also a `source()`: anyhow's `{:#}` at the
    // CLI prints the chain, and printed the reason twice.
    #[error("feature {feature}: {error}")]
    Scene {
        /// The feature's index (and name or id).
        feature: String,
        /// Why.
        error: reppo_sim::ConfigError,
    },
    /// The origin is not a latitude/longitude pair in range.
    #[error("origin {0}, {1} is not a latitude in [-90, 90] and a longitude in [-180, 180]")]
    BadOrigin(f64, f64),
}

/// The local projection about an origin (see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalProjection {
    lat0: f64,
    lon0: f64,
    east_per_rad: f64,
    north_per_rad: f64,
}

impl LocalProjection {
    /// The projection about `(lat0, lon0)` in degrees.
    pub fn new(lat0: f64, lon0: f64) -> Self {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let phi = lat0.to_radians();
        let w = (1.0 - e2 * phi.sin().powi(2)).sqrt();
        let n = WGS84_A / w;
        let m = WGS84_A * (1.0 - e2) / (w * w * w);
        Self {
            lat0,
            lon0,
            east_per_rad: n * phi.cos(),
            north_per_rad: m,
        }
    }

    /// `(x, y)` metres east and north of the origin of `(lat, lon)` degrees (the
    /// longitude taken about the origin's, within half a turn).
    pub fn project(&self, lat: f64, lon: f64) -> (f64, f64) {
        let dlon = wrap_degrees(lon - self.lon0);
        (
            self.east_per_rad * dlon.to_radians(),
            self.north_per_rad * (lat - self.lat0).to_radians(),
        )
    }

    /// The true position of `(lat, lon)` in the origin's azimuthal-equidistant frame
    /// (geodesic distance along the geodesic azimuth), metres.
    pub fn geodesic(&self, lat: f64, lon: f64) -> (f64, f64) {
        let (s12, azi1, _azi2, _a12): (f64, f64, f64, f64) =
            Geodesic::wgs84().inverse(self.lat0, self.lon0, lat, lon);
        let a = azi1.to_radians();
        (s12 * a.sin(), s12 * a.cos())
    }
}

/// `d` degrees as an angle in `(-180, 180]` (`d` itself, bit for bit, when it is one).
fn wrap_degrees(d: f64) -> f64 {
    if d > -180.0 && d <= 180.0 {
        return d;
    }
    let w = d.rem_euclid(360.0);
    if w > 180.0 {
        w - 360.0
    } else {
        w
    }
}

/// The centre of the shortest interval of the circle holding every longitude of `lons`
/// (degrees, in `(-180, 180]`): the interval is what the widest gap between neighbours
/// leaves. Without a gap wider than the one across the antimeridian this is the plain
/// midpoint of the smallest and largest longitude.
fn central_longitude(mut lons: Vec<f64>) -> f64 {
    lons.sort_by(f64::total_cmp);
    let (lo, hi) = (lons[0], lons[lons.len() - 1]);
    // The gap from the largest back round to the smallest, through +-180.
    let (mut widest, mut centre) = (lo + 360.0 - hi, 0.5 * (lo + hi));
    for w in lons.windows(2) {
        let gap = w[1] - w[0];
        if gap > widest {
            // The interval runs from w[1] eastwards across +-180 to w[0].
            widest = gap;
            centre = wrap_degrees(0.5 * (w[1] + w[0] + 360.0));
        }
    }
    centre
}

/// One polygon: outer ring and holes, each a list of `(lat, lon)`.
type LatLonPolygon = Vec<Vec<(f64, f64)>>;

/// A feature as errors name it: its index, with its `name` property, or else its `id`
/// (the Feature's own or an `id` property), when it has one.
fn label(index: usize, f: &geojson::Feature) -> String {
    let prop = |key: &str| f.properties.as_ref().and_then(|p| p.get(key));
    let text = |v: &geojson::JsonValue| match v {
        geojson::JsonValue::String(s) => Some(s.clone()),
        geojson::JsonValue::Number(n) => Some(n.to_string()),
        _ => None,
    };
    if let Some(name) = prop("name").and_then(|v| v.as_str()) {
        return format!("{index} ({name})");
    }
    let id = match &f.id {
        Some(geojson::feature::Id::String(s)) => Some(s.clone()),
        Some(geojson::feature::Id::Number(n)) => Some(n.to_string()),
        None => prop("id").and_then(text),
    };
    match id {
        Some(id) => format!("{index} (id {id})"),
        None => index.to_string(),
    }
}

/// Collects the polygons of `g` into `out` (tagged with `feature`), counting others.
fn collect(
    g: &Geometry,
    feature: &str,
    out: &mut Vec<(String, LatLonPolygon)>,
    skipped: &mut usize,
) -> Result<(), ImportError> {
    let ring = |k: usize, r: &Vec<geojson::Position>| -> Result<Vec<(f64, f64)>, ImportError> {
        let points = r
            .iter()
            .map(|p| {
                let s = p.as_slice();
                let ok = s.len() >= 2
                    && s[0].is_finite()
                    && s[1].is_finite()
                    && s[0].abs() <= 180.0
                    && s[1].abs() <= 90.0;
                if ok {
                    Ok((s[1], s[0]))
                } else {
                    Err(ImportError::BadPosition {
                        feature: feature.to_string(),
                        position: s.to_vec(),
                    })
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        if let (Some(first), Some(last)) = (r.first(), r.last()) {
            if first != last {
                return Err(ImportError::OpenRing {
                    feature: feature.to_string(),
                    ring: if k == 0 {
                        "ring 0 (outer)".into()
                    } else {
                        format!("ring {k} (hole {})", k - 1)
                    },
                    first: first.as_slice().to_vec(),
                    last: last.as_slice().to_vec(),
                });
            }
        }
        Ok(points)
    };
    let polygon = |rings: &Vec<Vec<geojson::Position>>| -> Result<LatLonPolygon, ImportError> {
        rings.iter().enumerate().map(|(k, r)| ring(k, r)).collect()
    };
    match &g.value {
        GeometryValue::Polygon { coordinates } => {
            if !coordinates.is_empty() {
                out.push((feature.to_string(), polygon(coordinates)?));
            }
        }
        GeometryValue::MultiPolygon { coordinates } => {
            for (k, p) in coordinates.iter().enumerate() {
                if !p.is_empty() {
                    out.push((format!("{feature} part {k}"), polygon(p)?));
                }
            }
        }
        GeometryValue::GeometryCollection { geometries } => {
            for (k, g) in geometries.iter().enumerate() {
                collect(g, &format!("{feature} geometry {k}"), out, skipped)?;
            }
        }
        _ => *skipped += 1,
    }
    Ok(())
}

/// Imports the footprints of a GeoJSON text (a FeatureCollection, a Feature or a bare
/// Geometry) as a checked scene; see the crate docs.
pub fn import_geojson(text: &str, opts: &ImportOptions) -> Result<Imported, ImportError> {
    let gj: GeoJson = text
        .parse()
        .map_err(|e: geojson::Error| ImportError::Parse(e.to_string()))?;
    let mut polys = Vec::new();
    let mut skipped = 0;
    match &gj {
        GeoJson::FeatureCollection(fc) => {
            for (i, f) in fc.features.iter().enumerate() {
                match &f.geometry {
                    Some(g) => collect(g, &label(i, f), &mut polys, &mut skipped)?,
                    None => skipped += 1,
                }
            }
        }
        GeoJson::Feature(f) => match &f.geometry {
            Some(g) => collect(g, &label(0, f), &mut polys, &mut skipped)?,
            None => skipped += 1,
        },
        GeoJson::Geometry(g) => collect(g, "0", &mut polys, &mut skipped)?,
    }
    if polys.is_empty() {
        return Err(ImportError::NoPolygons { skipped });
    }
    let origin = match opts.origin {
        Some((lat, lon)) => {
            if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
                return Err(ImportError::BadOrigin(lat, lon));
            }
            (lat, lon)
        }
        None => {
            let all = || polys.iter().flat_map(|(_, p)| p.iter().flatten());
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            for &(lat, _) in all() {
                (lo, hi) = (lo.min(lat), hi.max(lat));
            }
            // -180 and 180 are one meridian: count it once, as 180.
            let lons = all().map(|&(_, lon)| wrap_degrees(lon)).collect();
            (0.5 * (lo + hi), central_longitude(lons))
        }
    };
    let proj = LocalProjection::new(origin.0, origin.1);
    let round = |v: f64| {
        if opts.round_to > 0.0 {
            (v / opts.round_to).round() * opts.round_to
        } else {
            v
        }
    };
    let (mut max_err, mut extent, mut holes) = (0.0f64, 0.0f64, 0usize);
    let (mut half_x, mut half_y) = (0.0f64, 0.0f64);
    let mut obstacles = Vec::with_capacity(polys.len());
    for (feature, rings) in &polys {
        let mut local: Vec<Vec<[f32; 2]>> = Vec::with_capacity(rings.len());
        for ring in rings {
            let mut pts = Vec::with_capacity(ring.len());
            for &(lat, lon) in ring {
                let (x, y) = proj.project(lat, lon);
                let (gx, gy) = proj.geodesic(lat, lon);
                max_err = max_err.max((x - gx).hypot(y - gy));
                extent = extent.max(x.hypot(y));
                half_x = half_x.max(x.abs());
                half_y = half_y.max(y.abs());
                pts.push([round(x) as f32, round(y) as f32]);
            }
            local.push(pts);
        }
        let mut rings = local.into_iter();
        let points = rings.next().unwrap_or_default();
        let inner: Vec<_> = rings.collect();
        holes += inner.len();
        let o = Obstacle::Polygon {
            points,
            holes: inner,
        };
        // Each footprint's rings on their own first, so an error names its feature.
        if let Obstacle::Polygon { points, holes } = &o {
            let named = |error| ImportError::Scene {
                feature: feature.clone(),
                error,
            };
            reppo_sim::scene::check_polygon("obstacle.points", points).map_err(named)?;
            for (k, h) in holes.iter().enumerate() {
                reppo_sim::scene::check_polygon(&format!("obstacle.holes[{k}]"), h)
                    .map_err(named)?;
            }
        }
        obstacles.push(o);
    }
    let m = opts.arena_margin.max(0.0);
    let size = |h: f64| (round(2.0 * (h + m)).max(5.0)) as f32;
    let scene = Scene {
        name: opts.name.clone(),
        arena: SceneArena {
            size: Some([size(half_x), size(half_y)]),
            polygon: None,
        },
        obstacles,
        ..Scene::default()
    };
    scene.check().map_err(|error| {
        // `scene.obstacles[i]...` is the i-th footprint.
        let index = error
            .field
            .strip_prefix("scene.obstacles[")
            .and_then(|r| r.split(']').next())
            .and_then(|i| i.parse::<usize>().ok());
        ImportError::Scene {
            feature: index
                .and_then(|i| polys.get(i))
                .map_or_else(|| "(the whole scene)".into(), |(f, _)| f.clone()),
            error,
        }
    })?;
    Ok(Imported {
        polygons: polys.len(),
        holes,
        skipped,
        origin,
        max_projection_error: max_err,
        extent,
        scene,
    })
}
