//! Campaigns on a Slurm cluster, as a job array: one array task a trial, each task running
//! `soilbin campaign trial DIR --index $SLURM_ARRAY_TASK_ID` on the shared campaign directory. The
//! trials' locks keep two tasks off one trial; a resubmission runs only what is not done, and a task
//! cancelled part-way resumes from its last checkpoint when it runs again. No scheduler of our own.

use super::runner::{status, Standing};
use crate::error::PlanError;
use std::path::{Path, PathBuf};
use std::process::Command;

/// How the array is submitted.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (e.g. `02:00:00`).
    pub time: Option<String>,
    /// `--cpus-per-task` (the trial's threads), default 1.
    pub cpus_per_task: u32,
    /// At most this many tasks at once (`%K` of `--array`).
    pub max_running: Option<u32>,
    /// The `soilbin` binary the tasks run (absolute).
    pub binary: PathBuf,
}

/// The `--array` list of `indices` (sorted): ranges `a-b`, single indices, comma-separated.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        parts.push(if end > start {
            format!("{start}-{end}")
        } else {
            format!("{start}")
        });
        k += 1;
    }
    parts.join(",")
}

/// A written (and maybe submitted) array.
#[derive(Debug, Clone)]
pub struct Submission {
    /// The sbatch script.
    pub script: PathBuf,
    /// The trials it runs (those not done).
    pub tasks: Vec<usize>,
    /// The job id `sbatch` answered, once submitted.
    pub job_id: Option<String>,
}

/// Writes `dir/slurm/campaign.sbatch` for the trials not done; `None` when every trial is done.
pub fn write_script(dir: &Path, o: &SlurmOptions) -> Result<Option<Submission>, PlanError> {
    write_script_for(dir, o, None)
}

/// [`write_script`] for the trials of `only` (all when `None`) that are not done.
pub fn write_script_for(
    dir: &Path,
    o: &SlurmOptions,
    only: Option<&[usize]>,
) -> Result<Option<Submission>, PlanError> {
    let st = status(dir)?;
    let mut tasks: Vec<usize> = st
        .trials
        .iter()
        .enumerate()
        .filter(|(k, (_, s))| {
            !matches!(s, Standing::Done | Standing::Waiting(_))
                && only.is_none_or(|o| o.contains(k))
        })
        .map(|(k, _)| k)
        .collect();
    tasks.sort_unstable();
    if tasks.is_empty() {
        return Ok(None);
    }
    let sdir = dir.join("slurm");
    std::fs::create_dir_all(&sdir).map_err(|source| PlanError::Io {
        path: sdir.clone(),
        source,
    })?;
    let abs = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let mut array = array_spec(&tasks);
    if let Some(k) = o.max_running {
        array.push_str(&format!("%{k}"));
    }
    let name = super::plan::Manifest::read(dir)?.name;
    let mut s = format!(
        "#!/bin/bash\n\
         # soilbin campaign {name}: one array task a trial (written by `soilbin campaign submit`)\n\
         #SBATCH --job-name=soilbin-{name}\n\
         #SBATCH --array={array}\n\
         #SBATCH --cpus-per-task={}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --output={}/slurm/%A_%a.out\n",
        o.cpus_per_task.max(1),
        abs.display()
    );
    if let Some(p) = &o.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &o.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    s.push_str(&format!(
        "export RAYON_NUM_THREADS=${{SLURM_CPUS_PER_TASK:-1}}\n\
         exec {} campaign trial {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        o.binary.display(),
        abs.display()
    ));
    let script = sdir.join("campaign.sbatch");
    std::fs::write(&script, s).map_err(|source| PlanError::Io {
        path: script.clone(),
        source,
    })?;
    Ok(Some(Submission {
        script,
        tasks,
        job_id: None,
    }))
}

/// Writes the script and submits it with `sbatch --parsable`; the job id comes back.
pub fn submit(dir: &Path, o: &SlurmOptions) -> Result<Option<Submission>, PlanError> {
    submit_for(dir, o, None, false)
}

/// [`submit`] for the trials of `only` (all when `None`); with `wait`, `sbatch --wait` returns once
/// every task of the array has ended (a search that plans its next trials from these: the
/// calibration's rounds). Whether each trial finished is for the caller to read from the directory.
pub fn submit_for(
    dir: &Path,
    o: &SlurmOptions,
    only: Option<&[usize]>,
    wait: bool,
) -> Result<Option<Submission>, PlanError> {
    let Some(mut sub) = write_script_for(dir, o, only)? else {
        return Ok(None);
    };
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable");
    if wait {
        cmd.arg("--wait");
    }
    let out = cmd.arg(&sub.script).output().map_err(|e| {
        PlanError::Log(format!(
            "sbatch could not be started (is Slurm installed?): {e}"
        ))
    })?;
    // with --wait a failed task makes sbatch fail after the job id: the trials say what happened
    let answered = wait && !out.stdout.is_empty();
    if !out.status.success() && !answered {
        return Err(PlanError::Log(format!(
            "sbatch refused {}: {}",
            sub.script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let id = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .to_string();
    sub.job_id = Some(id);
    Ok(Some(sub))
}

#[cfg(test)]
mod tests {
    #[test]
    fn array_lists_compress_runs() {
        assert_eq!(super::array_spec(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3,5,7-9");
        assert_eq!(super::array_spec(&[4]), "4");
    }
}
