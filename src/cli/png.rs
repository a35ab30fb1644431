//! `--plot FILE.png`: the SVG of [`super::plot::svg`] rasterised by resvg, so the PNG is the
//! same figure, at [`SCALE`] PNG pixels per SVG pixel. Its text is set in the font embedded
//! here (assets/fonts/: a 63 kB subset of DejaVu Sans), on every machine, with or without
//! fonts; only characters outside that subset (from the deck's path, the title) make msqs
//! load the system's fonts as a fallback.
//!
//! Only the `msqs` binary has this (the cargo feature `png`, on by default): the library and
//! the FMU's .so never link resvg.

use resvg::{tiny_skia, usvg};

/// PNG pixels per SVG pixel: 2 (the SVG's 96 dpi as 192 dpi). The SVG is 1120 pixels wide
/// and at most 610 high (two panels of at most 460 x 460 with their margins), so the PNG is
/// 2240 wide and at most 1220 high: sharp on a slide or a page, 50-150 kB.
pub const SCALE: f32 = 2.0;

/// The embedded font (assets/fonts/README.md says how it was made) and its family name.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-msqs.ttf");
const FONT_FAMILY: &str = "DejaVu Sans msqs";

/// The characters [`FONT`] has: the `--unicodes` ranges of assets/fonts/README.md without
/// their unassigned code points (U+0378, ...), as its character map has them.
const FONT_RANGES: [(char, char); 16] = [
    ('\u{20}', '\u{7e}'),
    ('\u{a0}', '\u{17f}'),
    ('\u{370}', '\u{377}'),
    ('\u{37a}', '\u{37f}'),
    ('\u{384}', '\u{38a}'),
    ('\u{38c}', '\u{38c}'),
    ('\u{38e}', '\u{3a1}'),
    ('\u{3a3}', '\u{45f}'),
    ('\u{2010}', '\u{2027}'),
    ('\u{2030}', '\u{205e}'),
    ('\u{2070}', '\u{2071}'),
    ('\u{2074}', '\u{208e}'),
    ('\u{2090}', '\u{209c}'),
    ('\u{20ac}', '\u{20ac}'),
    ('\u{2212}', '\u{2212}'),
    ('\u{fffd}', '\u{fffd}'),
];

fn in_font(c: char) -> bool {
    c.is_control() || FONT_RANGES.iter().any(|&(a, b)| (a..=b).contains(&c))
}

/// The PNG file of an SVG document (as [`super::plot::svg`] writes it).
pub fn png(svg: &str) -> Result<Vec<u8>, String> {
    let mut options = usvg::Options {
        font_family: FONT_FAMILY.to_string(),
        ..usvg::Options::default()
    };
    let fonts = options.fontdb_mut();
    fonts.load_font_data(FONT.to_vec());
    // Markup is ASCII: any other character is text, from the deck's path.
    let mut missing: Vec<char> = svg.chars().filter(|&c| !in_font(c)).collect();
    if !missing.is_empty() {
        missing.sort_unstable();
        missing.dedup();
        fonts.load_system_fonts();
        if fonts.len() == 1 {
            eprintln!(
                "msqs: warning: --plot: the title has characters the embedded font lacks ({}) \
                 and this machine has no fonts for them: they are missing from the PNG",
                missing.iter().collect::<String>()
            );
        }
    }
    // After the system's fonts: fontconfig's aliases set the generic families too.
    fonts.set_sans_serif_family(FONT_FAMILY);
    let tree = usvg::Tree::from_str(svg, &options)
        .map_err(|e| format!("cannot read the plot's SVG: {e}"))?;
    // The SVG's size times SCALE, rounded to whole pixels.
    let size = tree
        .size()
        .scale_by(SCALE)
        .ok_or("the plot has no size")?
        .to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| format!("cannot make a {}x{} image", size.width(), size.height()))?;
    // White, as the SVG's background: also where rounding up leaves a part of a pixel.
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(SCALE, SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("cannot encode the PNG: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded font is found for the SVG's generic family, and its character map is
    /// FONT_RANGES (so a title within them needs no system font).
    #[test]
    fn the_embedded_font_is_the_sans_serif_family_and_covers_its_ranges() {
        let mut fonts = usvg::fontdb::Database::new();
        fonts.load_font_data(FONT.to_vec());
        fonts.set_sans_serif_family(FONT_FAMILY);
        let query = usvg::fontdb::Query {
            families: &[usvg::fontdb::Family::SansSerif],
            ..Default::default()
        };
        let id = fonts
            .query(&query)
            .expect("the embedded font is sans-serif");
        assert_eq!(fonts.face(id).unwrap().families[0].0, FONT_FAMILY);
        assert!(in_font('°') && in_font('µ') && in_font('−') && !in_font('中'));
        use skrifa::MetadataProvider;
        let charmap = skrifa::FontRef::new(FONT).unwrap().charmap();
        let lacking: Vec<char> = FONT_RANGES
            .iter()
            .flat_map(|&(a, b)| a..=b)
            .filter(|&c| charmap.map(c).is_none())
            .collect();
        assert!(lacking.is_empty(), "not in the font: {lacking:?}");
        let unlisted: Vec<u32> = charmap
            .mappings()
            .map(|(c, _)| c)
            .filter(|&c| !char::from_u32(c).is_some_and(in_font))
            .collect();
        assert!(
            unlisted.is_empty(),
            "in the font, not in FONT_RANGES: {unlisted:x?}"
        );
    }
}
