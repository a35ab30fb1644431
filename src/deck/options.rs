//! SOLVER OPTIONS: the paper's PETSc options and MAP++'s option words, as data.
//!
//! Both vocabularies are understood in both formats. Mapped options fill [`SolverOptions`];
//! options that only mean something to PETSc or to MAP++'s own solver are kept in `raw` and
//! warned about; unknown words are warned about too. Nothing here decides how the solver uses
//! a tolerance.
//!
//! In a MAP++-format deck, an option line that starts with white space is a comment (MAP++
//! matches its first, empty, word against nothing; its manual comments out ` repeat 120 240`
//! this way), so it is skipped with a warning. In a paper-format deck it is read normally.

use super::error::{DeckError, DeckWarning};
use super::lex::{number, Row, Token};
use super::table::Body;
use super::types::{DeckFormat, RawOption, SolverOptions};
use super::MAX_REPEAT_COPIES;

/// MAP++ option words that msqs accepts and ignores (MAP++'s `check_uncaught_flag` list,
/// minus the ones msqs maps).
const MAPPP_IGNORED: [&str; 14] = [
    "help",
    "outer_epsilon",
    "integration_dt",
    "kb_default",
    "cb_default",
    "outer_cd",
    "outer_bd",
    "outer_fd",
    "wave_kinematics",
    "lm_model",
    "powell",
    "pg_cooked",
    "krylov_accelerator",
    "ref_position",
];

/// Parses the SOLVER OPTIONS section (`None`: the deck has none; all defaults).
pub(crate) fn parse(
    body: Option<&Body>,
    format: DeckFormat,
    warnings: &mut Vec<DeckWarning>,
) -> Result<SolverOptions, DeckError> {
    let mut options = SolverOptions::default();
    let Some(body) = body else {
        return Ok(options);
    };
    for (i, row) in body.rows.iter().enumerate() {
        let Some((name, args)) = row.tokens.split_first() else {
            continue;
        };
        // The optional column header ("Option" on its own line).
        if i == 0 && args.is_empty() && is_header_word(name.text) {
            continue;
        }
        // MAP++ splits on spaces and matches the first (empty) word, so a line that starts
        // with white space is silently a comment there; its manual uses this to comment out
        // `repeat`. Honour it, but say so.
        if format == DeckFormat::MapPlusPlus && row.text.starts_with(char::is_whitespace) {
            warnings.push(DeckWarning::at(
                row.line,
                1,
                format!(
                    "option line starts with white space, which MAP++ treats as a comment; \
                     '{}' is ignored",
                    name.text
                ),
            ));
            continue;
        }
        options.raw.push(RawOption {
            name: name.text.to_string(),
            arguments: args.iter().map(|t| t.text.to_string()).collect(),
            line: row.line,
        });
        apply(&mut options, row, name, args, warnings)?;
    }
    Ok(options)
}

fn is_header_word(word: &str) -> bool {
    word.eq_ignore_ascii_case("option") || word.eq_ignore_ascii_case("options")
}

/// Maps one option line into `options`, or warns.
fn apply(
    options: &mut SolverOptions,
    row: &Row,
    name: &Token,
    args: &[Token],
    warnings: &mut Vec<DeckWarning>,
) -> Result<(), DeckError> {
    let word = name.text.to_ascii_lowercase();
    let o = options;
    let tolerance = match word.as_str() {
        "-snes_atol" | "outer_tol" => Some(&mut o.outer_tolerance),
        "-snes_rtol" => Some(&mut o.outer_relative_tolerance),
        "-snes_stol" => Some(&mut o.outer_step_tolerance),
        "inner_ftol" => Some(&mut o.inner_function_tolerance),
        "inner_gtol" => Some(&mut o.inner_gradient_tolerance),
        "inner_xtol" => Some(&mut o.inner_step_tolerance),
        _ => None,
    };
    if let Some(slot) = tolerance {
        set(slot, tol(row, name, args)?, name, warnings);
        return Ok(());
    }
    let iterations = match word.as_str() {
        "-snes_max_it" | "outer_max_its" => Some(&mut o.outer_max_iterations),
        "inner_max_its" => Some(&mut o.inner_max_iterations),
        _ => None,
    };
    if let Some(slot) = iterations {
        set(slot, its(row, name, args)?, name, warnings);
        return Ok(());
    }
    match word.as_str() {
        "no_node_contact" => {
            let mut ids = Vec::with_capacity(args.len());
            for tok in args {
                let v = number(tok, "node number")?;
                if !(v >= 1.0 && v.fract() == 0.0 && v <= 1e9) {
                    return Err(tok.error(format!(
                        "expected node numbers (whole numbers from 1) after '{}'",
                        name.text
                    )));
                }
                ids.push(v as usize);
            }
            let slot = &mut o.no_node_contact;
            match slot {
                // Several lines add up; a bare line turns contact off everywhere.
                Some((all, _)) if !all.is_empty() && !ids.is_empty() => all.extend(ids),
                Some((all, _)) if ids.is_empty() => all.clear(),
                Some(_) => {}
                None => *slot = Some((ids, row.line)),
            }
        }
        "repeat" => {
            let more = angles(row, name, args, o.repeat_angles_deg.len(), warnings)?;
            o.repeat_angles_deg.extend(more);
        }
        w if MAPPP_IGNORED.contains(&w) => warnings.push(DeckWarning::at(
            name.line,
            name.column,
            format!(
                "option '{}' is a MAP++ solver setting with no effect in msqs (ignored)",
                name.text
            ),
        )),
        w if w.starts_with('-') => warnings.push(DeckWarning::at(
            name.line,
            name.column,
            format!(
                "option '{}' has no effect in msqs (PETSc-specific)",
                name.text
            ),
        )),
        _ => warnings.push(DeckWarning::at(
            name.line,
            name.column,
            format!("unknown solver option '{}' (ignored)", name.text),
        )),
    }
    Ok(())
}

/// Stores `v`, warning when an earlier line already set it (the later line wins).
fn set<T>(slot: &mut Option<T>, v: T, name: &Token, warnings: &mut Vec<DeckWarning>) {
    if slot.is_some() {
        warnings.push(DeckWarning::at(
            name.line,
            name.column,
            format!(
                "option '{}' is given more than once; this line's value is used",
                name.text
            ),
        ));
    }
    *slot = Some(v);
}

/// The single argument of `name`.
fn single<'t>(row: &Row, name: &Token, args: &'t [Token<'t>]) -> Result<&'t Token<'t>, DeckError> {
    match args {
        [one] => Ok(one),
        [] => Err(DeckError::at(
            row.line,
            row.end_column(),
            "",
            format!("expected a value after option '{}'", name.text),
        )),
        [_, extra, ..] => Err(extra.error(format!(
            "expected one value after option '{}'; this word is extra",
            name.text
        ))),
    }
}

/// A tolerance: a finite number >= 0.
fn tol(row: &Row, name: &Token, args: &[Token]) -> Result<f64, DeckError> {
    let tok = single(row, name, args)?;
    let v = number(tok, name.text)?;
    if v < 0.0 {
        return Err(tok.error(format!(
            "expected a tolerance of zero or more for '{}'",
            name.text
        )));
    }
    Ok(v)
}

/// An iteration limit: a whole number >= 1 (written `500` or `5e2`).
fn its(row: &Row, name: &Token, args: &[Token]) -> Result<usize, DeckError> {
    let tok = single(row, name, args)?;
    let v = number(tok, name.text)?;
    if v < 1.0 || v.fract() != 0.0 || v > 1e9 {
        return Err(tok.error(format!(
            "expected a whole number of iterations from 1 to 1e9 for '{}'",
            name.text
        )));
    }
    Ok(v as usize)
}

/// `repeat A B ...`: one or more angles [deg], `before` of them on earlier `repeat` lines;
/// at most [`MAX_REPEAT_COPIES`] in all.
fn angles(
    row: &Row,
    name: &Token,
    args: &[Token],
    before: usize,
    warnings: &mut Vec<DeckWarning>,
) -> Result<Vec<f64>, DeckError> {
    if before + args.len() > MAX_REPEAT_COPIES {
        let tok = &args[MAX_REPEAT_COPIES.saturating_sub(before).min(args.len() - 1)];
        return Err(tok.error(format!(
            "expected at most {MAX_REPEAT_COPIES} repeat angles (copies) in all, the deck has {}; \
             the first past the cap is here",
            before + args.len()
        )));
    }
    if args.is_empty() {
        return Err(DeckError::at(
            row.line,
            row.end_column(),
            "",
            format!("expected one or more angles [deg] after '{}'", name.text),
        ));
    }
    let mut out = Vec::with_capacity(args.len());
    for tok in args {
        let a = number(tok, "repeat angle [deg]")?;
        if a.rem_euclid(360.0) == 0.0 {
            warnings.push(DeckWarning::at(
                tok.line,
                tok.column,
                format!(
                    "repeat angle {} places the copies on top of the originals",
                    tok.text
                ),
            ));
        }
        out.push(a);
    }
    Ok(out)
}
