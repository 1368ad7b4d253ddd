//! Statistics of a radius distribution as a campaign gives it: the funnel is sized and the outlet
//! checked with them.

use soilbin_scene::schema::RadiusDef;

/// The mean radius of a distribution (m), by count for the parametric ones, by mass fraction for a
/// table.
pub fn mean_radius(r: &RadiusDef) -> f64 {
    match r {
        RadiusDef::Fixed(x) => *x,
        RadiusDef::Uniform { min, max } => 0.5 * (min + max),
        RadiusDef::Normal { mean, .. } => *mean,
        RadiusDef::Table(t) => {
            let w: f64 = t.iter().map(|c| c.1).sum();
            t.iter().map(|c| c.0 * c.1).sum::<f64>() / w.max(1e-300)
        }
    }
}

/// The largest radius of a distribution (m).
pub fn max_radius(r: &RadiusDef) -> f64 {
    match r {
        RadiusDef::Fixed(x) => *x,
        RadiusDef::Uniform { max, .. } | RadiusDef::Normal { max, .. } => *max,
        RadiusDef::Table(t) => t.iter().map(|c| c.0).fold(0.0, f64::max),
    }
}

/// The mean of r³ of a distribution (m³).
pub fn mean_cube(r: &RadiusDef) -> f64 {
    match r {
        RadiusDef::Fixed(x) => x.powi(3),
        RadiusDef::Uniform { min, max } if max > min => {
            (max.powi(4) - min.powi(4)) / (4.0 * (max - min))
        }
        RadiusDef::Uniform { min, .. } => min.powi(3),
        RadiusDef::Normal { mean, std, .. } => mean.powi(3) + 3.0 * mean * std * std,
        RadiusDef::Table(t) => {
            // mass fractions: the number of each class ∝ fraction / r³
            let n: f64 = t.iter().map(|c| c.1 / c.0.powi(3)).sum();
            t.iter().map(|c| c.1).sum::<f64>() / n.max(1e-300)
        }
    }
}

/// The heap `count` spheres of `r` make on a plate as a cone of angle `angle_deg` at a solid
/// fraction `solid`: (height, base radius) in m. V = π h³ / (3 tan² θ) for the bulk volume V.
pub fn heap_size(count: u64, r: &RadiusDef, angle_deg: f64, solid: f64) -> (f64, f64) {
    let v = count as f64 * 4.0 / 3.0 * std::f64::consts::PI * mean_cube(r) / solid;
    let tan = angle_deg.to_radians().tan();
    let h = (3.0 * v * tan * tan / std::f64::consts::PI).cbrt();
    (h, h / tan)
}
