//! Words, numbers and `#` entries, each with its place in the deck.

use super::error::DeckError;
use super::types::{Height, Value};

/// One whitespace-separated word of a deck line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Token<'a> {
    /// The word as written.
    pub text: &'a str,
    /// 1-based deck line.
    pub line: usize,
    /// 1-based character column of the word's first character.
    pub column: usize,
}

impl Token<'_> {
    /// An error about this token.
    pub fn error(&self, message: impl Into<String>) -> DeckError {
        DeckError::at(self.line, self.column, self.text, message)
    }
}

/// One deck line, split into words (any Unicode whitespace separates words).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Row<'a> {
    /// 1-based deck line.
    pub line: usize,
    /// The line as written (without its end-of-line characters).
    pub text: &'a str,
    /// Its words, in order.
    pub tokens: Vec<Token<'a>>,
}

impl<'a> Row<'a> {
    /// Splits `text` (deck line `line`) into words.
    pub fn new(line: usize, text: &'a str) -> Self {
        let mut tokens = Vec::new();
        let mut start: Option<(usize, usize)> = None; // (byte offset, column)
        let mut column = 0;
        for (offset, ch) in text.char_indices() {
            column += 1;
            if ch.is_whitespace() {
                if let Some((s, c)) = start.take() {
                    tokens.push(Token {
                        text: &text[s..offset],
                        line,
                        column: c,
                    });
                }
            } else if start.is_none() {
                start = Some((offset, column));
            }
        }
        if let Some((s, c)) = start {
            tokens.push(Token {
                text: &text[s..],
                line,
                column: c,
            });
        }
        Row { line, text, tokens }
    }

    /// Column just past the last character of the line (where a missing word would go).
    pub fn end_column(&self) -> usize {
        self.text.trim_end().chars().count() + 1
    }
}

/// A finite number, or an error saying what `what` needed.
pub(crate) fn number(token: &Token, what: &str) -> Result<f64, DeckError> {
    match token.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(token.error(format!("expected a finite number for '{what}'"))),
        Err(_) => Err(token.error(format!("expected a number for '{what}'"))),
    }
}

/// A number, `#` (iterated, no guess) or `#number` (iterated with a guess).
pub(crate) fn value(token: &Token, what: &str) -> Result<Value, DeckError> {
    match token.text.strip_prefix('#') {
        None => number(token, what).map(Value::Fixed),
        Some("") => Ok(Value::Iterated { guess: None }),
        Some(rest) => match rest.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Value::Iterated { guess: Some(v) }),
            _ => Err(token.error(format!(
                "expected a number, '#' or '#' followed by a finite number for '{what}'"
            ))),
        },
    }
}

/// A Z entry: a [`value`] or the word `depth` (any case).
pub(crate) fn height(token: &Token, what: &str) -> Result<Height, DeckError> {
    if token.text.eq_ignore_ascii_case("depth") {
        return Ok(Height::Depth);
    }
    value(token, what).map(Height::Value).map_err(|_| {
        token.error(format!(
            "expected a number, '#', '#' followed by a number, or 'depth' for '{what}'"
        ))
    })
}

/// The sections of a deck (BODIES is msqs's extension, optional).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Section {
    LineDictionary,
    NodeProperties,
    LineProperties,
    SolverOptions,
    /// msqs's extension: which Vessel nodes belong to which rigid body.
    Bodies,
}

impl Section {
    /// All sections, in deck order.
    pub const ALL: [Section; 5] = [
        Section::LineDictionary,
        Section::NodeProperties,
        Section::LineProperties,
        Section::SolverOptions,
        Section::Bodies,
    ];

    /// The title as it appears in the header line.
    pub fn title(self) -> &'static str {
        match self {
            Section::LineDictionary => "LINE DICTIONARY",
            Section::NodeProperties => "NODE PROPERTIES",
            Section::LineProperties => "LINE PROPERTIES",
            Section::SolverOptions => "SOLVER OPTIONS",
            Section::Bodies => "BODIES",
        }
    }
}

/// If `text` is a section header (starts with `--` and names exactly one section, in any
/// case, with any spacing and any number of dashes), which one.
pub(crate) fn section_header(text: &str) -> Option<Section> {
    let trimmed = text.trim();
    if !trimmed.starts_with("--") {
        return None;
    }
    // Collapse the words so "SOLVER   OPTIONS" and "SOLVER OPTIONS---" both match.
    let words: Vec<String> = trimmed
        .split(|c: char| c == '-' || c.is_whitespace())
        .filter(|w| !w.is_empty())
        .map(|w| w.to_ascii_uppercase())
        .collect();
    let joined = format!(" {} ", words.join(" "));
    let mut found = Section::ALL
        .iter()
        .copied()
        .filter(|s| joined.contains(&format!(" {} ", s.title())));
    match (found.next(), found.next()) {
        (Some(s), None) => Some(s),
        _ => None,
    }
}

/// True for lines that carry nothing: blank, `!` comments, `--` comments (not headers).
pub(crate) fn is_comment(text: &str) -> bool {
    let trimmed = text.trim();
    trimmed.is_empty() || trimmed.starts_with('!') || trimmed.starts_with("--")
}

/// True for a units row such as `(-) (m) (kg/m^3)`.
pub(crate) fn is_units_row(text: &str) -> bool {
    text.trim_start().starts_with('(')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_count_characters_not_bytes() {
        let row = Row::new(7, "(mˆ3)\t(N)  x");
        let cols: Vec<(&str, usize)> = row.tokens.iter().map(|t| (t.text, t.column)).collect();
        assert_eq!(cols, vec![("(mˆ3)", 1), ("(N)", 7), ("x", 12)]);
        assert!(row.tokens.iter().all(|t| t.line == 7));
    }

    #[test]
    fn values_fixed_iterated_and_guessed() {
        let row = Row::new(1, "400 # #90 #-80 #abc nan inf 1e400 depth DEPTH");
        let t = &row.tokens;
        assert_eq!(value(&t[0], "X"), Ok(Value::Fixed(400.0)));
        assert_eq!(value(&t[1], "X"), Ok(Value::Iterated { guess: None }));
        assert_eq!(value(&t[2], "X"), Ok(Value::Iterated { guess: Some(90.0) }));
        assert_eq!(
            value(&t[3], "X"),
            Ok(Value::Iterated { guess: Some(-80.0) })
        );
        for bad in &t[4..8] {
            assert!(value(bad, "X").is_err(), "{}", bad.text);
        }
        assert_eq!(height(&t[8], "Z"), Ok(Height::Depth));
        assert_eq!(height(&t[9], "Z"), Ok(Height::Depth));
        assert!(value(&t[8], "X").is_err());
    }

    #[test]
    fn section_headers_any_dashes_any_case() {
        assert_eq!(
            section_header("----- LINE DICTIONARY -----"),
            Some(Section::LineDictionary)
        );
        assert_eq!(
            section_header("---------------------- SOLVER OPTIONS-----------"),
            Some(Section::SolverOptions)
        );
        assert_eq!(
            section_header("--node   properties"),
            Some(Section::NodeProperties)
        );
        assert_eq!(section_header("-snes_type LINE PROPERTIES"), None);
        assert_eq!(section_header("------------"), None);
        assert_eq!(
            section_header("-- NODE PROPERTIES and LINE PROPERTIES"),
            None
        );
        assert!(is_comment("   -- a remark"));
        assert!(is_comment("! a remark"));
        assert!(!is_comment("-snes_type tr"));
    }
}
