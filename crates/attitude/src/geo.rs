//! WGS-84 positions and a local east-north-up (ENU) frame around an origin, for GNSS positions.
//!
//! The conversion is the *flat-earth* (local tangent plane) approximation: north and east offsets
//! map to latitude and longitude through the ellipsoid's radii of curvature at the origin,
//!
//! ```text
//! M = a (1 − e²) / (1 − e² sin²φ₀)^{3/2}     (meridian radius)
//! N = a / (1 − e² sin²φ₀)^{1/2}              (prime-vertical radius)
//! φ = φ₀ + n / (M + h₀),   λ = λ₀ + e / ((N + h₀) cos φ₀),   h = h₀ + u
//! ```
//!
//! (the radii of curvature of the ellipsoid, e.g. Groves, *Principles of GNSS, Inertial, and
//! Multisensor Integrated Navigation Systems*, 2nd ed. 2013, ch. 2, frozen at the origin). It is
//! exact at the origin and its error grows with the distance `d` from it: the tangent plane falls
//! below the ellipsoid by `d²/(2R)` (0.08 m at 1 km, 2 m at 5 km), and the local vertical turns by
//! `d/R` (0.009° per km), so it is meant for km-scale trajectories such as the simulated vehicle
//! flights ([`crate::sim::flight`]), not for long-range navigation. [`Geodetic::to_enu_m`] is its
//! exact inverse (the pair round-trips to rounding).
//!
//! WGS-84 constants: NIMA TR8350.2, *Department of Defense World Geodetic System 1984*, 3rd ed.,
//! 2000, Table 3.1.

use crate::Vec3;
use nalgebra::ComplexField;

/// WGS-84 semi-major axis `a`, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening `f`.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS-84 first eccentricity squared `e² = f (2 − f)`.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// A WGS-84 position: geodetic latitude and longitude in degrees, height above the ellipsoid in
/// metres (the `lat_deg, lon_deg, alt_m` columns of the CSV format).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Geodetic {
    /// Geodetic latitude, degrees (north positive).
    pub lat_deg: f64,
    /// Longitude, degrees (east positive).
    pub lon_deg: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub alt_m: f64,
}

impl Geodetic {
    /// A position from latitude, longitude (degrees) and height above the ellipsoid (m).
    pub const fn new(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Self {
        Self {
            lat_deg,
            lon_deg,
            alt_m,
        }
    }

    /// `true` when every field is finite, `|lat| < 90°` (the flat-earth east scale `1/cos φ` is
    /// finite) and `|lon| ≤ 180°`.
    pub fn is_valid_origin(&self) -> bool {
        self.lat_deg.is_finite()
            && self.lon_deg.is_finite()
            && self.alt_m.is_finite()
            && self.lat_deg.abs() < 90.0
            && self.lon_deg.abs() <= 180.0
    }

    /// The meridian and prime-vertical radii of curvature `(M, N)` at this latitude, m.
    pub fn radii_of_curvature_m(&self) -> (f64, f64) {
        let s = ComplexField::sin(self.lat_deg.to_radians());
        let w2 = 1.0 - WGS84_E2 * s * s;
        let w = ComplexField::sqrt(w2);
        (WGS84_A_M * (1.0 - WGS84_E2) / (w2 * w), WGS84_A_M / w)
    }

    /// The position at the local ENU offset `enu_m` (east, north, up; m) from this origin, by
    /// the flat-earth approximation of the module documentation. The longitude is wrapped to
    /// `(−180°, 180°]`.
    pub fn from_enu_m(&self, enu_m: &Vec3<f64>) -> Geodetic {
        let (m, n) = self.radii_of_curvature_m();
        let cos_lat = ComplexField::cos(self.lat_deg.to_radians());
        let lat = self.lat_deg + (enu_m.y / (m + self.alt_m)).to_degrees();
        let mut lon = self.lon_deg + (enu_m.x / ((n + self.alt_m) * cos_lat)).to_degrees();
        if lon > 180.0 {
            lon -= 360.0;
        } else if lon <= -180.0 {
            lon += 360.0;
        }
        Geodetic::new(lat, lon, self.alt_m + enu_m.z)
    }

    /// The local ENU offset (m) of `p` from this origin: the inverse of [`Self::from_enu_m`]
    /// (the longitude difference is taken in `(−180°, 180°]`).
    pub fn to_enu_m(&self, p: &Geodetic) -> Vec3<f64> {
        let (m, n) = self.radii_of_curvature_m();
        let cos_lat = ComplexField::cos(self.lat_deg.to_radians());
        let mut dlon = p.lon_deg - self.lon_deg;
        if dlon > 180.0 {
            dlon -= 360.0;
        } else if dlon <= -180.0 {
            dlon += 360.0;
        }
        Vec3::new(
            dlon.to_radians() * (n + self.alt_m) * cos_lat,
            (p.lat_deg - self.lat_deg).to_radians() * (m + self.alt_m),
            p.alt_m - self.alt_m,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the equator `M = a(1 − e²)`, `N = a`; at the pole both are `a/√(1 − e²)`.
    #[test]
    fn radii_at_equator_and_pole() {
        let (m, n) = Geodetic::new(0.0, 0.0, 0.0).radii_of_curvature_m();
        assert!((m - WGS84_A_M * (1.0 - WGS84_E2)).abs() < 1e-6);
        assert!((n - WGS84_A_M).abs() < 1e-6);
        let (m, n) = Geodetic::new(90.0, 0.0, 0.0).radii_of_curvature_m();
        let polar = WGS84_A_M / (1.0 - WGS84_E2).sqrt();
        assert!((m - polar).abs() < 1e-6 && (n - polar).abs() < 1e-6);
    }

    /// One arc-second of latitude is about 30.9 m at 47° N; the offsets round-trip.
    #[test]
    fn round_trip_and_scale() {
        let o = Geodetic::new(47.397742, 8.545594, 488.0);
        let p = o.from_enu_m(&Vec3::new(0.0, 30.87, 0.0));
        assert!(((p.lat_deg - o.lat_deg) * 3600.0 - 1.0).abs() < 2e-3);
        for enu in [
            Vec3::new(1234.5, -987.25, 120.0),
            Vec3::new(-3000.0, 2500.0, -20.0),
        ] {
            let back = o.to_enu_m(&o.from_enu_m(&enu));
            assert!((back - enu).norm() < 1e-8, "{back} vs {enu}");
        }
        // Across the antimeridian.
        let o = Geodetic::new(-10.0, 179.99, 0.0);
        let p = o.from_enu_m(&Vec3::new(5000.0, 0.0, 0.0));
        assert!(p.lon_deg < -179.0);
        assert!((o.to_enu_m(&p) - Vec3::new(5000.0, 0.0, 0.0)).norm() < 1e-7);
        assert!(!Geodetic::new(90.0, 0.0, 0.0).is_valid_origin());
        assert!(!Geodetic::new(f64::NAN, 0.0, 0.0).is_valid_origin());
    }
}
