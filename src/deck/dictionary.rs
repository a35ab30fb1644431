//! LINE DICTIONARY: line types, and the deck's format (told by the header).

use super::error::DeckError;
use super::lex::{number, Row, Token};
use super::table::{leading_columns, match_header, Body};
use super::types::{DeckFormat, LineType, Material};

const PAPER_HEADER: &str = "LineType Diam RhoInAir E CB";
const MAPPP_HEADER: &str = "LineType Diam MassDenInAir EA CB [CIntDamp Ca Cdn Cdt]";
/// MAP++'s optional trailing columns, in order (unused by MAP++ and by msqs).
const MAPPP_EXTRA: [&str; 4] = ["CIntDamp", "Ca", "Cdn", "Cdt"];

/// Parses the LINE DICTIONARY section.
pub(crate) fn parse(body: &Body) -> Result<(DeckFormat, Vec<LineType>), DeckError> {
    let either = format!("{PAPER_HEADER}' or '{MAPPP_HEADER}");
    let (header, rows) = body.split_header(&either)?;
    let (format, columns) = header_format(header)?;

    let mut types: Vec<LineType> = Vec::with_capacity(rows.len());
    for row in rows {
        let t = line_type(row, format, columns)?;
        if let Some(first) = types.iter().find(|o| o.name == t.name) {
            return Err(DeckError::at(
                row.line,
                row.tokens.first().map_or(1, |tok| tok.column),
                &t.name,
                format!(
                    "expected a new line type name ('{}' is already defined on deck line {})",
                    first.name, first.line
                ),
            ));
        }
        types.push(t);
    }
    if types.is_empty() {
        return Err(DeckError::at(
            header.line,
            1,
            "",
            "expected at least one line type in LINE DICTIONARY",
        ));
    }
    Ok((format, types))
}

/// The format and the number of columns, from the header row.
fn header_format(header: &Row) -> Result<(DeckFormat, usize), DeckError> {
    match_header(header, &[&["LineType"], &["Diam"]], PAPER_HEADER)?;
    let third = header.tokens.get(2).map(|t| t.text.to_ascii_lowercase());
    match third.as_deref() {
        Some("rhoinair") => {
            let n = match_header(
                header,
                &[&["LineType"], &["Diam"], &["RhoInAir"], &["E"], &["CB"]],
                PAPER_HEADER,
            )?;
            if let Some(extra) = header.tokens.get(n) {
                return Err(extra.error(format!(
                    "expected the paper's LINE DICTIONARY header '{PAPER_HEADER}' to end here"
                )));
            }
            Ok((DeckFormat::Paper, n))
        }
        Some("massdeninair") => {
            let n = match_header(
                header,
                &[
                    &["LineType"],
                    &["Diam"],
                    &["MassDenInAir"],
                    &["EA"],
                    &["CB"],
                ],
                MAPPP_HEADER,
            )?;
            for (i, tok) in header.tokens.iter().enumerate().skip(n) {
                match MAPPP_EXTRA.get(i - n) {
                    Some(name) if tok.text.eq_ignore_ascii_case(name) => {}
                    Some(name) => {
                        return Err(tok.error(format!(
                            "expected column '{name}' (or the end of the header) in \
                             '{MAPPP_HEADER}'"
                        )))
                    }
                    None => {
                        return Err(tok.error(format!(
                            "expected the MAP++ LINE DICTIONARY header '{MAPPP_HEADER}' to end \
                             here"
                        )))
                    }
                }
            }
            Ok((DeckFormat::MapPlusPlus, header.tokens.len()))
        }
        _ => {
            let (line, column, token) = match header.tokens.get(2) {
                Some(t) => (t.line, t.column, t.text),
                None => (header.line, header.end_column(), ""),
            };
            Err(DeckError::at(
                line,
                column,
                token,
                "expected column 'RhoInAir' (paper format) or 'MassDenInAir' (MAP++ format) \
                 as the third LINE DICTIONARY column",
            ))
        }
    }
}

/// A number that must be >= 0 (or > 0 when `strictly`).
fn non_negative(token: &Token, what: &str, strictly: bool) -> Result<f64, DeckError> {
    let v = number(token, what)?;
    if v < 0.0 || (strictly && v == 0.0) {
        let bound = if strictly {
            "positive"
        } else {
            "zero or positive"
        };
        return Err(token.error(format!("expected a {bound} number for '{what}'")));
    }
    Ok(v)
}

/// One line type row; the header has `columns` columns (5 to 9).
fn line_type(row: &Row, format: DeckFormat, columns: usize) -> Result<LineType, DeckError> {
    let what = "LINE DICTIONARY";
    let ([name, diam, mass, stiffness, cb], extra) = leading_columns::<5>(row, what)?;
    if extra.len() != columns.saturating_sub(5) {
        let at = extra.get(columns.saturating_sub(5));
        let message = format!(
            "expected {columns} columns in this {what} row, found {}",
            row.tokens.len()
        );
        return Err(match at {
            Some(tok) => tok.error(format!("{message}; this word is extra")),
            None => DeckError::at(row.line, row.end_column(), "", message),
        });
    }
    if name.text.starts_with('#') {
        return Err(name.error("expected a line type name (not starting with '#')"));
    }
    // Paper: EA = E·A, so a zero diameter would make the line infinitely soft.
    let diameter = non_negative(diam, "Diam", format == DeckFormat::Paper)?;
    let material = match format {
        DeckFormat::Paper => Material::Paper {
            density_in_air: non_negative(mass, "RhoInAir", false)?,
            youngs_modulus: non_negative(stiffness, "E", true)?,
        },
        DeckFormat::MapPlusPlus => Material::MapPlusPlus {
            mass_per_length_in_air: non_negative(mass, "MassDenInAir", false)?,
            axial_stiffness: non_negative(stiffness, "EA", true)?,
        },
    };
    let seabed_friction = non_negative(cb, "CB", false)?;
    // MAP++ reads but never uses these; the OC3 deck has Cdn = -1, so any finite number goes.
    let mut optional = [None; 4];
    for ((slot, tok), what) in optional.iter_mut().zip(extra).zip(MAPPP_EXTRA) {
        *slot = Some(number(tok, what)?);
    }
    let [internal_damping, added_mass_coefficient, normal_drag, tangential_drag] = optional;
    Ok(LineType {
        name: name.text.to_string(),
        diameter,
        material,
        seabed_friction,
        internal_damping,
        added_mass_coefficient,
        normal_drag,
        tangential_drag,
        line: row.line,
    })
}
