//! Numbers as the farm deck writes them: the geometry is sized with the values the deck will
//! hold once read back, so that a sized line's tension is exact for the deck as written.

use crate::deck::{LineType, Material, Value};

/// The value as written in the deck: rounded to 1e-6 (of the unit), and read back.
pub(super) fn r6(x: f64) -> f64 {
    let v: f64 = format!("{x:.6}").parse().unwrap_or(x);
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

/// A length as written in the deck: rounded to 1e-9 m (a sized line's H is then exact to
/// about 1e-11 of itself), and read back.
pub(super) fn r9(x: f64) -> f64 {
    format!("{x:.9}").parse().unwrap_or(x)
}

/// A number as written in the deck (1e-6 of the unit, trailing zeros dropped).
pub(super) fn num(x: f64) -> String {
    let text = format!("{:.6}", r6(x));
    let t = text.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".to_string()
    } else {
        t.to_string()
    }
}

/// A value as written: a number, `#` and its guess, or a bare `#`.
pub(super) fn value_text(v: &Value) -> String {
    match v {
        Value::Fixed(x) => num(*x),
        Value::Iterated { guess: Some(g) } => format!("#{}", num(*g)),
        Value::Iterated { guess: None } => "#".to_string(),
    }
}

/// MAP++'s MassDenInAir of a line type of either format [kg/m].
pub(super) fn map_mass(lt: &LineType) -> f64 {
    match lt.material {
        Material::MapPlusPlus {
            mass_per_length_in_air,
            ..
        } => mass_per_length_in_air,
        Material::Paper { .. } => lt.mass_per_length_in_air(),
    }
}
