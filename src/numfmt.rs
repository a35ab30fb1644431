//! Numbers in messages: short and readable, e.g. `1.036e-6`, `615677`, `1e300`.

use std::fmt;

/// Formats a number for a message: 4 significant digits (never fewer than the integer
/// digits) in plain decimal from 1e-3 to below 1e6, otherwise in engineering notation (a
/// mantissa from 1 to below 1000 and an exponent that is a multiple of 3); trailing zeros
/// dropped; NaN and infinities as Rust writes them.
///
/// ```
/// use msqs::numfmt::Eng;
/// assert_eq!(Eng(0.000001036146500155155).to_string(), "1.036e-6");
/// assert_eq!(Eng(1e300).to_string(), "1e300");
/// assert_eq!(Eng(615676.957).to_string(), "615677");
/// assert_eq!(Eng(-0.25).to_string(), "-0.25");
/// assert_eq!(Eng(2.5e7).to_string(), "25e6");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eng(pub f64);

impl fmt::Display for Eng {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 {
            return write!(f, "{}", if x == 0.0 { 0.0 } else { x });
        }
        let a = x.abs();
        if (1e-3..1e6).contains(&a) {
            let digits = a.log10().floor() as i32; // -3..=5
            let decimals = (3 - digits).max(0) as usize;
            let text = format!("{x:.decimals$}");
            // Rounding may reach 1e6 (999999.7): still plain, which is fine.
            return f.write_str(trim(&text));
        }
        // Round to 4 significant digits first, then pick the exponent, so 999.96e3 becomes
        // 1e6 and not 1000e3.
        let rounded: f64 = format!("{x:.3e}").parse().unwrap_or(x);
        let exponent = (rounded.abs().log10().floor() as i32).div_euclid(3) * 3;
        let mantissa = rounded / 10f64.powi(exponent);
        let decimals = (3 - mantissa.abs().log10().floor() as i32).clamp(0, 3) as usize;
        write!(f, "{}e{exponent}", trim(&format!("{mantissa:.decimals$}")))
    }
}

/// `1.2300` -> `1.23`, `5.000` -> `5`; text without a decimal point is kept.
fn trim(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::Eng;

    #[test]
    fn messages_get_short_numbers() {
        let cases = [
            (0.000001036146500155155, "1.036e-6"),
            (-1.036146500155155e-6, "-1.036e-6"),
            (1e300, "1e300"),
            (-1e-300, "-1e-300"),
            (0.0, "0"),
            (-0.0, "0"),
            (1.0, "1"),
            (320.0, "320"),
            (0.001, "0.001"),
            (0.0009999, "999.9e-6"),
            (999999.7, "1000000"),
            (1e6, "1e6"),
            (9.8175e9, "9.818e9"),
            (123456789.0, "123.5e6"),
            (9.9996e8, "1e9"),
            (f64::INFINITY, "inf"),
        ];
        for (x, want) in cases {
            assert_eq!(Eng(x).to_string(), want, "{x:e}");
        }
        assert_eq!(Eng(f64::NAN).to_string(), "NaN");
    }
}
