//! LINE PROPERTIES: `Element LineType UnstrLen NodeAnch NodeFair Flags` (MAP++ may say `ID`
//! or `Line` for `Element`).

use super::error::{DeckError, DeckWarning};
use super::lex::{value, Row, Token};
use super::table::{check_row_count, expect_id, leading_columns, match_header, Body};
use super::types::{Line, LineType, Value};

const HEADER: &str = "Element LineType UnstrLen NodeAnch NodeFair Flags";
const COLUMNS: [&[&str]; 5] = [
    &["Element", "ID", "Line"],
    &["LineType"],
    &["UnstrLen"],
    &["NodeAnch"],
    &["NodeFair"],
];

/// Flags known to the paper's MAP and to MAP++ (`set_line_option_flags` in MAP++'s
/// mapinit.c), lower case. They are kept on the element; what they do is the caller's
/// business.
const KNOWN_FLAGS: [&str; 31] = [
    // The paper's MAP (Figs. 4, 5 and 8).
    "plot",
    "x_force",
    "y_force",
    "z_force",
    // MAP++ output flags.
    "gx_pos",
    "gy_pos",
    "gz_pos",
    "gx_a_pos",
    "gy_a_pos",
    "gz_a_pos",
    "gx_force",
    "gy_force",
    "gz_force",
    "gx_a_force",
    "gy_a_force",
    "gz_a_force",
    "h_fair",
    "h_anch",
    "v_fair",
    "v_anch",
    "tension_fair",
    "tension_anch",
    "x_excursion",
    "z_excursion",
    "azimuth",
    "altitude",
    "altitude_anch",
    "line_tension",
    "lay_length",
    // MAP++ model flags.
    "omit_contact",
    "linear_spring",
];

/// MAP++ flags that take one numeric argument and have no effect in msqs (output
/// discretisation, line breakage in time, solver diagnostics).
const ARGUMENT_FLAGS: [&str; 3] = ["seg_size", "damage_time", "diagnostic"];

/// Parses the LINE PROPERTIES section; `node_count` nodes exist.
pub(crate) fn parse(
    body: &Body,
    line_types: &[LineType],
    node_count: usize,
    warnings: &mut Vec<DeckWarning>,
) -> Result<Vec<Line>, DeckError> {
    let (header, rows) = body.split_header(HEADER)?;
    let n = match_header(header, &COLUMNS, HEADER)?;
    for (i, tok) in header.tokens.iter().enumerate().skip(n) {
        if i > n || !tok.text.eq_ignore_ascii_case("Flags") {
            return Err(tok.error(format!(
                "expected the LINE PROPERTIES header '{HEADER}' to end here"
            )));
        }
    }
    check_row_count(rows, super::MAX_LINES, "lines")?;
    let mut lines = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        lines.push(line(row, i + 1, line_types, node_count, warnings)?);
    }
    if lines.is_empty() {
        return Err(DeckError::at(
            header.line,
            1,
            "",
            "expected at least one line in LINE PROPERTIES",
        ));
    }
    Ok(lines)
}

/// The line type named by `token` (exact match; a near miss in case is suggested).
fn line_type_index(token: &Token, line_types: &[LineType]) -> Result<usize, DeckError> {
    if let Some(i) = line_types.iter().position(|t| t.name == token.text) {
        return Ok(i);
    }
    let names: Vec<String> = line_types.iter().map(|t| format!("'{}'", t.name)).collect();
    let hint = match line_types
        .iter()
        .find(|t| t.name.eq_ignore_ascii_case(token.text))
    {
        Some(t) => format!(" (names are case-sensitive: did you mean '{}'?)", t.name),
        None => String::new(),
    };
    Err(token.error(format!(
        "expected a line type from LINE DICTIONARY ({}){hint}",
        names.join(", ")
    )))
}

/// A node number in 1..=node_count, as a 0-based index.
fn node_index(token: &Token, node_count: usize, what: &str) -> Result<usize, DeckError> {
    match token.text.parse::<usize>() {
        Ok(id) if (1..=node_count).contains(&id) => Ok(id - 1),
        _ => Err(token.error(format!(
            "expected a node number from 1 to {node_count} for '{what}'"
        ))),
    }
}

/// The unstretched length: positive, or `#` with an optional positive guess.
fn length(token: &Token) -> Result<Value, DeckError> {
    let v = value(token, "UnstrLen")?;
    match v.number() {
        Some(l) if l <= 0.0 => Err(token.error("expected a positive length for 'UnstrLen' [m]")),
        _ => Ok(v),
    }
}

/// One line row; `expected_id` is its 1-based position in the table.
fn line(
    row: &Row,
    expected_id: usize,
    line_types: &[LineType],
    node_count: usize,
    warnings: &mut Vec<DeckWarning>,
) -> Result<Line, DeckError> {
    let ([id, type_name, len, anch, fair], rest) = leading_columns::<5>(row, "LINE PROPERTIES")?;
    let id = expect_id(id, expected_id, "line")?;
    let line_type = line_type_index(type_name, line_types)?;
    let unstretched_length = length(len)?;
    let anchor = node_index(anch, node_count, "NodeAnch")?;
    let fairlead = node_index(fair, node_count, "NodeFair")?;
    if anchor == fairlead {
        return Err(fair.error(format!(
            "expected a fairlead node other than the anchor node {} (a line cannot join a \
             node to itself)",
            anchor + 1
        )));
    }
    Ok(Line {
        id,
        line_type,
        unstretched_length,
        anchor,
        fairlead,
        flags: flags(rest, warnings),
        line: row.line,
    })
}

/// The flag words, lower-cased; unknown words are kept and warned about.
fn flags(tokens: &[Token], warnings: &mut Vec<DeckWarning>) -> Vec<String> {
    let mut out = Vec::new();
    let mut words = tokens.iter().peekable();
    while let Some(tok) = words.next() {
        let word = tok.text.to_ascii_lowercase();
        if ARGUMENT_FLAGS.contains(&word.as_str()) {
            // MAP++ reads the next word as this flag's number.
            match words.peek() {
                Some(arg) if arg.text.parse::<f64>().is_ok() => {
                    words.next();
                }
                _ => warnings.push(DeckWarning::at(
                    tok.line,
                    tok.column,
                    format!("flag '{}' expects a number after it", tok.text),
                )),
            }
            warnings.push(DeckWarning::at(
                tok.line,
                tok.column,
                format!("flag '{}' has no effect in msqs (MAP++-specific)", tok.text),
            ));
        } else if !KNOWN_FLAGS.contains(&word.as_str()) {
            warnings.push(DeckWarning::at(
                tok.line,
                tok.column,
                format!(
                    "unknown flag '{}' (kept, but msqs does not know it)",
                    tok.text
                ),
            ));
        }
        out.push(word);
    }
    out
}
