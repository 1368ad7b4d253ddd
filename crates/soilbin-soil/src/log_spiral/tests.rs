use super::*;

/// The rupture angle (rad, from the horizontal) of Coulomb's passive plane for a vertical face.
fn coulomb_rupture_angle(phi: f64, delta: f64) -> f64 {
    let k = |b: f64| plane_k_gamma(phi, delta, b);
    let (mut lo, mut hi) = (1e-4, std::f64::consts::FRAC_PI_2 - phi - delta - 1e-4);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if k(x1) < k(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    0.5 * (lo + hi)
}

/// The passive thrust of the plane at β (rad from the horizontal) behind a vertical face, per
/// γd²/2: the wedge's weight cot β carried up the plane, K(β) = cot β sin(β + φ) / cos(β + φ + δ).
fn plane_k_gamma(phi: f64, delta: f64, beta: f64) -> f64 {
    (beta + phi).sin() / (beta.tan() * (beta + phi + delta).cos())
}

/// A cohesionless soil of friction φ against a face of friction δ (deg).
fn sand(phi: f64, delta: f64, rho: f64) -> Soil {
    Soil {
        cohesion_pa: 0.0,
        friction_angle_deg: phi,
        interface_angle_deg: delta,
        adhesion_pa: 0.0,
        bulk_density_kg_m3: rho,
    }
}

/// A vertical face `w` wide, `d` deep (m).
fn face(w: f64, d: f64) -> Tine {
    Tine {
        width_m: w,
        depth_m: d,
        rake_deg: 90.0,
    }
}

fn rankine(phi_deg: f64) -> f64 {
    (45.0 + phi_deg / 2.0).to_radians().tan().powi(2)
}

/// Coulomb's closed form is the least of the plane's thrust over β (two routes to one number).
#[test]
fn coulomb_is_the_least_plane() {
    for (phi, delta) in [(30.0, 0.0), (30.0, 20.0), (35.0, 20.0), (45.4, 26.6)] {
        let (p, dl) = (f64::to_radians(phi), f64::to_radians(delta));
        let beta = coulomb_rupture_angle(p, dl);
        let scan = (1..9000)
            .map(|k| plane_k_gamma(p, dl, (k as f64 * 0.01).to_radians()))
            .filter(|k| *k > 0.0)
            .fold(f64::INFINITY, f64::min);
        let closed = coulomb_k_gamma(phi, delta);
        assert!(
            (scan / closed - 1.0).abs() < 1e-6,
            "{phi} {delta}: {scan} {closed}"
        );
        assert!((plane_k_gamma(p, dl, beta) / closed - 1.0).abs() < 1e-9);
    }
}

const WEIGHT: [f64; 3] = [1.0, 0.0, 0.0];

/// A smooth face: Rankine's state is exact, and no rotation beats it (an upper bound cannot fall
/// below the exact answer, so a lower K here would be an error in the balance); the rotations
/// approach it as the pole recedes, and the model returns it with its plane's rupture distance.
#[test]
fn a_smooth_face_is_rankine() -> Result<(), TineError> {
    for phi in [20.0, 30.0, 40.0] {
        let kp = rankine(phi);
        let (k, _) = least(f64::to_radians(phi), 0.0, WEIGHT);
        assert!(
            k[0] > kp * (1.0 - 1e-9) && k[0] < kp * 1.01,
            "{phi}: {k:?} vs {kp}"
        );
        // cohesion: 2 √K_p in the limit of a distant pole, approached from above
        let nc = 2.0 * kp.sqrt();
        let (k, _) = least(f64::to_radians(phi), 0.0, [0.0, 1.0, 0.0]);
        assert!(
            k[1] > nc * (1.0 - 1e-9) && k[1] < nc * 1.02,
            "{phi}: {k:?} vs {nc}"
        );
        let soil = sand(phi, 0.0, 1500.0);
        let t = face(1.0, 0.1);
        let f = passive_2d(&t, &soil, 9.81)?;
        assert!(
            (f.factors.n_gamma / (kp / 2.0) - 1.0).abs() < 1e-9,
            "{phi}: {f:?}"
        );
        // the rupture distance of Rankine's plane, d cot(45° − φ/2)
        let r = 0.1 / (45.0 - phi / 2.0).to_radians().tan();
        assert!(
            (f.rupture_distance_m / r - 1.0).abs() < 1e-4,
            "{phi}: {f:?}"
        );
    }
    Ok(())
}

/// A rough face: the curve carries less than the plane, more than Rankine, more with more δ; the
/// plane's excess grows with δ (Terzaghi's reason for the curve beyond δ ≈ φ/3).
#[test]
fn a_rough_face_is_below_the_plane() {
    for phi in [30.0, 40.0] {
        let mut last = rankine(phi);
        let mut excess = 1.0;
        for frac in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
            let delta = phi * frac;
            let k_g = least(f64::to_radians(phi), f64::to_radians(delta), WEIGHT).0[0];
            let plane = coulomb_k_gamma(phi, delta);
            assert!(k_g > last, "{phi} {delta}: {k_g} after {last}");
            assert!(k_g < plane, "{phi} {delta}: {k_g} vs the plane's {plane}");
            assert!(plane / k_g > excess, "{phi} {delta}: {}", plane / k_g);
            last = k_g;
            excess = plane / k_g;
        }
        // at δ = φ the plane is well above the curve
        assert!(excess > 1.2, "{phi}: {excess}");
    }
}

/// The forces: draft P cos δ per width, the narrow tine wider by its crescents, a tilted face and a
/// bad input refused by name.
#[test]
fn forces_on_a_vertical_face() -> Result<(), TineError> {
    let soil = sand(30.0, 20.0, 1500.0);
    let t = face(0.06, 0.06);
    let f = passive_2d(&t, &soil, 9.81)?;
    let k_g = least(30f64.to_radians(), 20f64.to_radians(), WEIGHT).0[0];
    let p = 0.5 * k_g * 1500.0 * 9.81 * 0.06 * 0.06 * 0.06;
    assert!((f.draft_n / (p * 20f64.to_radians().cos()) - 1.0).abs() < 1e-12);
    assert!((f.lift_n / (p * 20f64.to_radians().sin()) - 1.0).abs() < 1e-12);
    let n = narrow_tine(&t, &soil, 9.81)?;
    let widen = 1.0 + 2.0 / 3.0 * f.rupture_distance_m / t.width_m;
    assert!((n.draft_n / (f.draft_n * widen) - 1.0).abs() < 1e-12);
    let tilted = Tine {
        rake_deg: 60.0,
        ..t
    };
    let e = passive_2d(&tilted, &soil, 9.81).unwrap_err();
    assert!(e.to_string().contains("rake_deg is 60"), "{e}");
    Ok(())
}

/// An earlier build's reduced blade case in docs/validation.md (φ 45.4°, δ 26.6°, c = c_a = 0,
/// ρ 1,172 kg/m³, a 60 mm blade 47.6 mm deep), printed for the page
/// (`cargo test -p soilbin-soil reduced -- --nocapture`) and ordered: the curve below the plane, the
/// narrow tine above its centre.
#[test]
fn the_reduced_blade_case() -> Result<(), TineError> {
    let soil = sand(45.4, 26.6, 1172.0);
    let t = face(0.06, 0.0476);
    let c = passive_2d(&t, &soil, 9.81)?;
    let n = narrow_tine(&t, &soil, 9.81)?;
    let plane = crate::tine::wedge_2d(&t, &soil, 0.0, 9.81)?;
    let ma = crate::tine::mckyes_ali(&t, &soil, 0.0, 9.81)?;
    println!(
        "log spiral: K_γ {:.3}, r {:.1} mm, centre {:.2} N, narrow {:.2} N (lift {:.2} N); \
         plane: K_γ {:.3}, r {:.1} mm, centre {:.2} N, McKyes–Ali {:.2} N (static)",
        2.0 * c.factors.n_gamma,
        1e3 * c.rupture_distance_m,
        c.draft_n,
        n.draft_n,
        n.lift_n,
        2.0 * plane.factors.n_gamma,
        1e3 * plane.rupture_distance_m,
        plane.static_draft_n,
        ma.static_draft_n
    );
    assert!(c.draft_n < plane.static_draft_n && n.draft_n < ma.static_draft_n);
    assert!(n.draft_n > c.draft_n);
    Ok(())
}

/// The block's area and centroid against a count of grid points inside it (the region as the set of
/// points below the surface, ahead of the face and nearer the pole than the spiral on their ray),
/// and the balance against the plane in the limit of a receding pole.
#[test]
fn the_block_is_the_region_it_bounds() {
    let (phi, d) = (30f64.to_radians(), 1.0);
    let (tb, rb) = (-40f64.to_radians(), 2.0);
    let b = block(d, phi.tan(), tb, rb).unwrap();
    let (ox, oy) = b.pole;
    assert!(ox < 0.0 && oy > 0.0, "{b:?}");
    let (n, x1, y0) = (1500, b.rupture_distance, -1.5 * d);
    let (mut count, mut sx) = (0usize, 0.0);
    for i in 0..n {
        for j in 0..n {
            let x = (i as f64 + 0.5) / n as f64 * x1;
            let y = y0 * (j as f64 + 0.5) / n as f64;
            let t = (y - oy).atan2(x - ox) - tb;
            let inside = t >= 0.0 && ((x - ox).hypot(y - oy) <= rb * (t * phi.tan()).exp());
            if inside {
                count += 1;
                sx += x;
            }
        }
    }
    let cell = x1 * 1.5 * d / (n * n) as f64;
    let area = count as f64 * cell;
    let xg = sx / count as f64;
    assert!((area / b.area - 1.0).abs() < 2e-3, "{area} vs {}", b.area);
    assert!(
        (xg / b.x_centroid - 1.0).abs() < 2e-3,
        "{xg} vs {}",
        b.x_centroid
    );
    // a pole 10⁵ depths away: the block is the plane through B along the spiral's tangent there,
    // at β = θ_B + 90° − φ from the horizontal, and its thrust the plane's
    for delta in [0.0, 15f64.to_radians()] {
        let beta = 40f64.to_radians();
        let tb = beta - std::f64::consts::FRAC_PI_2 + phi;
        let far = block(d, phi.tan(), tb, 1e5).unwrap();
        let k = coefficients(&far, d, delta).unwrap()[0];
        let plane = plane_k_gamma(phi, delta, beta);
        assert!((k / plane - 1.0).abs() < 1e-3, "{delta}: {k} vs {plane}");
    }
}
