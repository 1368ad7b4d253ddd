//! The closed-form soil mechanics for Python: the forces on a flat tine or blade by the models the
//! DEM is validated against (docs/validation.md; `soilbin_campaign::validation::TineModel`), as a
//! dict.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use soilbin_campaign::validation::{Soil, Tine, TineModel};

/// The forces on a flat tine by `model`: `"wedge_2d"` (the plane-strain wedge), `"mckyes_ali"`
/// (the narrow tine with its crescents and the inertial term), `"log_spiral"` (a vertical face on a
/// rotational log-spiral failure, static), `"log_spiral_tine"` (the same with the crescents) or
/// `"godwin_odogherty"` (Godwin & O'Dogherty's integrated narrow tine, with its inertial term).
/// SI units, angles in degrees. Returns `draft_n`, `lift_n`, `static_draft_n`,
/// `speed2_coefficient`, `rupture_angle_deg`, `rupture_distance_m` and the factors `n_gamma`,
/// `n_c`, `n_q`, `n_ca`, `n_a`; an input out of range raises `ValueError` naming it.
#[pyfunction]
#[pyo3(signature = (model, *, width_m, depth_m, friction_angle_deg, interface_angle_deg,
    bulk_density_kg_m3, rake_deg = 90.0, cohesion_pa = 0.0, adhesion_pa = 0.0, speed_m_s = 0.0,
    gravity_m_s2 = 9.81))]
#[allow(clippy::too_many_arguments)]
pub fn tine_forces<'py>(
    py: Python<'py>,
    model: &str,
    width_m: f64,
    depth_m: f64,
    friction_angle_deg: f64,
    interface_angle_deg: f64,
    bulk_density_kg_m3: f64,
    rake_deg: f64,
    cohesion_pa: f64,
    adhesion_pa: f64,
    speed_m_s: f64,
    gravity_m_s2: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let t = Tine {
        width_m,
        depth_m,
        rake_deg,
    };
    let s = Soil {
        cohesion_pa,
        friction_angle_deg,
        interface_angle_deg,
        adhesion_pa,
        bulk_density_kg_m3,
    };
    let model: TineModel =
        model
            .parse()
            .map_err(|e: soilbin_campaign::validation::UnknownTineModel| {
                PyValueError::new_err(e.to_string())
            })?;
    let f = model.forces(&t, &s, speed_m_s, gravity_m_s2);
    let f = f.map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("draft_n", f.draft_n)?;
    d.set_item("lift_n", f.lift_n)?;
    d.set_item("static_draft_n", f.static_draft_n)?;
    d.set_item("speed2_coefficient", f.speed2_coefficient)?;
    d.set_item("rupture_angle_deg", f.rupture_angle_deg)?;
    d.set_item("rupture_distance_m", f.rupture_distance_m)?;
    let k = f.factors;
    for (name, v) in [
        ("n_gamma", k.n_gamma),
        ("n_c", k.n_c),
        ("n_q", k.n_q),
        ("n_ca", k.n_ca),
        ("n_a", k.n_a),
    ] {
        d.set_item(name, v)?;
    }
    Ok(d)
}
