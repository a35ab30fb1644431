//! BODIES (msqs's extension, both formats): `Body X Y Z Nodes`, one row per rigid body: its id
//! (a positive number or a name), its reference point at zero pose [m] and the numbers of its
//! Vessel nodes (the rest of the row). Every Vessel node belongs to exactly one body.

use super::error::DeckError;
use super::lex::{number, Row};
use super::table::{check_row_count, leading_columns, match_header, Body};
use super::types::{BodyId, BodyRow, Node, NodeKind};

const HEADER: &str = "Body X Y Z Nodes";
const COLUMNS: [&[&str]; 5] = [&["Body", "ID"], &["X"], &["Y"], &["Z"], &["Nodes", "Node"]];

/// Parses the BODIES section against the deck's nodes (before `repeat` copies).
pub(crate) fn parse(body: &Body, nodes: &[Node]) -> Result<Vec<BodyRow>, DeckError> {
    let (header, rows) = body.split_header(HEADER)?;
    let n = match_header(header, &COLUMNS, HEADER)?;
    if let Some(extra) = header.tokens.get(n) {
        return Err(extra.error(format!("expected the BODIES header '{HEADER}' to end here")));
    }
    check_row_count(rows, super::MAX_NODES, "bodies")?;
    let mut owner: Vec<Option<usize>> = vec![None; nodes.len()];
    let mut bodies: Vec<BodyRow> = Vec::with_capacity(rows.len());
    for row in rows {
        let body = body_row(row, nodes)?;
        if let Some(earlier) = bodies.iter().find(|b| b.id == body.id) {
            return Err(row.tokens[0].error(format!(
                "expected each body id once (body {} is already on deck line {})",
                body.id, earlier.line
            )));
        }
        for (k, &node) in body.nodes.iter().enumerate() {
            if let Some(other) = owner[node] {
                let token = &row.tokens[4 + k];
                return Err(token.error(format!(
                    "expected each Vessel node in one body; node {} is already in body {} \
                     (deck line {})",
                    node + 1,
                    bodies.get(other).map_or(body.id.clone(), |b| b.id.clone()),
                    bodies.get(other).map_or(row.line, |b| b.line)
                )));
            }
            owner[node] = Some(bodies.len());
        }
        bodies.push(body);
    }
    if bodies.is_empty() {
        return Err(DeckError::at(
            header.line,
            1,
            "",
            "expected at least one body in BODIES (or leave the section out: then all Vessel \
             nodes are one body)",
        ));
    }
    if let Some(node) = nodes
        .iter()
        .zip(&owner)
        .find(|(n, o)| n.kind == NodeKind::Vessel && o.is_none())
        .map(|(n, _)| n)
    {
        return Err(DeckError::at(
            node.line,
            1,
            "",
            format!(
                "Vessel node {} belongs to no body: list it in a row of BODIES",
                node.id
            ),
        ));
    }
    Ok(bodies)
}

fn body_row(row: &Row, nodes: &[Node]) -> Result<BodyRow, DeckError> {
    let ([id, x, y, z], rest) = leading_columns::<4>(row, "BODIES")?;
    let id_value = BodyId::parse(id.text).ok_or_else(|| {
        id.error(
            "expected a body id: a positive number or a name of letters, digits and '_' \
             starting with a letter or '_'",
        )
    })?;
    let reference = [number(x, "X")?, number(y, "Y")?, number(z, "Z")?];
    if rest.is_empty() {
        return Err(DeckError::at(
            row.line,
            row.end_column(),
            "",
            format!(
                "expected the numbers of body {id_value}'s Vessel nodes after its reference \
                 point; a body needs at least one node"
            ),
        ));
    }
    let mut members: Vec<usize> = Vec::with_capacity(rest.len());
    for token in rest {
        let node = match token.text.parse::<usize>() {
            Ok(k) if (1..=nodes.len()).contains(&k) => k - 1,
            _ => {
                return Err(token.error(format!(
                    "expected a node number from 1 to {} (the deck's nodes)",
                    nodes.len()
                )))
            }
        };
        if nodes[node].kind != NodeKind::Vessel {
            return Err(token.error(format!(
                "expected a Vessel node; node {} is a {:?} node (only Vessel nodes move \
                 with a body)",
                node + 1,
                nodes[node].kind
            )));
        }
        if members.contains(&node) {
            return Err(token.error(format!(
                "expected each node once; node {} is already in body {id_value}",
                node + 1
            )));
        }
        members.push(node);
    }
    Ok(BodyRow {
        id: id_value,
        reference,
        nodes: members,
        line: row.line,
    })
}
