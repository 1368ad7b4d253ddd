//! A campaign's record without its logs (`campaign archive`). Claims:
//! - the record holds every trial's scene and every finished trial's result and no log: `status` and
//!   `analyse` read it as they read the campaign, to the same table;
//! - archiving again adds what finished since, and a campaign planned again from the same file adds
//!   its results to the same record (the responses equal, bit for bit);
//! - the record is never overwritten: a trial whose responses differ, or another campaign, is refused.

#[path = "common/pour_campaign.rs"]
mod pour;

use pour::*;
use std::path::Path;

fn archive_args<'a>(dir: &'a Path, to: &'a Path) -> [&'a str; 5] {
    [
        "campaign",
        "archive",
        dir.to_str().unwrap(),
        "--to",
        to.to_str().unwrap(),
    ]
}

fn archive(dir: &Path, to: &Path) -> String {
    String::from_utf8_lossy(&soilbin(&archive_args(dir, to)).stdout).to_string()
}

fn status(dir: &Path) -> String {
    String::from_utf8_lossy(&soilbin(&["campaign", "status", dir.to_str().unwrap()]).stdout)
        .to_string()
}

fn files_named(dir: &Path, ext: &str) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                files_named(&p, ext)
            } else {
                usize::from(p.extension().is_some_and(|x| x == ext))
            }
        })
        .sum()
}

#[test]
fn the_record_grows_without_the_logs_and_is_never_overwritten() {
    let root = temp_dir("archive");
    let (a, b) = planned_twice(&root, "a", "b");
    let record = root.join("record");
    let n = trial_count(&a);
    for k in ["0", "1"] {
        soilbin(&["campaign", "trial", a.to_str().unwrap(), "--index", k]);
    }
    let first = archive(&a, &record);
    assert!(
        first.contains(&format!(
            "2 trials with a result (2 added now), 0 failed, {} to run",
            n - 2
        )),
        "{first}"
    );
    assert_eq!(files_named(&record, "mcap"), 0, "no log in the record");
    assert!(files_named(&a, "mcap") >= 2);
    assert_eq!(
        files_named(&record, "ron"),
        n + 1,
        "each trial's scene and the campaign file"
    );
    assert!(status(&record).contains("2 done"), "{}", status(&record));

    // the rest of the campaign, then the record again: the new results join it
    soilbin(&["campaign", "run", a.to_str().unwrap(), "--quiet"]);
    let second = archive(&a, &record);
    assert!(
        second.contains(&format!("{n} trials with a result ({} added now)", n - 2)),
        "{second}"
    );
    for k in 0..n {
        assert_eq!(result(&a, k), result(&record, k));
    }
    soilbin(&["campaign", "analyse", a.to_str().unwrap()]);
    soilbin(&["campaign", "analyse", record.to_str().unwrap()]);
    let table = |d: &Path| std::fs::read_to_string(d.join("analysis/responses.csv")).unwrap();
    assert_eq!(
        table(&a),
        table(&record),
        "the record analyses to the same table"
    );

    // the same campaign planned again: its trial's responses equal the record's, so it is taken
    soilbin(&["campaign", "trial", b.to_str().unwrap(), "--index", "0"]);
    let again = archive(&b, &record);
    assert!(
        again.contains(&format!("{n} trials with a result (0 added now)")),
        "{again}"
    );

    // a record whose responses differ is refused, and left as it was
    let p = record.join("trials/0001/result.json");
    let recorded = std::fs::read_to_string(&p).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&recorded).unwrap();
    v["responses"]["height"]["Ok"] = serde_json::json!(1.0);
    let tampered = serde_json::to_string(&v).unwrap();
    std::fs::write(&p, &tampered).unwrap();
    let why = soilbin_fails(&archive_args(&a, &record));
    assert!(why.contains("trial 0001: its responses differ"), "{why}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), tampered);

    // so is another campaign
    let other = root.join("other");
    let file = campaign_file(&root, "Grid(3)", "Table");
    soilbin(&[
        "campaign",
        "plan",
        file.to_str().unwrap(),
        "--dir",
        other.to_str().unwrap(),
        "--probe-steps",
        "0",
    ]);
    let why = soilbin_fails(&archive_args(&other, &record));
    assert!(
        why.contains("holds the record of another campaign"),
        "{why}"
    );
}

#[test]
fn a_response_read_again_from_the_logs_replaces_the_record_of_the_same_run() {
    let root = temp_dir("rescore");
    let (a, _) = planned_twice(&root, "a", "b");
    let record = root.join("record");
    for k in ["0", "1"] {
        soilbin(&["campaign", "trial", a.to_str().unwrap(), "--index", k]);
    }
    // trial 1 as an older build read it: another height from the same logs
    let good = result(&a, 1);
    let p = a.join("trials/0001/result.json");
    let mut old = good.clone();
    old["responses"]["height"]["Ok"] = serde_json::json!(0.5);
    std::fs::write(&p, serde_json::to_string(&old).unwrap()).unwrap();
    archive(&a, &record);
    assert_eq!(result(&record, 1), old);

    let args = |d: &Path| ["campaign", "rescore", d.to_str().unwrap()].map(str::to_string);
    let run = |d: &Path| {
        let out = soilbin(&args(d).each_ref().map(String::as_str));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let report = run(&a);
    assert!(
        report.contains("trial 0001 height: 5.000000e-1 -> "),
        "{report}"
    );
    assert!(
        report.contains("2 trials read again from their logs, 1 rewritten (1 responses changed)"),
        "{report}"
    );
    let now = result(&a, 1);
    assert_eq!(now["responses"], good["responses"], "the logs' reading");
    assert!(now["rescored_by"].is_string(), "{now}");
    assert_eq!(
        (&now["wall_s"], &now["segments"]),
        (&good["wall_s"], &good["segments"])
    );
    assert_eq!(result(&a, 0), {
        let r = result(&a, 0);
        assert!(r.get("rescored_by").is_none(), "unchanged: not rewritten");
        r
    });

    // archived again, the same run read again replaces the record's reading
    let again = archive(&a, &record);
    assert!(
        again.contains("(0 added now, 1 read again and replaced)"),
        "{again}"
    );
    assert_eq!(result(&record, 1), now);
    // the record has no logs: its results are kept as they are
    let report = run(&record);
    assert!(
        report.contains("0 trials read again") && report.contains("2 without logs"),
        "{report}"
    );
    // a different reading that is not the same run's is still refused
    let mut other = now.clone();
    other["wall_s"] = serde_json::json!(1.0);
    other["responses"]["height"]["Ok"] = serde_json::json!(0.25);
    std::fs::write(&p, serde_json::to_string(&other).unwrap()).unwrap();
    let why = soilbin_fails(&archive_args(&a, &record));
    assert!(why.contains("trial 0001: its responses differ"), "{why}");
}
