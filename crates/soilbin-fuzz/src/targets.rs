//! The targets: each puts its input where the real reader finds it and calls what the CLI calls.

use crate::fixtures::{clear, place, reset, scratch};
use crate::split;
use soilbin_campaign::calibration::{file::load_campaign, funnel::trial_scene};
use soilbin_campaign::campaign::file::load_campaign_file;
use soilbin_campaign::campaign::heap::repose_of_log;
use soilbin_campaign::campaign::plan::{plan, write_scene};
use soilbin_campaign::compare::{read_measured, series_stats};
use soilbin_campaign::mechanism_run::read_soil_csv;
use soilbin_campaign::scene_run::open_scene;
use soilbin_cosim::repose::ReposeOptions;
use soilbin_cosim::DriveState;
use soilbin_log::Message;
use soilbin_mech::soil::{soil_at, SoilSource};
use std::fmt::Display;
use std::path::Path;

/// Scenes up to this many particles are built (inserted, restored) as well as planned: building is
/// what a run does first, and a small one costs about a millisecond.
const BUILD_AT_MOST: u64 = 300;

/// A campaign of up to this many trials is planned into the scratch folder (each trial is a folder
/// with its scene, built to check it).
const PLAN_AT_MOST: f64 = 4.0;

/// An error is formatted (its message must say something): formatting a located error slices the
/// file's text, where a wrong column would panic.
fn shown(e: &dyn Display) {
    let text = e.to_string();
    assert!(!text.trim().is_empty(), "an error with an empty message");
}

/// An error shown, and how far the input got.
fn refused(e: &dyn Display, at: &'static str) -> &'static str {
    shown(e);
    at
}

/// A scene and the material file it includes, as `soilbin check` and then `soilbin run` read them.
pub(crate) fn scene(data: &[u8]) -> &'static str {
    let (main, include) = split(data);
    match include {
        Some(b) => place("materials.ron", b),
        None => reset("materials.ron"),
    };
    let path = place("scene.ron", main);
    check_and_build(&path)
}

/// What `check` does, and what `run` does before its first step when the scene is small.
fn check_and_build(path: &Path) -> &'static str {
    let ls = match soilbin_scene::load(path) {
        Ok(ls) => ls,
        Err(e) => {
            shown(&e);
            // `soilbin mechanism` reads a mechanism file of its own form
            return match soilbin_scene::load_mechanism(path) {
                Ok(m) => match soilbin_scene::mechanism_model(&m) {
                    Ok(_) => "a mechanism file, its model built",
                    Err(e) => refused(&e, "a mechanism file, refused when its model is built"),
                },
                Err(_) => "refused when read",
            };
        }
    };
    let prepared = match soilbin_scene::prepare(&ls) {
        Ok(p) => p,
        Err(e) => return refused(&e, "refused when checked"),
    };
    let planned = match prepared.plan(&ls) {
        Ok(p) => p,
        Err(e) => return refused(&e, "refused when planned"),
    };
    for w in soilbin_scene::include_warnings(&ls) {
        shown(&w);
    }
    if planned.particles > BUILD_AT_MOST {
        return "planned";
    }
    match open_scene(path) {
        Ok(setup) => {
            setup.warnings.iter().for_each(|w| shown(w));
            if setup.loaded.scene.start_from.is_some() {
                "built and restored"
            } else {
                "built"
            }
        }
        Err(e) => refused(&e, "refused when built"),
    }
}

/// A campaign file and its template: `campaign plan` for the sweep form, the trial scenes for the
/// calibration form.
pub(crate) fn campaign(data: &[u8]) -> &'static str {
    let (main, template) = split(data);
    match template {
        Some(b) => place("template.ron", b),
        None => reset("template.ron"),
    };
    let path = place("campaign.ron", main);
    let sweep = match load_campaign_file(&path) {
        Ok(c) => {
            let d = &c.def;
            if d.design.size(d.parameters.len()) * d.seeds as f64 > PLAN_AT_MOST {
                return "a campaign read (too many trials to plan here)";
            }
            let dir = scratch().join("plan");
            clear(&dir);
            match plan(&c, &dir) {
                Ok(_) => return "a campaign planned",
                Err(e) => refused(&e, "a campaign refused when planned"),
            }
        }
        Err(e) => refused(&e, "refused as a campaign"),
    };
    match load_campaign(&path) {
        Ok(c) => {
            let gamma = c.def.surface_energy_levels.first().copied().unwrap_or(0.0);
            let scene = trial_scene(&c, gamma, 1, "trial.mcap");
            let trial = scratch().join("trial.ron");
            match write_scene(&trial, &scene, "a fuzzed calibration trial") {
                Ok(()) => check_only(&trial),
                Err(e) => refused(&e, "a calibration whose trial cannot be written"),
            }
        }
        Err(e) => {
            shown(&e);
            sweep
        }
    }
}

/// What `check` does (no factory runs).
fn check_only(path: &Path) -> &'static str {
    match soilbin_scene::load(path) {
        Ok(ls) => match soilbin_scene::prepare(&ls).and_then(|p| p.plan(&ls)) {
            Ok(_) => "a calibration whose trial plans",
            Err(e) => refused(&e, "a calibration whose trial is refused"),
        },
        Err(e) => refused(&e, "a calibration whose trial cannot be read"),
    }
}

/// An STL file, as a `Mesh` geometry reads it.
pub(crate) fn stl(data: &[u8]) -> &'static str {
    let path = place("fuzzed.stl", data);
    match soilbin_scene::stl::load_stl(&path, Default::default()) {
        Ok((mesh, report)) => {
            assert!(!mesh.is_empty(), "a mesh read with no triangle");
            match soilbin_scene::stl::degenerate_warning(&path, &report) {
                Some(w) => refused(&w, "a mesh with degenerate triangles dropped"),
                None => "a mesh",
            }
        }
        Err(e) => refused(&e, "refused"),
    }
}

/// An MCAP log, as `replay` (every topic to CSV, the frames decoded), `repose` and `start_from`
/// (its checkpoint restored into the scene that wrote it) read it.
pub(crate) fn log(data: &[u8]) -> &'static str {
    let path = place("fuzzed.mcap", data);
    let read = match soilbin_log::read_messages(&path, &[]) {
        Ok(read) => read,
        Err(e) => return refused(&e, "refused as a log"),
    };
    if let Some(d) = &read.damage {
        shown(d);
    }
    export(&read.messages);
    if let Err(e) = soilbin_log::read_summary(&path) {
        shown(&e);
    }
    if let Err(e) = repose_of_log(&path, None, &ReposeOptions::default(), None) {
        shown(&e);
    }
    // `start_from` restores the last checkpoint into the scene that wrote it: the bed's or the
    // two-way arm's, told apart by the drive's state (building a scene costs milliseconds, so only
    // a checkpoint that decodes is tried, as a restart would first decode it)
    let Some(last) = read
        .messages
        .iter()
        .rev()
        .find(|m| m.topic == "/checkpoint")
    else {
        return "read, no checkpoint";
    };
    let scene = match soilbin_campaign::checkpoints::decode_run_state(&last.data, None) {
        Ok(c) if matches!(c.drive, Some(DriveState::TwoWay { .. })) => "restart-twoway.ron",
        Ok(_) => "restart-bed.ron",
        Err(e) => return refused(&e, "read, its checkpoint refused"),
    };
    match open_scene(&scratch().join(scene)) {
        Ok(_) => "read, and its checkpoint restored",
        Err(e) => refused(&e, "read, its checkpoint refused by the scene"),
    }
}

/// Every topic of a log to CSV, and the particle frames decoded.
fn export(messages: &[Message]) {
    let mut topics: Vec<&str> = messages.iter().map(|m| m.topic.as_str()).collect();
    topics.sort_unstable();
    topics.dedup();
    for t in topics {
        let of: Vec<Message> = messages.iter().filter(|m| m.topic == t).cloned().collect();
        if t == "/particles" {
            for m in &of {
                if let Err(e) = soilbin_log::decode_particles(&m.data) {
                    shown(&e);
                }
            }
        } else if let Err(e) = soilbin_log::json_to_csv(&of) {
            shown(&e);
        }
    }
}

/// A CSV table, as `compare` reads its measured series and `mechanism --soil-load` its load.
pub(crate) fn csv(data: &[u8]) -> &'static str {
    let path = place("fuzzed.csv", data);
    let measured = match read_measured(&path) {
        Ok((_, rows)) => {
            let torque: Vec<f64> = rows.iter().map(|r| r.1).collect();
            let _ = series_stats(&torque);
            "a measured series"
        }
        Err(e) => refused(&e, "refused"),
    };
    match read_soil_csv(&path) {
        Ok(table) => {
            assert!(matches!(table, SoilSource::Table(_)), "a table read");
            for k in 0..72 {
                let (fx, fy, t) = soil_at(&table, 5.0 * k as f64);
                let _ = fx + fy + t;
            }
            "a soil-load table"
        }
        Err(e) => {
            shown(&e);
            measured
        }
    }
}
