//! Planning a campaign: the design's points, each with its seeds, written as self-contained trial
//! scenes (`trials/0007/scene.ron`, every path absolute, includes merged) with a manifest
//! (`manifest.json`) and the campaign file itself; each trial scene checked by building it, so a
//! parameter value the engine refuses is reported before anything runs.

use super::design::Point;
use super::file::{CampaignFile, LoadedCampaignFile};
use crate::error::PlanError;
use serde::{Deserialize, Serialize};
use soilbin_scene::error::{key, Seg};
use soilbin_scene::schema::{ArmShapeDef, Scene, ShapeDef};
use soilbin_scene::LoadedScene;
use std::path::{Path, PathBuf};

/// The file a campaign directory is described by.
pub const MANIFEST: &str = "manifest.json";

/// Who planned the trials: the engine's version, commit and the contact-law options of the template.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// soilbin version.
    pub version: String,
    /// git commit, when the build knew it.
    pub git_commit: Option<String>,
    /// The template's contact-law options, as the scene gives them.
    pub contact_law: String,
}

impl Provenance {
    /// This build's provenance for a scene with the contact-law options `law`.
    pub fn here(law: String) -> Self {
        Provenance {
            version: env!("CARGO_PKG_VERSION").into(),
            git_commit: soilbin_scene::GIT_COMMIT.map(str::to_string),
            contact_law: law,
        }
    }
}

/// One planned trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialEntry {
    /// Index in the campaign (the Slurm array index).
    pub index: usize,
    /// Its folder name under `trials/`.
    pub id: String,
    /// The design point it belongs to.
    pub point: usize,
    /// The scene's seed.
    pub seed: u64,
    /// The point in the unit cube.
    pub u: Vec<f64>,
    /// The parameters' values, in the campaign file's order.
    pub values: Vec<f64>,
    /// (trajectory, step, parameter moved) of a Morris point.
    #[serde(default)]
    pub morris: Option<(usize, usize, Option<usize>)>,
    /// A verification trial at a calibrated point (fresh seeds), not part of the design.
    #[serde(default)]
    pub verification: bool,
    /// A verification trial whose test failed, made a design trial by `campaign verify`: the design
    /// refined with it (its point joins the fit).
    #[serde(default)]
    pub refined: bool,
}

/// A campaign directory's manifest: everything `run`, `trial`, `status` and `analyse` need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The campaign's name.
    pub name: String,
    /// Who planned it.
    pub provenance: Provenance,
    /// The parameters' labels, in order.
    pub parameters: Vec<String>,
    /// The responses' names.
    pub responses: Vec<String>,
    /// The trials.
    pub trials: Vec<TrialEntry>,
}

impl Manifest {
    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> Result<Manifest, PlanError> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|source| PlanError::Io {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| PlanError::Manifest {
            path,
            reason: e.to_string(),
        })
    }

    /// Writes `dir/manifest.json` (atomically).
    pub fn write(&self, dir: &Path) -> Result<(), PlanError> {
        let json = serde_json::to_string_pretty(self).map_err(|e| PlanError::Manifest {
            path: dir.join(MANIFEST),
            reason: e.to_string(),
        })?;
        write_atomically(&dir.join(MANIFEST), json.as_bytes())
    }

    /// The folder of trial `index`.
    pub fn trial_dir(&self, dir: &Path, index: usize) -> Option<PathBuf> {
        self.trials
            .get(index)
            .map(|t| dir.join("trials").join(&t.id))
    }
}

/// Makes the scene's relative paths absolute against `base` and merges its includes, so the scene
/// can be written anywhere.
fn self_contained(ls: &LoadedScene) -> Scene {
    let mut s = ls.scene.clone();
    // absolute, so the trial's folder can name it whatever folder the campaign was planned from
    let abs = |p: &str| {
        let r = ls.resolve(p);
        std::path::absolute(&r).unwrap_or(r).display().to_string()
    };
    s.includes.clear();
    for g in &mut s.geometries {
        if let ShapeDef::Mesh { stl, .. } = &mut g.shape {
            *stl = abs(stl);
        }
    }
    if let Some(m) = &mut s.mechanism {
        if let ArmShapeDef::Stl { path, .. } = &mut m.arm.shape {
            *path = abs(path);
        }
    }
    if let Some(from) = &s.start_from {
        s.start_from = Some(abs(from));
    }
    s
}

/// Sets the campaign's derived numbers of a trial's scene from its parameter values.
fn apply_derived(
    c: &LoadedCampaignFile,
    values: &[f64],
    scene: &mut Scene,
) -> Result<(), PlanError> {
    let d = &c.def;
    for (j, dv) in d.derived.iter().enumerate() {
        let x = d
            .parameters
            .iter()
            .zip(values)
            .find(|(q, _)| q.label() == dv.of)
            .map(|(_, v)| *v)
            .unwrap_or(f64::NAN);
        soilbin_scene::paths::set(scene, &dv.path, dv.value(x)).map_err(|e| {
            PlanError::Path(Box::new(
                c.err(&[key("derived"), Seg::Index(j), key("path")], e.to_string()),
            ))
        })?;
    }
    Ok(())
}

/// Writes `scene` as RON to `path`, with a comment saying where it comes from.
pub fn write_scene(path: &Path, scene: &Scene, comment: &str) -> Result<(), PlanError> {
    let pretty = ron::ser::PrettyConfig::default().struct_names(true);
    let body = ron::ser::to_string_pretty(scene, pretty).map_err(|e| PlanError::Scene {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    std::fs::write(path, format!("// {comment}\n{body}")).map_err(|source| PlanError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// What `plan` did.
#[derive(Debug, Clone)]
pub struct Planned {
    /// The manifest written.
    pub manifest: Manifest,
    /// The campaign directory.
    pub dir: PathBuf,
}

/// Plans the campaign into `dir` (which must not hold another campaign).
pub fn plan(c: &LoadedCampaignFile, dir: &Path) -> Result<Planned, PlanError> {
    if dir.join(MANIFEST).exists() {
        return Err(PlanError::Exists(dir.to_path_buf()));
    }
    let d = &c.def;
    let template = soilbin_scene::load(&c.template()).map_err(|e| {
        PlanError::Template(Box::new(
            c.err(&[key("template")], e.to_string().replace('\n', "\n  ")),
        ))
    })?;
    let base = self_contained(&template);
    let points: Vec<Point> = d.design.points(d.parameters.len(), d.design_seed);
    let checkpoint_every = d.checkpoint_every.unwrap_or(base.time.end / 10.0);
    let trials_dir = dir.join("trials");
    std::fs::create_dir_all(&trials_dir).map_err(|source| PlanError::Io {
        path: trials_dir.clone(),
        source,
    })?;
    let mut trials = Vec::with_capacity(points.len() * d.seeds as usize);
    for (k, p) in points.iter().enumerate() {
        let (values, u): (Vec<f64>, Vec<f64>) = match d.design.level_values(k) {
            Some(v) => {
                let u = d
                    .parameters
                    .iter()
                    .zip(&v)
                    .map(|(q, x)| q.fraction(*x))
                    .collect();
                (v, u)
            }
            None => (
                d.parameters
                    .iter()
                    .zip(&p.u)
                    .map(|(q, u)| q.value(*u))
                    .collect(),
                p.u.clone(),
            ),
        };
        for seed in 1..=d.seeds as u64 {
            let index = trials.len();
            let id = format!("{index:04}");
            let mut scene = base.clone();
            for (j, (q, v)) in d.parameters.iter().zip(&values).enumerate() {
                soilbin_scene::paths::set(&mut scene, &q.path, *v).map_err(|e| {
                    PlanError::Path(Box::new(c.err(
                        &[key("parameters"), Seg::Index(j), key("path")],
                        e.to_string(),
                    )))
                })?;
            }
            apply_derived(c, &values, &mut scene)?;
            scene.seed = seed;
            // a `{seed}` in start_from stays: the run resolves it with this seed
            scene.name = format!("{}-{id}", d.name);
            scene.output.mcap = "trial.mcap".into();
            scene.output.checkpoint_every = Some(checkpoint_every);
            let tdir = trials_dir.join(&id);
            std::fs::create_dir_all(&tdir).map_err(|source| PlanError::Io {
                path: tdir.clone(),
                source,
            })?;
            let path = tdir.join("scene.ron");
            let what = format!(
                "trial {id} of campaign {} (point {k}, seed {seed}): {}",
                c.path.display(),
                d.parameters
                    .iter()
                    .zip(&values)
                    .map(|(q, v)| format!("{} = {v}", q.label()))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            write_scene(&path, &scene, &what)?;
            let ls = soilbin_scene::load(&path)
                .map_err(|e| PlanError::Trial(id.clone(), Box::new(e)))?;
            soilbin_scene::build(&ls).map_err(|e| PlanError::Trial(id.clone(), Box::new(e)))?;
            trials.push(TrialEntry {
                index,
                id,
                point: k,
                seed,
                u: u.clone(),
                values: values.clone(),
                morris: p.morris,
                verification: false,
                refined: false,
            });
        }
    }
    let manifest = Manifest {
        name: d.name.clone(),
        provenance: Provenance::here(format!("{:?}", base.contact_model)),
        parameters: d.parameters.iter().map(|q| q.label().to_string()).collect(),
        responses: d.responses.keys().cloned().collect(),
        trials,
    };
    std::fs::write(dir.join("campaign.ron"), &c.text).map_err(|source| PlanError::Io {
        path: dir.join("campaign.ron"),
        source,
    })?;
    manifest.write(dir)?;
    Ok(Planned {
        manifest,
        dir: dir.to_path_buf(),
    })
}

/// Writes a file so that a reader sees the old content or the new, never a part: a temporary file
/// beside it, renamed over it.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), PlanError> {
    let tmp = path.with_extension("tmp");
    let io = |source| PlanError::Io {
        path: path.to_path_buf(),
        source,
    };
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// What a campaign will cost, estimated before anything runs from a short timed probe of its first
/// trial: the probe's cost per step times each trial's own steps (trials may end at different times:
/// a derived end time), and the log each trial writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Preflight {
    /// Trials.
    pub trials: usize,
    /// The fewest and the most steps a trial takes (from its start to its end).
    pub steps_per_trial: (u64, u64),
    /// Steps of all the trials together.
    pub total_steps: u64,
    /// Particles in the probe (at the trial's start).
    pub particles: usize,
    /// Wall-clock seconds of the probe and the steps it took.
    pub probe: (f64, u64),
    /// Threads the probe ran on.
    pub threads: usize,
    /// Estimated core-hours of the whole campaign.
    pub core_hours: f64,
    /// Estimated bytes of logs of the whole campaign.
    pub log_bytes: f64,
    /// True when a trial may end before its end time (a heap's rest rule): the figures are then the
    /// most it can take.
    pub ends_early: bool,
}

impl Preflight {
    /// In words: core-hours, what the probe measured, disk.
    pub fn report(&self) -> String {
        let (fewest, most) = self.steps_per_trial;
        let steps = if fewest == most {
            format!("{most} steps a trial")
        } else {
            format!(
                "{fewest} to {most} steps a trial, {} in all",
                self.total_steps
            )
        };
        format!(
            "{} trials, estimated {}{:.2} core-hours ({} particles, {steps}; the probe took {:.2} s for {} steps on {} threads) and {:.0} MB of logs",
            self.trials,
            if self.ends_early { "at most " } else { "" },
            self.core_hours,
            self.particles,
            self.probe.0,
            self.probe.1,
            self.threads,
            self.log_bytes / 1e6
        )
    }
}

/// Times `probe_steps` steps of the campaign's first trial (nothing written) and estimates the
/// campaign's core-hours and disk.
pub fn preflight(dir: &Path, probe_steps: u64) -> Result<Preflight, PlanError> {
    use soilbin_cosim::{MemorySink, NoArm, OutputPlan, Run};
    let m = Manifest::read(dir)?;
    let tdir = m.trial_dir(dir, 0).ok_or(PlanError::NoTrial(0, 0))?;
    let setup = crate::scene_run::open_scene(&tdir.join("scene.ron"))
        .map_err(|e| PlanError::Trial(m.trials[0].id.clone(), Box::new(e)))?;
    let scene = setup.loaded.scene.clone();
    let sim = setup.built.sim;
    let (t0, dt, n) = (sim.time(), sim.dt(), sim.particles().len());
    let first_steps = ((scene.time.end - t0) / dt).ceil().max(0.0) as u64;
    let steps = probe_steps.min(first_steps).max(1);
    let state_bytes = soilbin_log::checkpoint::encode(&Default::default(), &sim.state())
        .map(|b| b.len())
        .unwrap_or(0) as f64;
    let plan = OutputPlan {
        end: t0 + steps as f64 * dt,
        frame_every: f64::INFINITY,
        ..Default::default()
    };
    let drive: Box<dyn soilbin_cosim::ArmDrive> = match &setup.built.mechanism {
        Some(mech) => mech.drive().map_err(|e| PlanError::Log(e.to_string()))?,
        None => Box::new(NoArm),
    };
    let mut run = Run::new(sim, drive, MemorySink::default(), plan);
    let started = std::time::Instant::now();
    let _ = run.run_to_end(&mut |_| {});
    let wall = started.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads();
    // each trial's own span and output (a derived end time differs from trial to trial)
    let (mut fewest, mut most, mut total_steps, mut log_bytes) = (u64::MAX, 0, 0, 0.0);
    for (k, t) in m.trials.iter().enumerate() {
        let trial = match k {
            0 => scene.clone(),
            _ => {
                let file = m
                    .trial_dir(dir, k)
                    .ok_or(PlanError::NoTrial(k, 0))?
                    .join("scene.ron");
                soilbin_scene::load(&file)
                    .map_err(|e| PlanError::Trial(t.id.clone(), Box::new(e)))?
                    .scene
            }
        };
        let span = (trial.time.end - t0).max(0.0);
        let steps = (span / dt).ceil() as u64;
        (fewest, most, total_steps) = (fewest.min(steps), most.max(steps), total_steps + steps);
        let o = &trial.output;
        let frames = span / o.frame_every;
        let checkpoints = o.checkpoint_every.map(|c| span / c).unwrap_or(0.0) + 1.0;
        let series = o.probe_every.map(|p| span / p).unwrap_or(steps as f64);
        log_bytes += frames * n as f64 * soilbin_log::POINT_STRIDE as f64
            + checkpoints * state_bytes
            + series * 160.0 * (trial.geometries.len() + 2) as f64;
    }
    Ok(Preflight {
        trials: m.trials.len(),
        steps_per_trial: (fewest.min(most), most),
        total_steps,
        particles: n,
        probe: (wall, steps),
        threads,
        core_hours: wall / steps as f64 * total_steps as f64 * threads as f64 / 3600.0,
        log_bytes,
        ends_early: scene.time.until.is_some(),
    })
}

/// Adds `seeds` verification trials (seeds 1001, 1002, …) at the parameter values `values` to the
/// campaign in `dir`: a new point, built from the first trial's scene; returns the new trials.
pub fn verify(dir: &Path, values: &[f64], seeds: u32) -> Result<Vec<TrialEntry>, PlanError> {
    let m = Manifest::read(dir)?;
    // seeds are fresh across rounds: those of a failed round folded into the design count too
    let used = m.trials.iter().filter(|t| t.verification || t.refined);
    let first_seed = 1001 + used.count() as u64;
    let seeds: Vec<u64> = (first_seed..first_seed + seeds as u64).collect();
    add_trials(dir, values, &seeds, true)
}

/// Adds trials at the parameter values `values` with the given `seeds` to the campaign in `dir`,
/// each built from the first trial's scene (a value outside the design's range is allowed: a search
/// that widens its bracket); they join the point of earlier trials at the same values (bit for bit,
/// and of the same kind), or a new point. Returns the new trials.
pub fn add_trials(
    dir: &Path,
    values: &[f64],
    seeds: &[u64],
    verification: bool,
) -> Result<Vec<TrialEntry>, PlanError> {
    let mut m = Manifest::read(dir)?;
    let c = campaign_of(dir)?;
    if values.len() != c.parameters.len() {
        return Err(PlanError::Log(format!(
            "expected {} parameter values, found {}",
            c.parameters.len(),
            values.len()
        )));
    }
    let first = m.trial_dir(dir, 0).ok_or(PlanError::NoTrial(0, 0))?;
    let base = soilbin_scene::load(&first.join("scene.ron"))
        .map_err(|e| PlanError::Trial(m.trials[0].id.clone(), Box::new(e)))?
        .scene;
    let same = |t: &&TrialEntry| {
        t.verification == verification
            && t.values.len() == values.len()
            && t.values
                .iter()
                .zip(values)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    };
    let point = match m.trials.iter().find(same) {
        Some(t) => t.point,
        None => m.trials.iter().map(|t| t.point).max().unwrap_or(0) + 1,
    };
    let what = if verification {
        "verification trial"
    } else {
        "trial"
    };
    let mut added = Vec::new();
    for &seed in seeds {
        let index = m.trials.len();
        let id = format!("{index:04}");
        let mut scene = base.clone();
        for (q, v) in c.parameters.iter().zip(values) {
            soilbin_scene::paths::set(&mut scene, &q.path, *v)
                .map_err(|e| PlanError::Log(e.to_string()))?;
        }
        scene.seed = seed;
        scene.name = format!("{}-{id}", m.name);
        let tdir = dir.join("trials").join(&id);
        std::fs::create_dir_all(&tdir).map_err(|source| PlanError::Io {
            path: tdir.clone(),
            source,
        })?;
        let path = tdir.join("scene.ron");
        let at = c
            .parameters
            .iter()
            .zip(values)
            .map(|(q, v)| format!("{} = {v}", q.label()))
            .collect::<Vec<_>>()
            .join(", ");
        write_scene(
            &path,
            &scene,
            &format!("{what} {id} (point {point}, seed {seed}), added: {at}"),
        )?;
        let ls =
            soilbin_scene::load(&path).map_err(|e| PlanError::Trial(id.clone(), Box::new(e)))?;
        soilbin_scene::build(&ls).map_err(|e| PlanError::Trial(id.clone(), Box::new(e)))?;
        let u = c
            .parameters
            .iter()
            .zip(values)
            .map(|(q, v)| q.fraction(*v))
            .collect();
        let t = TrialEntry {
            index,
            id,
            point,
            seed,
            u,
            values: values.to_vec(),
            morris: None,
            verification,
            refined: false,
        };
        m.trials.push(t.clone());
        added.push(t);
    }
    m.write(dir)?;
    Ok(added)
}

/// The campaign file copied into a campaign directory.
pub fn campaign_of(dir: &Path) -> Result<CampaignFile, PlanError> {
    let path = dir.join("campaign.ron");
    let text = std::fs::read_to_string(&path).map_err(|source| PlanError::Io {
        path: path.clone(),
        source,
    })?;
    soilbin_scene::parse_as(&path, &text).map_err(|e| PlanError::Template(Box::new(e)))
}
