//! NODE PROPERTIES: `Node Type X Y Z M B FX FY FZ` (MAP++ may say `ID Attachment`).

use super::error::DeckError;
use super::lex::{height, number, value, Row, Token};
use super::table::{check_row_count, exact_columns, expect_id, match_header, Body};
use super::types::{Node, NodeKind};

const HEADER: &str = "Node Type X Y Z M B FX FY FZ";
const COLUMNS: [&[&str]; 10] = [
    &["Node", "ID"],
    &["Type", "Attachment"],
    &["X"],
    &["Y"],
    &["Z"],
    &["M"],
    &["B"],
    &["FX"],
    &["FY"],
    &["FZ"],
];

/// Parses the NODE PROPERTIES section. With `repeating` (SOLVER OPTIONS has `repeat`), each
/// (X, Y) and (FX, FY) pair must be both fixed or both `#`, so that a rotated copy means
/// something.
pub(crate) fn parse(body: &Body, repeating: bool) -> Result<Vec<Node>, DeckError> {
    let (header, rows) = body.split_header(HEADER)?;
    let n = match_header(header, &COLUMNS, HEADER)?;
    if let Some(extra) = header.tokens.get(n) {
        return Err(extra.error(format!(
            "expected the NODE PROPERTIES header '{HEADER}' to end here"
        )));
    }
    check_row_count(rows, super::MAX_NODES, "nodes")?;
    let nodes = rows
        .iter()
        .enumerate()
        .map(|(i, row)| node(row, i + 1, repeating))
        .collect::<Result<Vec<_>, _>>()?;
    if nodes.is_empty() {
        return Err(DeckError::at(
            header.line,
            1,
            "",
            "expected at least one node in NODE PROPERTIES",
        ));
    }
    Ok(nodes)
}

/// `fix`, `connect` or `vessel`, in any case.
fn kind(token: &Token) -> Result<NodeKind, DeckError> {
    let t = token.text;
    if t.eq_ignore_ascii_case("fix") {
        Ok(NodeKind::Fix)
    } else if t.eq_ignore_ascii_case("connect") {
        Ok(NodeKind::Connect)
    } else if t.eq_ignore_ascii_case("vessel") {
        Ok(NodeKind::Vessel)
    } else {
        Err(token.error("expected node type 'fix', 'connect' or 'vessel'"))
    }
}

/// M or B: a plain number (these cannot be iterated).
fn plain(token: &Token, what: &str) -> Result<f64, DeckError> {
    if token.text.starts_with('#') {
        return Err(token.error(format!(
            "expected a number for '{what}' ('{what}' cannot be iterated with '#')"
        )));
    }
    number(token, what)
}

/// One node row; `expected_id` is its 1-based position in the table.
fn node(row: &Row, expected_id: usize, repeating: bool) -> Result<Node, DeckError> {
    let [id, kind_word, x, y, z, m, b, fx, fy, fz] = exact_columns::<10>(row, "NODE PROPERTIES")?;
    let node = Node {
        id: expect_id(id, expected_id, "node")?,
        kind: kind(kind_word)?,
        x: value(x, "X")?,
        y: value(y, "Y")?,
        z: height(z, "Z")?,
        mass: plain(m, "M")?,
        displaced_volume: plain(b, "B")?,
        fx: value(fx, "FX")?,
        fy: value(fy, "FY")?,
        fz: value(fz, "FZ")?,
        line: row.line,
    };
    if repeating {
        let pairs = [
            (node.x, node.y, y, "X", "Y"),
            (node.fx, node.fy, fy, "FX", "FY"),
        ];
        for (a, b, second, a_name, b_name) in pairs {
            if a.is_iterated() != b.is_iterated() {
                return Err(second.error(format!(
                    "expected '{a_name}' and '{b_name}' both fixed or both iterated ('#'), \
                     because SOLVER OPTIONS has 'repeat' and a rotated copy cannot keep one \
                     fixed and one free"
                )));
            }
        }
    }
    Ok(node)
}
