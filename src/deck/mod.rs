//! Input decks (the paper's format and MAP++'s format) -> `Deck`.
//!
//! A deck has four sections, each opened by a line of dashes naming it (any number of dashes,
//! any case): LINE DICTIONARY, NODE PROPERTIES, LINE PROPERTIES and SOLVER OPTIONS (the last
//! may be absent). Each table starts with a row of column names, which may be followed by a
//! units row in parentheses (skipped: any row starting with `(` is). Blank lines and lines
//! starting with `!` or `--` (other than section headers) are skipped. Words are separated by
//! any white space.
//!
//! The format is told by the LINE DICTIONARY header: `LineType Diam RhoInAir E CB` is the
//! paper's (Masciola et al. 2013, Fig. 4), `LineType Diam MassDenInAir EA CB [CIntDamp Ca Cdn
//! Cdt]` is MAP++'s (OpenFAST). The other three sections are read the same way in both, with
//! MAP++'s extras: `ID`/`Attachment`/`Line` as column names, `depth` in the Z column, and
//! MAP++ solver option words.
//!
//! Nothing is resolved here: `#` entries stay [`Value::Iterated`], `depth` stays
//! [`Height::Depth`], `repeat` stays a list of angles until [`Deck::expand_repeats`].
//! Errors point at a line, column and token ([`DeckError`]); things accepted but ignored
//! come back as [`DeckWarning`]s.

mod dictionary;
mod error;
mod lex;
mod lines;
mod nodes;
mod options;
mod repeat;
mod table;
mod types;

#[cfg(test)]
mod tests;

pub use error::{DeckError, DeckWarning};
pub use types::{
    Deck, DeckFormat, Height, Line, LineType, Material, Node, NodeKind, RawOption, SolverOptions,
    Value,
};

use lex::{is_comment, is_units_row, section_header, Row, Section};
use table::Body;

/// A parsed deck and what was noticed along the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    /// The deck, as written (repeats not expanded).
    pub deck: Deck,
    /// Things accepted but ignored or doubtful, in deck order.
    pub warnings: Vec<DeckWarning>,
}

/// Reads a deck in either format.
pub fn parse(text: &str) -> Result<Parsed, DeckError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut bodies = split_sections(text)?;
    let mut take = |section: Section| {
        let at = bodies.iter().position(|b| b.section == section)?;
        Some(bodies.swap_remove(at))
    };
    let dictionary = require(take(Section::LineDictionary), Section::LineDictionary)?;
    let node_table = require(take(Section::NodeProperties), Section::NodeProperties)?;
    let line_table = require(take(Section::LineProperties), Section::LineProperties)?;
    let solver = take(Section::SolverOptions);

    let mut warnings = Vec::new();
    let (format, line_types) = dictionary::parse(&dictionary)?;
    let options = options::parse(solver.as_ref(), format, &mut warnings)?;
    let nodes = nodes::parse(&node_table, !options.repeat_angles_deg.is_empty())?;
    let lines = lines::parse(&line_table, &line_types, nodes.len(), &mut warnings)?;
    warnings.sort_by_key(|w| (w.line, w.column));

    Ok(Parsed {
        deck: Deck {
            format,
            line_types,
            nodes,
            lines,
            options,
        },
        warnings,
    })
}

/// The section's body, or an error saying the deck lacks it.
fn require(body: Option<Body<'_>>, section: Section) -> Result<Body<'_>, DeckError> {
    body.ok_or_else(|| {
        DeckError::whole(format!(
            "expected a {0} section (a line such as '----- {0} -----')",
            section.title()
        ))
    })
}

/// The sections in deck order, each with its rows; comments and units rows dropped.
fn split_sections(text: &str) -> Result<Vec<Body<'_>>, DeckError> {
    let mut bodies: Vec<Body> = Vec::with_capacity(4);
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        if let Some(section) = section_header(raw) {
            if let Some(earlier) = bodies.iter().find(|b| b.section == section) {
                let first = Row::new(line, raw).tokens.first().map_or(1, |t| t.column);
                return Err(DeckError::at(
                    line,
                    first,
                    section.title(),
                    format!(
                        "expected each section once ({} already started on deck line {})",
                        section.title(),
                        earlier.header_line
                    ),
                ));
            }
            bodies.push(Body {
                section,
                header_line: line,
                rows: Vec::new(),
            });
            continue;
        }
        if is_comment(raw) || is_units_row(raw) {
            continue;
        }
        let row = Row::new(line, raw);
        // Rows belong to the section opened last.
        match bodies.last_mut() {
            Some(body) => body.rows.push(row),
            None => {
                let (column, token) = row.tokens.first().map_or((1, ""), |t| (t.column, t.text));
                return Err(DeckError::at(
                    line,
                    column,
                    token,
                    "expected a section header such as '----- LINE DICTIONARY -----' before \
                     any data",
                ));
            }
        }
    }
    Ok(bodies)
}
