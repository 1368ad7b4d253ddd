//! Checkpoints written by earlier builds still restart, to the bit. `tests/data/layout4/` holds two
//! logs that soilbin wrote at commit 4f06100 (checkpoint layout 4: the EPSD spring inside every
//! pair's history, a column of first particles), `tests/data/layout6/` two that it wrote at commit
//! d254861 (layout 6: before the grid's axis order was saved), `tests/data/layout7/` two that it
//! wrote at commit fc0fc68 (layout 7: before the rebuild rule was saved): each a cohesive EPSD pour
//! run to 0.03 s (`half.mcap`) and the same run on to 0.06 s (`full.mcap`). Today's build restarts
//! `half.mcap` and must end in the state `full.mcap` ends in: the springs, histories and every
//! particle carried over, the grid's axes in the order those runs began with, the lists rebuilt by
//! the rule they ran under (every particle within skin/2).

use soilbin_campaign::checkpoints::decode_run_state;
use soilbin_campaign::scene_run::{open_scene, RunOptions, SceneRun};
use soilbin_dem::neighbor::{GridOrder, RebuildTrigger};
use soilbin_log::checkpoint::{self, Names};
use std::path::{Path, PathBuf};

fn fixtures(layout: u32) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/layout{layout}"))
}

/// The last `/checkpoint` payload of a log.
fn last_checkpoint(log: &Path) -> Vec<u8> {
    let read = soilbin_log::read_messages(log, &["/checkpoint"]).unwrap();
    read.messages.last().expect("a checkpoint").data.clone()
}

/// Restarts the `half.mcap` of layout `layout` (whose run ordered its grid by `order`) with today's
/// build and checks that it ends where the old build's `full.mcap` ended.
fn continues_bit_for_bit(layout: u32, order: GridOrder) {
    let half = last_checkpoint(&fixtures(layout).join("half.mcap"));
    let full = last_checkpoint(&fixtures(layout).join("full.mcap"));
    assert_eq!(checkpoint::version_of(&half).unwrap(), layout);
    let at_half = decode_run_state(&half, None).unwrap().sim;
    assert_eq!(at_half.neighbours.grid_order, order);
    assert_eq!(at_half.neighbours.trigger, RebuildTrigger::HalfSkin);
    let pl = &at_half.neighbours.pairs;
    assert_eq!(pl.rolling.len(), pl.len(), "the old springs are read");
    let springs = pl.rolling.iter().filter(|m| m.length() > 0.0).count();
    assert!(springs >= 5, "springs in flight at 0.03 s: {springs}");

    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("layout{layout}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["continue.ron", "half.mcap"] {
        std::fs::copy(fixtures(layout).join(f), dir.join(f)).unwrap();
    }
    let setup = open_scene(&dir.join("continue.ron")).unwrap();
    assert_eq!(setup.built.sim.time(), at_half.time);
    let out = dir.join("continued.mcap");
    let options = RunOptions {
        out: Some(out.clone()),
        end: None,
    };
    SceneRun::new(setup, &options)
        .unwrap()
        .run(&mut |_| {})
        .unwrap();
    let saved = last_checkpoint(&out);
    assert_eq!(checkpoint::version_of(&saved).unwrap(), checkpoint::VERSION);
    let ended = decode_run_state(&saved, None).unwrap().sim;
    assert_eq!(
        ended.neighbours.grid_order, order,
        "the restart keeps its run's order, and saves it"
    );
    assert_eq!(
        ended.neighbours.trigger,
        RebuildTrigger::HalfSkin,
        "the restart keeps its run's rebuild rule, and saves it"
    );
    let expected = decode_run_state(&full, None).unwrap().sim;
    assert_eq!(ended.time, expected.time);
    assert!(ended.steps > at_half.steps);
    let bytes = |s| checkpoint::encode(&Names::default(), s).unwrap();
    assert!(
        bytes(&ended) == bytes(&expected),
        "the restart from layout {layout} must end where the layout-{layout} run ended"
    );
}

#[test]
fn a_layout_4_epsd_checkpoint_continues_bit_for_bit() {
    continues_bit_for_bit(4, GridOrder::WorldAxes);
}

#[test]
fn a_layout_6_epsd_checkpoint_continues_bit_for_bit() {
    continues_bit_for_bit(6, GridOrder::WorldAxes);
}

#[test]
fn a_layout_7_epsd_checkpoint_continues_bit_for_bit() {
    continues_bit_for_bit(7, GridOrder::ByCellCount);
}

/// A new run orders the grid by cell count and checks its movers before a rebuild. In this 24 mm
/// box of a settled pour (fewer cells up than across) the order is not the world order: without
/// the saved order and rule the restarts above would run in the other ones, and miss.
#[test]
fn a_new_run_orders_its_grid_by_cell_count() {
    let setup = open_scene(&fixtures(6).join("pour.ron")).unwrap();
    let nb = setup.built.sim.state().neighbours;
    assert_eq!(nb.grid_order, GridOrder::ByCellCount);
    assert_eq!(nb.trigger, RebuildTrigger::CheckedMovers);
}

#[test]
fn the_fuzz_fixture_of_layout_4_still_decodes() {
    let log = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/fixtures/bed.mcap");
    let data = last_checkpoint(&log);
    assert_eq!(checkpoint::version_of(&data).unwrap(), 4);
    let state = decode_run_state(&data, None).unwrap();
    let pl = &state.sim.neighbours.pairs;
    assert_eq!(pl.history.len(), pl.len());
    assert_eq!(
        state.sim.neighbours.pairs.row_start.len(),
        state.sim.particles.len() + 1
    );
}
