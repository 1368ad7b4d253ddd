//! Soil loads on the arm as a function of the carrier angle, for the mechanism alone: none, a smooth
//! synthetic load of the reference paper's size, or a table (the CSV reader sits in the binary).

use crate::kinetostatics::SoilLoad;
use crate::train::cycle;
use std::f64::consts::PI;

/// Where the soil load comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SoilSource {
    /// No soil.
    None,
    /// A smooth synthetic load of the reference paper's size over 216–339°, given in the paper's axes
    /// (its carrier turns clockwise): Fx peak −16.69 N at 291°, Fy peak −12.56 N at 251° reversing sign
    /// near 310°, torque about the planet axis −2.774 N·m at 291° (its Fig. 9), zero at entry and exit.
    /// This model's carrier turns counter-clockwise, so the load is mirrored in x: (−Fx, Fy, −T).
    Synthetic,
    /// A table: columns carrier_angle_deg, fx_n, fy_n, torque_nm (about the planet axis), linear
    /// between rows, zero outside.
    Table(Vec<[f64; 4]>),
}

/// The soil load at carrier angle φ (deg in [0, 360)): (fx, fy, torque about the planet axis).
pub fn soil_at(src: &SoilSource, deg: f64) -> (f64, f64, f64) {
    match src {
        SoilSource::None => (0.0, 0.0, 0.0),
        SoilSource::Synthetic => {
            let (lo, hi) = cycle::SOIL_DEG;
            if !(lo..=hi).contains(&deg) {
                return (0.0, 0.0, 0.0);
            }
            let x = (deg - lo) / (hi - lo);
            // a sine bump sin(π x^p) peaks at x^p = 1/2: p puts the peak at the paper's angle
            let bump = |peak_deg: f64| {
                let xp = (peak_deg - lo) / (hi - lo);
                let p = 0.5f64.ln() / xp.ln();
                (PI * x.powf(p)).sin()
            };
            // Fy: peak at 251°, through zero at 310°, small and positive to the exit
            let (xp, x0) = ((251.0 - lo) / (hi - lo), (310.0 - lo) / (hi - lo));
            let q = 0.5f64.ln() / (xp / x0).ln();
            let fy = (PI * (x / x0).powf(q)).sin() * (PI * x).sin();
            let (fx_paper, fy_paper, t_paper) =
                (-16.69 * bump(291.0), -12.56 * fy, -2.774 * bump(291.0));
            // mirror x: the paper's clockwise carrier into this model's counter-clockwise one
            (-fx_paper, fy_paper, -t_paper)
        }
        SoilSource::Table(rows) => {
            if deg < rows[0][0] || deg > rows[rows.len() - 1][0] {
                return (0.0, 0.0, 0.0);
            }
            let k = rows
                .partition_point(|r| r[0] <= deg)
                .clamp(1, rows.len() - 1);
            let (a, b) = (rows[k - 1], rows[k]);
            let s = (deg - a[0]) / (b[0] - a[0]);
            (
                a[1] + s * (b[1] - a[1]),
                a[2] + s * (b[2] - a[2]),
                a[3] + s * (b[3] - a[3]),
            )
        }
    }
}

impl SoilSource {
    /// The load at carrier angle φ (rad, any turn) as the kineto-static solver takes it.
    pub fn load(&self, phi: f64) -> SoilLoad {
        let (fx, fy, t) = soil_at(self, phi.to_degrees().rem_euclid(360.0));
        SoilLoad {
            force: [fx, fy],
            torque_about_b: t,
        }
    }
}
