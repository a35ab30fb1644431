//! What the three tables share: a section's rows, the column-header row, the column count.

use super::error::DeckError;
use super::lex::{Row, Section, Token};

/// The rows of one section, comments and units rows already removed.
#[derive(Debug, Clone)]
pub(crate) struct Body<'a> {
    pub section: Section,
    /// 1-based deck line of the section's header line (`---- NODE PROPERTIES ----`).
    pub header_line: usize,
    pub rows: Vec<Row<'a>>,
}

impl<'a> Body<'a> {
    /// The column-header row (the first row) and the data rows after it.
    pub fn split_header(&self, expected: &str) -> Result<(&Row<'a>, &[Row<'a>]), DeckError> {
        match self.rows.split_first() {
            Some((first, rest)) => Ok((first, rest)),
            None => Err(DeckError::at(
                self.header_line,
                1,
                "",
                format!(
                    "expected the column header '{expected}' after the {} header",
                    self.section.title()
                ),
            )),
        }
    }
}

/// Checks that `header` names `columns` in order (each column may have several accepted
/// names, compared case-insensitively). Extra header words are left to the caller: the
/// returned count is how many were matched (always `columns.len()`).
pub(crate) fn match_header(
    header: &Row,
    columns: &[&[&str]],
    expected: &str,
) -> Result<usize, DeckError> {
    for (i, names) in columns.iter().enumerate() {
        let wanted = names
            .iter()
            .map(|n| format!("'{n}'"))
            .collect::<Vec<_>>()
            .join(" or ");
        match header.tokens.get(i) {
            Some(tok) if names.iter().any(|n| tok.text.eq_ignore_ascii_case(n)) => {}
            Some(tok) if i == 0 && tok.text.parse::<f64>().is_ok() => {
                return Err(tok.error(format!(
                    "expected the column header '{expected}' before the first data row"
                )))
            }
            Some(tok) => {
                return Err(tok.error(format!(
                    "expected column {wanted} in the column header '{expected}'"
                )))
            }
            None => {
                return Err(DeckError::at(
                    header.line,
                    header.end_column(),
                    "",
                    format!("missing column {wanted} in the column header '{expected}'"),
                ))
            }
        }
    }
    Ok(columns.len())
}

/// The row's words when it has exactly `N`.
pub(crate) fn exact_columns<'r, 'a, const N: usize>(
    row: &'r Row<'a>,
    what: &str,
) -> Result<&'r [Token<'a>; N], DeckError> {
    let (head, rest) = leading_columns::<N>(row, what)?;
    match rest.first() {
        None => Ok(head),
        Some(extra) => Err(extra.error(format!(
            "expected {N} columns in this {what} row, found {}; this word is extra",
            row.tokens.len()
        ))),
    }
}

/// The row's first `N` words and the rest, when it has at least `N`.
pub(crate) fn leading_columns<'r, 'a, const N: usize>(
    row: &'r Row<'a>,
    what: &str,
) -> Result<(&'r [Token<'a>; N], &'r [Token<'a>]), DeckError> {
    row.tokens.split_first_chunk::<N>().ok_or_else(|| {
        DeckError::at(
            row.line,
            row.end_column(),
            "",
            format!(
                "expected {N} columns in this {what} row, found {}",
                row.tokens.len()
            ),
        )
    })
}

/// The row's id column must read `expected` (ids are 1, 2, 3, ... in order).
pub(crate) fn expect_id(token: &Token, expected: usize, what: &str) -> Result<usize, DeckError> {
    match token.text.parse::<usize>() {
        Ok(id) if id == expected => Ok(id),
        _ => Err(token.error(format!(
            "expected {what} number {expected} ({what} numbers must be 1, 2, 3, ... in order)"
        ))),
    }
}

/// The error if a table has more than `cap` data rows, at the first row past the cap.
pub(crate) fn check_row_count(rows: &[Row], cap: usize, what: &str) -> Result<(), DeckError> {
    match rows.get(cap) {
        None => Ok(()),
        Some(row) => {
            let (column, token) = row.tokens.first().map_or((1, ""), |t| (t.column, t.text));
            Err(DeckError::at(
                row.line,
                column,
                token,
                format!("expected at most {cap} {what}, found {}", rows.len()),
            ))
        }
    }
}
