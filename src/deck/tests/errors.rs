//! Malformed decks: each class of mistake, and where it is reported.

use super::decks::{FIG4, OC3};
use crate::deck::{parse, DeckError, Parsed};

/// `text` with deck line `n` (1-based) replaced by `new`.
fn with_line(text: &str, n: usize, new: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == n { new } else { l })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `text` without deck lines `from..=to`.
fn without_lines(text: &str, from: usize, to: usize) -> String {
    text.lines()
        .enumerate()
        .filter(|(i, _)| !(from..=to).contains(&(i + 1)))
        .map(|(_, l)| l)
        .collect::<Vec<_>>()
        .join("\n")
}

fn err(text: &str) -> DeckError {
    match parse(text) {
        Ok(p) => panic!("expected an error, parsed {} nodes", p.deck.nodes.len()),
        Err(e) => e,
    }
}

fn ok(text: &str) -> Parsed {
    match parse(text) {
        Ok(p) => p,
        Err(e) => panic!("expected success: {e}"),
    }
}

/// (line, column, token) of an error, and a word its message must contain.
fn check(e: &DeckError, line: usize, column: usize, token: &str, says: &str) {
    assert_eq!(
        (e.line, e.column, e.token.as_str()),
        (line, column, token),
        "{e}"
    );
    assert!(e.message.contains(says), "'{says}' not in: {e}");
}

#[test]
fn display_names_line_column_expected_and_found() {
    let e = err(&with_line(FIG4, 9, "1 Fix abc 0 -350 0 0 # # #"));
    assert_eq!(
        e.to_string(),
        "deck line 9, column 7: expected a number for 'X', found 'abc'"
    );
}

#[test]
fn missing_sections() {
    let e = err(&without_lines(FIG4, 13, 18));
    check(&e, 0, 0, "", "LINE PROPERTIES");
    assert!(e
        .to_string()
        .starts_with("deck: expected a LINE PROPERTIES section"));
    check(
        &err(&without_lines(FIG4, 1, 5)),
        0,
        0,
        "",
        "LINE DICTIONARY",
    );
    check(&err(""), 0, 0, "", "LINE DICTIONARY");
    // SOLVER OPTIONS may be left out.
    let p = ok(&without_lines(FIG4, 19, 40));
    assert!(p.deck.options.raw.is_empty() && p.warnings.is_empty());
}

#[test]
fn data_before_the_first_section_or_a_section_twice() {
    let e = err(&format!("MAP input\n{FIG4}"));
    check(&e, 1, 1, "MAP", "section header");
    let e = err(&with_line(FIG4, 13, "  --- node properties ---"));
    check(&e, 13, 3, "NODE PROPERTIES", "deck line 6");
}

#[test]
fn missing_or_wrong_header_columns() {
    let e = err(&with_line(FIG4, 7, "Node Type X Y Z M B FX FY"));
    check(&e, 7, 26, "", "missing column 'FZ'");
    let e = err(&with_line(FIG4, 7, "Node Kind X Y Z M B FX FY FZ"));
    check(&e, 7, 6, "Kind", "'Type' or 'Attachment'");
    let e = err(&with_line(FIG4, 7, "Node Type X Y Z M B FX FY FZ Extra"));
    check(&e, 7, 30, "Extra", "end here");
    let e = err(&with_line(FIG4, 2, "LineType Diam Rho E CB"));
    check(&e, 2, 15, "Rho", "'MassDenInAir'");
    let e = err(&with_line(FIG4, 2, "LineType Diam RhoInAir EA CB"));
    check(&e, 2, 24, "EA", "'E'");
    let e = err(&with_line(
        FIG4,
        14,
        "Element LineType UnstrLen NodeAnch Flags",
    ));
    check(&e, 14, 36, "Flags", "'NodeFair'");
    // The header row itself is missing: the first data row is taken for it.
    let e = err(&without_lines(FIG4, 7, 7));
    check(&e, 8, 1, "1", "before the first data row");
    // Column names in any case; Flags may be left out.
    let p = ok(&with_line(
        &with_line(FIG4, 7, "NODE TYPE x y z m b fx fy fz"),
        14,
        "id linetype unstrlen nodeanch nodefair",
    ));
    assert_eq!(p.deck.nodes.len(), 4);
}

#[test]
fn wrong_column_count_in_a_row() {
    let e = err(&with_line(FIG4, 9, "1 Fix 400 0 -350 0 0 # #"));
    check(&e, 9, 25, "", "expected 10 columns");
    let e = err(&with_line(FIG4, 9, "1 Fix 400 0 -350 0 0 # # # 7"));
    check(&e, 9, 28, "7", "extra");
    // "# 90" with a space is two words, not an iterated 90.
    let e = err(&with_line(FIG4, 10, "2 Connect # 90 #0 #-80 0 0 0 0 0"));
    check(&e, 10, 32, "0", "extra");
    let e = err(&with_line(FIG4, 4, "steel 0.25 6500 200E9"));
    check(&e, 4, 22, "", "expected 5 columns");
    let e = err(&with_line(FIG4, 16, "1 steel 450 1"));
    check(&e, 16, 14, "", "expected 5 columns");
}

#[test]
fn non_numeric_and_non_finite_numbers() {
    let e = err(&with_line(FIG4, 10, "2 Connect #9o #0 #-80 0 0 0 0 0"));
    check(&e, 10, 11, "#9o", "'#' followed by a finite number for 'X'");
    let e = err(&with_line(FIG4, 9, "1 Fix 400 0 -350 0 nan # # #"));
    check(&e, 9, 20, "nan", "finite number for 'B'");
    let e = err(&with_line(FIG4, 9, "1 Fix 400 0 -350 # 0 # # #"));
    check(&e, 9, 18, "#", "cannot be iterated");
    let e = err(&with_line(FIG4, 4, "steel 0.25 inf 200E9 1.0"));
    check(&e, 4, 12, "inf", "finite number for 'RhoInAir'");
    let e = err(&with_line(FIG4, 11, "3 Vessel 20 20 -10 0 0 # # #1e999"));
    check(&e, 11, 28, "#1e999", "'FZ'");
    let e = err(&with_line(FIG4, 9, "1 Fix 400 0 deep 0 0 # # #"));
    check(&e, 9, 13, "deep", "'depth'");
}

#[test]
fn negative_material_properties() {
    let e = err(&with_line(FIG4, 4, "steel -0.25 6500 200E9 1.0"));
    check(&e, 4, 7, "-0.25", "positive number for 'Diam'");
    let e = err(&with_line(FIG4, 5, "nylon 0.30 -1400 14E9 1.0"));
    check(&e, 5, 12, "-1400", "'RhoInAir'");
    let e = err(&with_line(FIG4, 5, "nylon 0.30 1400 0 1.0"));
    check(&e, 5, 17, "0", "positive number for 'E'");
    let e = err(&with_line(
        OC3,
        4,
        "Material 0.09 -77.7066 384.243E6 0.001 1.0E8 0.6 -1.0 0.05",
    ));
    check(&e, 4, 15, "-77.7066", "'MassDenInAir'");
    let e = err(&with_line(
        OC3,
        4,
        "Material 0.09 77.7066 -384.243E6 0.001 1.0E8 0.6 -1.0 0.05",
    ));
    check(&e, 4, 23, "-384.243E6", "positive number for 'EA'");
    let e = err(&with_line(FIG4, 4, "steel 0.25 6500 200E9 -1"));
    check(&e, 4, 23, "-1", "'CB'");
}

#[test]
fn duplicated_line_type_names() {
    let e = err(&with_line(FIG4, 5, "steel 0.30 1400 14E9 1.0"));
    check(&e, 5, 1, "steel", "deck line 4");
}

#[test]
fn bad_references() {
    let e = err(&with_line(FIG4, 17, "2 nylon #90 2 2 plot"));
    check(&e, 17, 15, "2", "to itself");
    let e = err(&with_line(FIG4, 17, "2 nylon #90 2 5 plot"));
    check(&e, 17, 15, "5", "from 1 to 4 for 'NodeFair'");
    let e = err(&with_line(FIG4, 17, "2 nylon #90 0 3 plot"));
    check(&e, 17, 13, "0", "'NodeAnch'");
    let e = err(&with_line(FIG4, 17, "2 kevlar #90 2 3 plot"));
    check(&e, 17, 3, "kevlar", "'steel', 'nylon'");
    let e = err(&with_line(FIG4, 17, "2 Nylon #90 2 3 plot"));
    check(&e, 17, 3, "Nylon", "did you mean 'nylon'");
    let e = err(&with_line(FIG4, 17, "2 nylon -90 2 3 plot"));
    check(&e, 17, 9, "-90", "positive length");
}

#[test]
fn ids_must_count_up_from_one() {
    let e = err(&with_line(FIG4, 10, "3 Connect #90 #0 #-80 0 0 0 0 0"));
    check(&e, 10, 1, "3", "node number 2");
    let e = err(&with_line(FIG4, 18, "2 nylon #90 2 4 plot"));
    check(&e, 18, 1, "2", "line number 3");
    let e = err(&with_line(FIG4, 9, "1.0 Fix 400 0 -350 0 0 # # #"));
    check(&e, 9, 1, "1.0", "node number 1");
}

#[test]
fn unknown_node_type_is_named() {
    let e = err(&with_line(FIG4, 9, "1 Anchor 400 0 -350 0 0 # # #"));
    check(&e, 9, 3, "Anchor", "'fix', 'connect' or 'vessel'");
}

#[test]
fn empty_tables() {
    let e = err(&without_lines(FIG4, 9, 12));
    check(&e, 7, 1, "", "at least one node");
}

#[test]
fn unknown_words_are_warnings_with_place() {
    let text = with_line(FIG4, 16, "1 steel 450 1 2 plot Wiggle");
    let text = with_line(&text, 22, "frobnicate 3");
    let p = ok(&text);
    let places: Vec<(usize, usize, &str)> = p
        .warnings
        .iter()
        .map(|w| (w.line, w.column, w.message.as_str()))
        .collect();
    assert_eq!(places[0].0, 16);
    assert_eq!(places[0].1, 22);
    assert!(places[0].2.contains("unknown flag 'Wiggle'"));
    assert!(p.deck.lines[0].has_flag("wiggle"));
    let unknown = p
        .warnings
        .iter()
        .find(|w| w.message.contains("frobnicate"))
        .map(|w| (w.line, w.column));
    assert_eq!(unknown, Some((22, 1)));
    assert_eq!(
        p.warnings[0].to_string(),
        "deck line 16, column 22: warning: unknown flag 'Wiggle' (kept, but msqs does not know it)"
    );
    // MAP++ flags with a number after them: the number is consumed, the flag warned about.
    let p = ok(&with_line(
        OC3,
        13,
        "1 Material 902.2 1 2 seg_size 10 omit_contact",
    ));
    assert_eq!(p.deck.lines[0].flags, vec!["seg_size", "omit_contact"]);
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
}

#[test]
fn map_plus_plus_options() {
    let opts = "outer_tol 1e-5\nOUTER_MAX_its 200\ninner_ftol 1e-7\ninner_gtol 1e-8\n\
                inner_xtol 1e-9\ninner_max_its 50\n repeat 120\npg_cooked 10000 1\nref_position 0 0 0";
    let text = format!("{}\n{opts}", without_lines(OC3, 17, 17));
    let p = ok(&text);
    let o = &p.deck.options;
    assert_eq!(o.outer_tolerance, Some(1e-5));
    assert_eq!(o.outer_max_iterations, Some(200));
    assert_eq!(o.inner_function_tolerance, Some(1e-7));
    assert_eq!(o.inner_gradient_tolerance, Some(1e-8));
    assert_eq!(o.inner_step_tolerance, Some(1e-9));
    assert_eq!(o.inner_max_iterations, Some(50));
    // " repeat 120" starts with a space: a comment to MAP++, so ignored here too (warned).
    assert!(o.repeat_angles_deg.is_empty());
    let said: Vec<(usize, &str)> = p
        .warnings
        .iter()
        .map(|w| (w.line, w.message.as_str()))
        .collect();
    assert_eq!(said.len(), 3, "{said:?}");
    assert_eq!(said[0].0, 23);
    assert!(said[0].1.contains("comment"));
    assert!(said[1].1.contains("'pg_cooked' is a MAP++ solver setting"));
    assert!(said[2].1.contains("ref_position"));
    assert_eq!(o.raw.len(), 8);
}

#[test]
fn bad_option_values() {
    let e = err(&with_line(FIG4, 22, "-snes_max_it 12.5"));
    check(&e, 22, 14, "12.5", "whole number");
    let e = err(&with_line(FIG4, 25, "-snes_atol"));
    check(&e, 25, 11, "", "expected a value");
    let e = err(&with_line(FIG4, 25, "-snes_atol 1e-6 1e-7"));
    check(&e, 25, 17, "1e-7", "extra");
    let e = err(&with_line(FIG4, 25, "-snes_atol -1"));
    check(&e, 25, 12, "-1", "zero or more");
    let e = err(&with_line(OC3, 17, "repeat 240 x"));
    check(&e, 17, 12, "x", "repeat angle");
    let e = err(&with_line(OC3, 17, "repeat"));
    check(&e, 17, 7, "", "one or more angles");
    let p = ok(&with_line(FIG4, 21, "-snes_max_it 7"));
    assert_eq!(p.deck.options.outer_max_iterations, Some(500));
    assert!(p
        .warnings
        .iter()
        .any(|w| w.line == 22 && w.message.contains("more than once")));
}

#[test]
fn repeat_needs_unmixed_pairs() {
    let text = with_line(
        OC3,
        9,
        "2    Vessel    5.2    #    -70.0   0     0     #     #     #",
    );
    let e = err(&text);
    check(&e, 9, 23, "#", "both fixed or both iterated");
    // Without repeat the same node is fine.
    assert!(parse(&with_line(&text, 17, "")).is_ok());
}

#[test]
fn tabs_crlf_comments_and_bom() {
    let text = format!(
        "\u{feff}{}",
        FIG4.replace("1 Fix 400 0", "1\tFix\t400\t0")
            .replace(
                "----- NODE PROPERTIES -----",
                "! nodes next\n----- NODE PROPERTIES -----"
            )
            .replace('\n', "\r\n")
    );
    let p = ok(&text);
    assert_eq!(p.deck, ok(FIG4).deck.clone_with_lines_shifted());
}

trait Shift {
    fn clone_with_lines_shifted(&self) -> Self;
}

impl Shift for crate::deck::Deck {
    /// The same deck with every deck line after line 5 one further down (one comment added).
    fn clone_with_lines_shifted(&self) -> Self {
        let mut d = self.clone();
        for n in &mut d.nodes {
            n.line += 1;
        }
        for l in &mut d.lines {
            l.line += 1;
        }
        for r in &mut d.options.raw {
            r.line += 1;
        }
        d
    }
}
