//! The lists as earlier checkpoint layouts saved them, read, then converted to today's lists:
//! layouts 3 and 4 with a column of first particles and the EPSD rolling spring inside every pair's
//! history, layouts 5 and 6 without the grid's axis order, layout 7 without the rebuild rule. Every
//! one restores the order its run started with (x fastest, [`GridOrder::WorldAxes`], before layout
//! 7) and the rule it ran under ([`RebuildTrigger::HalfSkin`]), so that the restart continues to
//! the bit.

use super::{
    GridOrder, Neighbours, PairHistory, PairList, PairOutput, RebuildTrigger, WallContactList,
};
use crate::contact::ContactHistory;
use glam::DVec3;
use serde::Deserialize;

/// A pair list of layouts 3 and 4 (the same fields in the same order as saved).
#[derive(Debug, Clone, Deserialize)]
pub struct LegacyPairList {
    row_start: Vec<u32>,
    _first: Vec<u32>,
    second: Vec<u32>,
    history: Vec<ContactHistory>,
    out: Vec<PairOutput>,
    second_start: Vec<u32>,
    second_pairs: Vec<u32>,
}

/// The neighbour lists of layouts 3 and 4.
#[derive(Debug, Clone, Deserialize)]
pub struct LegacyNeighbours {
    skin: f64,
    gap_pair: f64,
    gap_wall: f64,
    pairs: LegacyPairList,
    walls: WallContactList,
    x_ref: Vec<DVec3>,
    rebuilds: u64,
    cell_size: f64,
}

impl From<LegacyNeighbours> for Neighbours {
    fn from(o: LegacyNeighbours) -> Self {
        let p = o.pairs;
        // the springs are kept; a restore empties them where the model is not EPSD
        let rolling = p.history.iter().map(|h| h.rolling).collect();
        Neighbours {
            skin: o.skin,
            gap_pair: o.gap_pair,
            gap_wall: o.gap_wall,
            pairs: PairList {
                row_start: p.row_start,
                second: p.second,
                history: p.history.into_iter().map(PairHistory::from).collect(),
                rolling,
                out: p.out,
                row_total: Vec::new(),
                second_start: p.second_start,
                second_pairs: p.second_pairs,
            },
            walls: o.walls,
            x_ref: o.x_ref,
            rebuilds: o.rebuilds,
            cell_size: o.cell_size,
            grid_order: GridOrder::WorldAxes,
            trigger: RebuildTrigger::HalfSkin,
            ..Neighbours::default()
        }
    }
}

/// The neighbour lists of layouts 5 and 6 (today's, before the grid's axis order was saved).
#[derive(Debug, Clone, Deserialize)]
pub struct NeighboursV6 {
    skin: f64,
    gap_pair: f64,
    gap_wall: f64,
    pairs: PairList,
    walls: WallContactList,
    x_ref: Vec<DVec3>,
    rebuilds: u64,
    cell_size: f64,
}

impl From<NeighboursV6> for Neighbours {
    fn from(o: NeighboursV6) -> Self {
        Neighbours {
            skin: o.skin,
            gap_pair: o.gap_pair,
            gap_wall: o.gap_wall,
            pairs: o.pairs,
            walls: o.walls,
            x_ref: o.x_ref,
            rebuilds: o.rebuilds,
            cell_size: o.cell_size,
            grid_order: GridOrder::WorldAxes,
            trigger: RebuildTrigger::HalfSkin,
            ..Neighbours::default()
        }
    }
}

/// The neighbour lists of layout 7: layout 6's fields, then the grid's axis order (the codec writes
/// a struct's fields in order, with nothing between, so the nested struct reads the same bytes).
#[derive(Debug, Clone, Deserialize)]
pub struct NeighboursV7 {
    lists: NeighboursV6,
    grid_order: GridOrder,
}

impl From<NeighboursV7> for Neighbours {
    fn from(o: NeighboursV7) -> Self {
        // layout 6's lists and rule, in the order the run began with
        Neighbours {
            grid_order: o.grid_order,
            ..o.lists.into()
        }
    }
}
