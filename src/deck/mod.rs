//! Input decks (the paper's format and MAP++'s format) -> `Deck`.
//!
//! A deck has four sections, each opened by a line of dashes naming it (any number of dashes,
//! any case): LINE DICTIONARY, NODE PROPERTIES, LINE PROPERTIES and SOLVER OPTIONS (the last
//! may be absent). Each table starts with a row of column names, which may be followed by a
//! units row in parentheses (skipped: any row starting with `(` is). Blank lines and lines
//! starting with `!` or `--` (other than section headers) are skipped. Words are separated by
//! any white space.
//!
//! msqs adds an optional fifth section, BODIES (`Body X Y Z Nodes`): which Vessel nodes move
//! together as which rigid body, about which reference point (see `bodies.rs`).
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

mod bodies;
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
    BodyId, BodyRow, Deck, DeckFormat, Height, Line, LineType, Material, Node, NodeKind, RawOption,
    SolverOptions, Value,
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

/// At most this many nodes, and at most this many lines, in a deck with its `repeat` copies
/// expanded. Real mooring systems have tens to a few thousand (a chain of 1000 segments is
/// the largest benchmark); the cap leaves a hundredfold margin while bounding what a deck can
/// cost: a system of 100,000 nodes takes a few hundred MB to build, solve and package as an
/// FMU, where 2 million nodes took 931 MB to check and 6.9 GB to package.
pub const MAX_NODES: usize = 100_000;
/// At most this many lines (elements); see [`MAX_NODES`].
pub const MAX_LINES: usize = 100_000;
/// At most this many `repeat` angles (copies of the pattern) in all. Real patterns have a
/// handful (OpenFAST's decks: 2); 1000 is one copy every 0.36 degrees.
pub const MAX_REPEAT_COPIES: usize = 1_000;

/// Reads a deck from its bytes: [`parse`], after checking that they are UTF-8 (an error
/// points at the line and column of the first byte that is not).
pub fn parse_bytes(bytes: &[u8]) -> Result<Parsed, DeckError> {
    parse(utf8(bytes)?)
}

/// The bytes as text, or an error at the line and (character) column of the first byte
/// that is not UTF-8.
pub fn utf8(bytes: &[u8]) -> Result<&str, DeckError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let valid = &bytes[..e.valid_up_to()];
        let line_start = valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
        // The valid prefix is UTF-8, so its characters can be counted.
        let column = std::str::from_utf8(&valid[line_start..]).map_or(0, |t| t.chars().count()) + 1;
        let bad = &bytes[e.valid_up_to()..];
        let shown: Vec<String> = bad
            .iter()
            .take(e.error_len().unwrap_or(bad.len()).min(4))
            .map(|b| format!("\\x{b:02x}"))
            .collect();
        DeckError::at(
            line,
            column,
            "",
            format!(
                "expected UTF-8 text (or ASCII), found the byte(s) {}; save the deck as UTF-8",
                shown.join("")
            ),
        )
    })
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
    let body_table = take(Section::Bodies);

    let mut warnings = Vec::new();
    let (format, line_types) = dictionary::parse(&dictionary)?;
    let options = options::parse(solver.as_ref(), format, &mut warnings)?;
    let nodes = nodes::parse(&node_table, !options.repeat_angles_deg.is_empty())?;
    let lines = lines::parse(&line_table, &line_types, nodes.len(), &mut warnings)?;
    check_expanded_size(solver.as_ref(), &options, nodes.len(), lines.len())?;
    let bodies = match &body_table {
        Some(table) => bodies::parse(table, &nodes)?,
        None => Vec::new(),
    };
    warnings.sort_by_key(|w| (w.line, w.column));

    Ok(Parsed {
        deck: Deck {
            format,
            line_types,
            nodes,
            lines,
            options,
            bodies,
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

/// The error if the deck's `repeat` copies would make more than [`MAX_NODES`] nodes or
/// [`MAX_LINES`] lines, at the (last) `repeat` option: checked before anything is copied.
fn check_expanded_size(
    solver: Option<&Body<'_>>,
    options: &SolverOptions,
    nodes: usize,
    lines: usize,
) -> Result<(), DeckError> {
    let copies = options.repeat_angles_deg.len();
    if copies == 0 {
        return Ok(());
    }
    let factor = copies + 1;
    let (what, count, cap) = if nodes.saturating_mul(factor) > MAX_NODES {
        ("nodes", nodes.saturating_mul(factor), MAX_NODES)
    } else if lines.saturating_mul(factor) > MAX_LINES {
        ("lines", lines.saturating_mul(factor), MAX_LINES)
    } else {
        return Ok(());
    };
    let token = solver
        .into_iter()
        .flat_map(|b| b.rows.iter())
        .filter_map(|r| r.tokens.first())
        .rfind(|t| t.text.eq_ignore_ascii_case("repeat"));
    let message = format!(
        "expected at most {cap} {what} with the repeat copies: {copies} angles make {factor} \
         copies of the {} {what}, {count} in all",
        if what == "nodes" { nodes } else { lines }
    );
    Err(match token {
        Some(t) => t.error(message),
        None => DeckError::whole(message),
    })
}
