//! `soilbin calibrate CAMPAIGN.ron`: the surface-energy calibration on this machine, with a progress
//! bar over the campaign's simulated time.

use crate::CliError;
use soilbin_campaign::calibration::file::load_campaign;
use soilbin_campaign::calibration::report::summary;
use soilbin_campaign::calibration::run_campaign;
use std::path::Path;

/// `soilbin calibrate CAMPAIGN`.
pub fn calibrate(campaign: &Path, quiet: bool) -> Result<(), CliError> {
    let c = load_campaign(campaign).map_err(CliError::scene)?;
    let bar = crate::progress_bar(quiet, "trials of the campaign (simulated time, at most)");
    // microseconds of simulated time
    let o = run_campaign(&c, &|done, planned| {
        bar.set_length((planned * 1e6) as u64);
        bar.set_position((done * 1e6) as u64);
    })
    .map_err(CliError::failed)?;
    bar.finish_and_clear();
    println!("{}", summary(&o));
    for f in &o.files {
        println!("wrote {}", f.display());
    }
    println!(
        "{} trial scenes and logs in {}",
        o.calibration.trials.len(),
        c.output_dir().display()
    );
    Ok(())
}
