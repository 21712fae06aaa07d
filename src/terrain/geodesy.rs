//! Geodesy on the WGS 84 ellipsoid: its constants and Vincenty distances. The
//! lowest floor of the terrain's place on Earth: the CRS frames and the
//! georeference stand on it.

/// WGS 84 semi-major axis, metres.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS 84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS 84 semi-minor axis, metres.
pub const WGS84_B: f64 = WGS84_A * (1.0 - WGS84_F);
/// Mean Earth radius (IUGG), metres; used only as a fallback.
const MEAN_RADIUS_M: f64 = 6_371_008.8;

/// The geodesic distance between two positions on the WGS 84 ellipsoid (Vincenty's
/// inverse formula).
///
/// # Arguments
/// * `lat1`, `lon1`, `lat2`, `lon2` - the two positions, degrees.
///
/// # Returns
/// The distance, metres. Accuracy: better than 1 mm wherever the iteration converges
/// (all pairs that are not nearly antipodal). For nearly antipodal pairs (within about
/// half a degree of the antipode), where Vincenty's iteration may not converge, the
/// spherical great-circle distance on the mean radius is returned instead (error up to
/// about 0.5 %). `NaN` if an input is not finite.
pub fn vincenty_distance_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    if !(lat1.is_finite() && lon1.is_finite() && lat2.is_finite() && lon2.is_finite()) {
        return f64::NAN;
    }
    let (a, b, f) = (WGS84_A, WGS84_B, WGS84_F);
    let l = (lon2 - lon1).to_radians();
    let u1 = ((1.0 - f) * lat1.to_radians().tan()).atan();
    let u2 = ((1.0 - f) * lat2.to_radians().tan()).atan();
    let (sin_u1, cos_u1) = u1.sin_cos();
    let (sin_u2, cos_u2) = u2.sin_cos();
    let mut lambda = l;
    for _ in 0..200 {
        let (sin_l, cos_l) = lambda.sin_cos();
        let sin_sigma = ((cos_u2 * sin_l).powi(2) + (cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_l).powi(2)).sqrt();
        if sin_sigma == 0.0 {
            return 0.0; // coincident points
        }
        let cos_sigma = sin_u1 * sin_u2 + cos_u1 * cos_u2 * cos_l;
        let sigma = sin_sigma.atan2(cos_sigma);
        let sin_alpha = cos_u1 * cos_u2 * sin_l / sin_sigma;
        let cos2_alpha = 1.0 - sin_alpha * sin_alpha;
        let cos_2sm = if cos2_alpha != 0.0 { cos_sigma - 2.0 * sin_u1 * sin_u2 / cos2_alpha } else { 0.0 };
        let c = f / 16.0 * cos2_alpha * (4.0 + f * (4.0 - 3.0 * cos2_alpha));
        let prev = lambda;
        lambda = l
            + (1.0 - c)
                * f
                * sin_alpha
                * (sigma + c * sin_sigma * (cos_2sm + c * cos_sigma * (-1.0 + 2.0 * cos_2sm * cos_2sm)));
        if (lambda - prev).abs() < 1e-12 {
            let u_sq = cos2_alpha * (a * a - b * b) / (b * b);
            let ca = 1.0 + u_sq / 16384.0 * (4096.0 + u_sq * (-768.0 + u_sq * (320.0 - 175.0 * u_sq)));
            let cb = u_sq / 1024.0 * (256.0 + u_sq * (-128.0 + u_sq * (74.0 - 47.0 * u_sq)));
            let delta_sigma = cb
                * sin_sigma
                * (cos_2sm
                    + cb / 4.0
                        * (cos_sigma * (-1.0 + 2.0 * cos_2sm * cos_2sm)
                            - cb / 6.0
                                * cos_2sm
                                * (-3.0 + 4.0 * sin_sigma * sin_sigma)
                                * (-3.0 + 4.0 * cos_2sm * cos_2sm)));
            return b * ca * (sigma - delta_sigma);
        }
    }
    haversine_m(lat1, lon1, lat2, lon2)
}

/// Great-circle distance on a sphere of the mean Earth radius (fallback).
fn haversine_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let (p1, p2) = (lat1.to_radians(), lat2.to_radians());
    let dp = p2 - p1;
    let dl = (lon2 - lon1).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * MEAN_RADIUS_M * h.sqrt().min(1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_degree_on_the_meridian_at_45_and_on_the_equator() {
        // 111132.92 - 559.82 cos 2φ + 1.175 cos 4φ at 45 degrees
        let d = vincenty_distance_m(44.5, 0.0, 45.5, 0.0);
        assert!((d - 111_131.75).abs() < 0.05, "{d}");
        // one degree of longitude on the equator: a * pi / 180
        let e = vincenty_distance_m(0.0, 0.0, 0.0, 1.0);
        assert!((e - 111_319.49).abs() < 0.01, "{e}");
    }

    #[test]
    fn vincenty_matches_a_known_geodesic() {
        // Flinders Peak -> Buninyong (Vincenty 1975 / Geoscience Australia): 54972.271 m
        let d = vincenty_distance_m(
            -(37.0 + 57.0 / 60.0 + 3.72030 / 3600.0),
            144.0 + 25.0 / 60.0 + 29.52440 / 3600.0,
            -(37.0 + 39.0 / 60.0 + 10.15610 / 3600.0),
            143.0 + 55.0 / 60.0 + 35.38390 / 3600.0,
        );
        assert!((d - 54_972.271).abs() < 0.01, "{d}");
        assert_eq!(vincenty_distance_m(10.0, 20.0, 10.0, 20.0), 0.0);
        // nearly antipodal: the fallback is still about half the circumference
        let anti = vincenty_distance_m(0.0, 0.0, 0.5, 179.7);
        assert!(anti > 19_900_000.0 && anti < 20_100_000.0, "{anti}");
        assert!(vincenty_distance_m(f64::NAN, 0.0, 0.0, 0.0).is_nan());
    }
}
