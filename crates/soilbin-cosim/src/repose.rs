//! Angle of repose measured from particle positions (spec `soil-and-repose.md` §2, "Measurement").
//!
//! 1. Heap particles: above the plate, slow, inside the plate radius, touching something (another
//!    sphere or the plate).
//! 2. Axis: through the xy of the highest particles (the top 1 %, at least 3) — not assumed.
//! 3. Profiles: the four views +x, −x (xz projection), +y, −y (yz projection), and N azimuthal sectors.
//! 4. Bins of radial distance 1.5 mean diameters; per bin the surface height is the top of the highest
//!    sphere z + R, at that sphere's own radial position; bins with fewer than 3 particles are dropped.
//! 5. Fit h = a − b r over the bins with 0.2 H ≤ h ≤ 0.8 H (H the heap height); angle = atan b. A profile
//!    with fewer than 5 bins or R² < 0.95 is rejected, with the reason.
//! 6. Angle per view and per sector, mean ± SD of the views, left/right spread.

use glam::DVec3;
use std::collections::BTreeMap;
use std::f64::consts::TAU;

/// One particle of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre (m).
    pub position: DVec3,
    /// Radius (m).
    pub radius: f64,
    /// Speed (m/s).
    pub speed: f64,
}

/// Measurement settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReposeOptions {
    /// Plate height (m); `None` = the lowest sphere bottom.
    pub plate_z: Option<f64>,
    /// Plate centre xy and radius (m); `None` = unbounded.
    pub plate: Option<(f64, f64, f64)>,
    /// Heap particles are slower than this (m/s).
    pub slow_speed: f64,
    /// Azimuthal sectors.
    pub sectors: usize,
    /// Radial bin width in mean diameters.
    pub bin_diameters: f64,
    /// Fit band as fractions of the heap height.
    pub band: (f64, f64),
    /// Fewest bins a profile may have.
    pub min_bins: usize,
    /// Smallest R² a profile may have.
    pub min_r2: f64,
}

impl Default for ReposeOptions {
    fn default() -> Self {
        ReposeOptions {
            plate_z: None,
            plate: None,
            slow_speed: 1e-3,
            sectors: 24,
            bin_diameters: 1.5,
            band: (0.2, 0.8),
            min_bins: 5,
            min_r2: 0.95,
        }
    }
}

/// One profile's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// `+x`, `-x`, `+y`, `-y`, or `sector k`.
    pub name: String,
    /// Angle (deg), when accepted.
    pub angle_deg: Option<f64>,
    /// Bins used in the fit.
    pub bins: usize,
    /// Coefficient of determination of the fit.
    pub r2: f64,
    /// Why it was rejected.
    pub rejected: Option<String>,
}

/// The measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Repose {
    /// Heap axis xy (m).
    pub axis: (f64, f64),
    /// Heap height H above the plate (m).
    pub height: f64,
    /// Heap particles counted.
    pub particles: usize,
    /// The four views.
    pub views: Vec<Profile>,
    /// The azimuthal sectors.
    pub sectors: Vec<Profile>,
    /// Mean of the accepted views (deg).
    pub mean_deg: f64,
    /// Standard deviation of the accepted views (deg).
    pub sd_deg: f64,
    /// |(+x) − (−x)| and |(+y) − (−y)| (deg), where both are accepted.
    pub spread_deg: (Option<f64>, Option<f64>),
}

/// Why a heap cannot be measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReposeError {
    /// The frame is empty.
    #[error("no particles to measure")]
    NoParticles,
    /// Too few particles form the heap.
    #[error("only {0} heap particles (slow, on the plate, touching): nothing to measure")]
    TooFewHeapParticles(usize),
    /// No view gave a line; each view's reason.
    #[error("every view was rejected ({0})")]
    EveryViewRejected(String),
}

/// Measures the heap.
pub fn measure(spheres: &[Sphere], o: &ReposeOptions) -> Result<Repose, ReposeError> {
    if spheres.is_empty() {
        return Err(ReposeError::NoParticles);
    }
    let (heap, plate_z, r_mean) = heap_particles(spheres, o)?;
    // 2. axis through the highest particles
    let mut tops: Vec<&Sphere> = heap.clone();
    tops.sort_by(|a, b| (b.position.z + b.radius).total_cmp(&(a.position.z + a.radius)));
    let n_top = (heap.len() / 100).max(3);
    let ax = tops[..n_top].iter().map(|s| s.position.x).sum::<f64>() / n_top as f64;
    let ay = tops[..n_top].iter().map(|s| s.position.y).sum::<f64>() / n_top as f64;
    let height = tops[0].position.z + tops[0].radius - plate_z;
    let bin = o.bin_diameters * 2.0 * r_mean;
    let fit = |name: String, pts: &mut dyn Iterator<Item = (f64, f64)>| {
        fit_profile(name, pts, bin, height, o)
    };
    let top_h = |s: &Sphere| s.position.z + s.radius - plate_z;
    let views = vec![
        fit(
            "+x".into(),
            &mut heap.iter().map(|s| (s.position.x - ax, top_h(s))),
        ),
        fit(
            "-x".into(),
            &mut heap.iter().map(|s| (ax - s.position.x, top_h(s))),
        ),
        fit(
            "+y".into(),
            &mut heap.iter().map(|s| (s.position.y - ay, top_h(s))),
        ),
        fit(
            "-y".into(),
            &mut heap.iter().map(|s| (ay - s.position.y, top_h(s))),
        ),
    ];
    let ns = o.sectors.max(1);
    let sectors = (0..ns)
        .map(|k| {
            let (a0, a1) = (TAU * k as f64 / ns as f64, TAU * (k + 1) as f64 / ns as f64);
            fit(
                format!("sector {k}"),
                &mut heap.iter().filter_map(|s| {
                    let (dx, dy) = (s.position.x - ax, s.position.y - ay);
                    let a = dy.atan2(dx).rem_euclid(TAU);
                    (a >= a0 && a < a1).then(|| (dx.hypot(dy), top_h(s)))
                }),
            )
        })
        .collect();
    let ok: Vec<f64> = views.iter().filter_map(|v| v.angle_deg).collect();
    if ok.is_empty() {
        let why: Vec<String> = views
            .iter()
            .map(|v| format!("{}: {}", v.name, v.rejected.clone().unwrap_or_default()))
            .collect();
        return Err(ReposeError::EveryViewRejected(why.join("; ")));
    }
    let mean = ok.iter().sum::<f64>() / ok.len() as f64;
    let sd = if ok.len() > 1 {
        (ok.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (ok.len() - 1) as f64).sqrt()
    } else {
        0.0
    };
    let pair = |a: &Profile, b: &Profile| Some((a.angle_deg? - b.angle_deg?).abs());
    Ok(Repose {
        axis: (ax, ay),
        height,
        particles: heap.len(),
        spread_deg: (pair(&views[0], &views[1]), pair(&views[2], &views[3])),
        views,
        sectors,
        mean_deg: mean,
        sd_deg: sd,
    })
}

/// The heap's particles (slow, on the plate, inside its radius, touching something), the plate
/// height and the mean radius of every sphere.
fn heap_particles<'a>(
    spheres: &'a [Sphere],
    o: &ReposeOptions,
) -> Result<(Vec<&'a Sphere>, f64, f64), ReposeError> {
    let plate_z = o.plate_z.unwrap_or_else(|| {
        spheres
            .iter()
            .map(|s| s.position.z - s.radius)
            .fold(f64::INFINITY, f64::min)
    });
    let r_mean = spheres.iter().map(|s| s.radius).sum::<f64>() / spheres.len() as f64;
    // 1. heap particles
    let candidates: Vec<&Sphere> = spheres
        .iter()
        // a frame read from a damaged log may hold any number: only finite spheres are placed
        .filter(|s| s.position.is_finite() && s.radius.is_finite() && s.radius > 0.0)
        .filter(|s| s.speed < o.slow_speed && s.position.z - s.radius >= plate_z - 0.5 * s.radius)
        .filter(|s| match o.plate {
            Some((cx, cy, rad)) => (s.position.x - cx).hypot(s.position.y - cy) <= rad,
            None => true,
        })
        .collect();
    let h = 4.0 * r_mean.max(1e-12);
    let key = |p: DVec3| {
        let c = (p / h).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    let mut grid: BTreeMap<(i64, i64, i64), Vec<usize>> = BTreeMap::new();
    for (i, s) in candidates.iter().enumerate() {
        grid.entry(key(s.position)).or_default().push(i);
    }
    let touching = |i: usize| {
        let s = candidates[i];
        if s.position.z - s.radius <= plate_z + 1e-3 * s.radius {
            return true;
        }
        let (x, y, z) = key(s.position);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let cell = (
                        x.saturating_add(dx),
                        y.saturating_add(dy),
                        z.saturating_add(dz),
                    );
                    if let Some(v) = grid.get(&cell) {
                        for &j in v {
                            if j != i {
                                let t = candidates[j];
                                let d = (t.position - s.position).length();
                                if d <= (s.radius + t.radius) * (1.0 + 1e-3) {
                                    return true;
                                }
                            }
                        }
                    }
                }
            }
        }
        false
    };
    let heap: Vec<&Sphere> = (0..candidates.len())
        .filter(|&i| touching(i))
        .map(|i| candidates[i])
        .collect();
    if heap.len() < 10 {
        return Err(ReposeError::TooFewHeapParticles(heap.len()));
    }
    Ok((heap, plate_z, r_mean))
}

/// Fits one profile: (radial position, top height) per particle, binned by `bin` (m), the line
/// through the bins in the height band of `height`.
fn fit_profile(
    name: String,
    pts: &mut dyn Iterator<Item = (f64, f64)>,
    bin: f64,
    height: f64,
    o: &ReposeOptions,
) -> Profile {
    // (radial position, top height) per particle
    // ordered: the fit sums in the same order every time (bit-reproducible angles)
    let mut bins: BTreeMap<i64, (usize, f64, f64)> = BTreeMap::new();
    for (r, top) in pts {
        if r < 0.0 {
            continue;
        }
        let e = bins
            .entry((r / bin).floor() as i64)
            .or_insert((0, f64::NEG_INFINITY, 0.0));
        e.0 += 1;
        if top > e.1 {
            e.1 = top;
            e.2 = r;
        }
    }
    let (lo, hi) = (o.band.0 * height, o.band.1 * height);
    let used: Vec<(f64, f64)> = bins
        .values()
        .filter(|b| b.0 >= 3 && b.1 >= lo && b.1 <= hi)
        .map(|b| (b.2, b.1))
        .collect();
    let n = used.len();
    if n < o.min_bins {
        return Profile {
            name,
            angle_deg: None,
            bins: n,
            r2: 0.0,
            rejected: Some(format!(
                "{n} bins in the 20–80 % height band, fewer than {}",
                o.min_bins
            )),
        };
    }
    let nf = n as f64;
    let (mx, my) = (
        used.iter().map(|p| p.0).sum::<f64>() / nf,
        used.iter().map(|p| p.1).sum::<f64>() / nf,
    );
    let sxy: f64 = used.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = used.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = used.iter().map(|p| (p.1 - my).powi(2)).sum();
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        0.0
    };
    let angle = (-slope).atan().to_degrees();
    let rejected = if r2 < o.min_r2 {
        Some(format!("R² = {r2:.3} below {}", o.min_r2))
    } else if slope >= 0.0 {
        Some("the surface does not fall away from the axis".into())
    } else {
        None
    };
    Profile {
        name,
        angle_deg: rejected.is_none().then_some(angle),
        bins: n,
        r2,
        rejected,
    }
}

/// A synthetic heap for tests: a cone of slope `angle_deg` and base radius `base` on the plane z = 0,
/// apex over `(cx, cy)`, packed with spheres of radius `r` — a staggered lattice inside (tops under the
/// cone surface) and a surface layer of spheres at random positions, each tangent to the cone from
/// inside (so the tops lie a constant r(1/cos θ − 1) below it).
pub fn synthetic_heap(
    angle_deg: f64,
    base: f64,
    r: f64,
    cx: f64,
    cy: f64,
    seed: u64,
) -> Vec<Sphere> {
    let tan = angle_deg.to_radians().tan();
    let d = 2.0 * r;
    let n = (base / d).ceil() as i64 + 1;
    let nz = (base * tan / d).ceil() as i64 + 1;
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut out = Vec::new();
    for k in 0..nz {
        for i in -n..=n {
            for j in -n..=n {
                // layers offset by half a spacing every other level (a denser, rougher stack)
                let off = if k % 2 == 1 { 0.5 * d } else { 0.0 };
                let x = cx + i as f64 * d + off + 0.02 * d * rnd();
                let y = cy + j as f64 * d + off + 0.02 * d * rnd();
                let z = r + k as f64 * d * 0.75;
                let rho = (x - cx).hypot(y - cy);
                if z + r <= (base - rho) * tan {
                    out.push(Sphere {
                        position: DVec3::new(x, y, z),
                        radius: r,
                        speed: 0.0,
                    });
                }
            }
        }
    }
    // surface layer: random points on the cone, uniform in area, about half a monolayer
    let cos = angle_deg.to_radians().cos();
    let shell = (0.5 * base * base / (cos * r * r)) as usize;
    for _ in 0..shell {
        let rho = base * (rnd() + 0.5).sqrt();
        let phi = TAU * (rnd() + 0.5);
        let z = (base - rho) * tan - r / cos;
        if z < r {
            continue;
        }
        out.push(Sphere {
            position: DVec3::new(cx + rho * phi.cos(), cy + rho * phi.sin(), z),
            radius: r,
            speed: 0.0,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_heaps_of_known_angle() {
        for angle in [30.0, 35.0, 40.0, 45.0] {
            let heap = synthetic_heap(angle, 0.08, 1.25e-3, 0.0, 0.0, 7);
            let o = ReposeOptions {
                plate_z: Some(0.0),
                ..Default::default()
            };
            let m = measure(&heap, &o).unwrap();
            assert!(
                (m.mean_deg - angle).abs() < 0.5,
                "{angle}°: measured {} ({:?})",
                m.mean_deg,
                m.views
            );
            for v in &m.views {
                let a = v
                    .angle_deg
                    .unwrap_or_else(|| panic!("{} rejected: {:?}", v.name, v.rejected));
                assert!((a - angle).abs() < 0.5, "{angle}° view {}: {a}", v.name);
            }
        }
    }

    #[test]
    fn off_centre_apex_is_found() {
        let heap = synthetic_heap(38.0, 0.07, 1.25e-3, 0.013, -0.007, 3);
        let o = ReposeOptions {
            plate_z: Some(0.0),
            ..Default::default()
        };
        let m = measure(&heap, &o).unwrap();
        assert!(
            (m.axis.0 - 0.013).abs() < 2.5e-3 && (m.axis.1 + 0.007).abs() < 2.5e-3,
            "{:?}",
            m.axis
        );
        assert!((m.mean_deg - 38.0).abs() < 0.5, "{}", m.mean_deg);
        let accepted = m.sectors.iter().filter(|s| s.angle_deg.is_some()).count();
        assert!(accepted >= 18, "{accepted} of 24 sectors accepted");
    }

    /// The same particles in the same order give the same bits, call after call (the campaign's
    /// inversion depends on it: an angle one ulp off moves the calibrated γ, and a chaotic trial then
    /// diverges). Ties (equal heights) are resolved by the input order, which the engine keeps
    /// deterministic.
    #[test]
    fn measurement_is_bit_reproducible() {
        let heap = synthetic_heap(37.0, 0.07, 1.25e-3, 0.0, 0.0, 5);
        let o = ReposeOptions::default();
        let first = measure(&heap, &o).unwrap();
        for _ in 0..8 {
            let again = measure(&heap, &o).unwrap();
            assert_eq!(again.mean_deg.to_bits(), first.mean_deg.to_bits());
            assert_eq!(again.sd_deg.to_bits(), first.sd_deg.to_bits());
            for (a, b) in again.sectors.iter().zip(&first.sectors) {
                assert_eq!(a.angle_deg.map(f64::to_bits), b.angle_deg.map(f64::to_bits));
            }
        }
    }

    #[test]
    fn too_few_particles_is_an_error() {
        let heap = synthetic_heap(40.0, 0.006, 1.25e-3, 0.0, 0.0, 1);
        assert!(measure(&heap, &ReposeOptions::default()).is_err());
    }
}
