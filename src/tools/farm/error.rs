//! Why a farm cannot be generated. The messages name the farm's items (its spacing, depth,
//! buoys, a platform line, a shared line); a command line that sets those items maps each
//! error to its own option names ([`FarmError::item`], [`Hint`]).

use std::fmt;

use crate::numfmt::Eng;

/// A number of the farm's specification that must be a positive length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// The grid pitch.
    Spacing,
    /// The water depth.
    Depth,
}

impl Item {
    /// The item in words.
    pub fn name(self) -> &'static str {
        match self {
            Item::Spacing => "spacing",
            Item::Depth => "depth",
        }
    }
}

/// Why buoys were asked for on a farm without shared lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoSharedLines {
    /// Shared lines were not asked for.
    NotAsked,
    /// One platform has no neighbour to share a line with.
    SinglePlatform,
    /// With shared anchors too, shared lines run along x only, and the farm has one column.
    AnchorsAlongY,
}

/// What the user can change so that a spacing works.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hint {
    /// Share the facing lines (shared lines or shared anchors) or widen the spacing.
    ShareOrWiden,
    /// Put midspan buoys on the shared lines.
    AddBuoys,
    /// Give a spacing to try.
    GiveSpacing,
}

impl Hint {
    /// The hint in words.
    pub fn words(self) -> &'static str {
        match self {
            Hint::ShareOrWiden => "share them, or widen the spacing",
            Hint::AddBuoys => "or add midspan buoys",
            Hint::GiveSpacing => "give a spacing to try one",
        }
    }
}

/// Why [`super::generate`] made no farm.
#[derive(Debug, Clone, PartialEq)]
pub enum FarmError {
    /// No rows or no columns.
    EmptyGrid { rows: usize, cols: usize },
    /// More than [`super::MAX_BODIES`] platforms.
    TooManyBodies { rows: usize, cols: usize },
    /// A spacing or depth that is not a positive, finite number of metres.
    NotPositive { item: Item, value: f64 },
    /// Buoys on a farm without shared lines.
    BuoysWithoutSharedLines(NoSharedLines),
    /// Buoys that cannot be sized (level fairleads, a line with weight to lift, a depth at
    /// which a buoy balances), and why.
    Buoys(String),
    /// A spacing (the given one, or none by default: `spacing` is `None`) at which the farm
    /// cannot be laid out: lines that would cross, fairleads that pass each other, a shared
    /// line that would sag onto the seabed.
    Spacing {
        spacing: Option<f64>,
        reason: String,
        hint: Option<Hint>,
    },
    /// The platform deck or the platform's lines cannot be used (it does not parse, has no
    /// fairlead, several bodies, no line to share towards a neighbour, ...).
    Platform(String),
    /// A line that cannot be solved at rest or sized to its target tension.
    Line(String),
    /// More nodes or lines than a deck may hold.
    TooLarge {
        rows: usize,
        cols: usize,
        nodes: usize,
        lines: usize,
    },
}

impl FarmError {
    /// The specification item the error is about, if one.
    pub fn item(&self) -> Option<Item> {
        match self {
            FarmError::NotPositive { item, .. } => Some(*item),
            FarmError::Spacing { .. } => Some(Item::Spacing),
            _ => None,
        }
    }
}

impl fmt::Display for FarmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FarmError::EmptyGrid { rows, cols } => write!(
                f,
                "a farm needs at least 1 row and 1 column, got {rows} rows and {cols} columns"
            ),
            FarmError::TooManyBodies { rows, cols } => write!(
                f,
                "at most {} platforms, got {rows} x {cols} = {}",
                super::MAX_BODIES,
                rows.saturating_mul(*cols)
            ),
            FarmError::NotPositive { item, value } => write!(
                f,
                "the {} must be a positive number of metres, got {value}",
                item.name()
            ),
            FarmError::BuoysWithoutSharedLines(why) => f.write_str(match why {
                NoSharedLines::NotAsked => "buoys go on the shared lines: they need shared lines",
                NoSharedLines::SinglePlatform => "buoys: a single platform has no shared lines",
                NoSharedLines::AnchorsAlongY => {
                    "buoys: this farm has no shared lines (with shared anchors too, shared \
                     lines run along x only: it needs at least 2 columns)"
                }
            }),
            FarmError::Buoys(reason) => write!(f, "buoys: {reason}"),
            FarmError::Spacing {
                spacing,
                reason,
                hint,
            } => {
                if let Some(s) = spacing {
                    write!(f, "spacing {} m: ", Eng(*s))?;
                }
                f.write_str(reason)?;
                match hint {
                    Some(h) => write!(f, " ({})", h.words()),
                    None => Ok(()),
                }
            }
            FarmError::Platform(reason) | FarmError::Line(reason) => f.write_str(reason),
            FarmError::TooLarge {
                rows,
                cols,
                nodes,
                lines,
            } => write!(
                f,
                "a {rows} x {cols} farm of this platform has {nodes} nodes and {lines} lines; a \
                 deck holds at most {} nodes and {} lines",
                crate::deck::MAX_NODES,
                crate::deck::MAX_LINES
            ),
        }
    }
}

impl std::error::Error for FarmError {}
