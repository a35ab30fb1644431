//! Mutated shared decks: the parser must answer (a deck or an error), never panic.

use super::decks::ALL;
use crate::deck::parse;

/// Mutations per shared deck.
const MUTANTS_PER_DECK: usize = 300;

/// A tiny deterministic generator (Knuth's MMIX LCG), so failures reproduce.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }

    /// A number in 0..n (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Words a careless or hostile editor might leave in a deck.
const ODD_WORDS: [&str; 18] = [
    "#",
    "#x",
    "#-",
    "nan",
    "inf",
    "-1",
    "0",
    "1e400",
    "99999999999999999999999",
    "depth",
    "(-)",
    "repeat",
    "ˆ",
    "-snes_max_it",
    "seg_size",
    "----- NODE PROPERTIES -----",
    "--",
    "!",
];

/// One random edit of `lines` (each line a list of words).
fn mutate(lines: &mut Vec<Vec<String>>, rng: &mut Lcg) {
    if lines.is_empty() {
        lines.push(vec!["x".to_string()]);
    }
    let li = rng.below(lines.len());
    let words = lines[li].len();
    match rng.below(8) {
        0 if words > 0 => {
            lines[li].remove(rng.below(words));
        }
        1 if words > 0 => {
            let w = lines[li][rng.below(words)].clone();
            lines[li].insert(rng.below(words + 1), w);
        }
        2 if words > 0 => {
            let w = ODD_WORDS[rng.below(ODD_WORDS.len())].to_string();
            lines[li][rng.below(words)] = w;
        }
        3 => {
            // A word from elsewhere in the deck.
            let other = rng.below(lines.len());
            if let Some(w) = lines[other].get(rng.below(lines[other].len())).cloned() {
                let at = rng.below(words + 1);
                lines[li].insert(at, w);
            }
        }
        4 => {
            lines.remove(li);
        }
        5 => {
            let copy = lines[li].clone();
            lines.insert(rng.below(lines.len() + 1), copy);
        }
        6 => {
            let other = rng.below(lines.len());
            lines.swap(li, other);
        }
        _ if words > 0 => {
            // Cut a word at a character boundary, or glue a '#' to it.
            let wi = rng.below(words);
            let w = &mut lines[li][wi];
            let chars: Vec<char> = w.chars().collect();
            *w = if rng.below(2) == 0 {
                chars[..rng.below(chars.len() + 1)].iter().collect()
            } else {
                format!("#{w}")
            };
        }
        _ => {}
    }
}

#[test]
fn mutated_decks_never_panic() {
    let mut rng = Lcg(0x5eed_0fd3_c4c4);
    let mut parsed = 0;
    let mut rejected = 0;
    for (name, text) in ALL {
        let original: Vec<Vec<String>> = text
            .lines()
            .map(|l| l.split_whitespace().map(str::to_string).collect())
            .collect();
        for k in 0..MUTANTS_PER_DECK {
            let mut lines = original.clone();
            for _ in 0..1 + rng.below(4) {
                mutate(&mut lines, &mut rng);
            }
            let sep = if rng.below(3) == 0 { "\t" } else { " " };
            let mutant = lines
                .iter()
                .map(|l| l.join(sep))
                .collect::<Vec<_>>()
                .join("\n");
            match parse(&mutant) {
                Ok(p) => {
                    parsed += 1;
                    let e = p.deck.expand_repeats();
                    assert!(e.nodes.len() >= p.deck.nodes.len());
                    for t in &e.line_types {
                        let _ = (t.weight_per_length(1025.0, 9.81), t.axial_stiffness());
                    }
                    for l in &e.lines {
                        assert!(l.anchor < e.nodes.len() && l.fairlead < e.nodes.len());
                        assert!(l.line_type < e.line_types.len());
                    }
                    for w in &p.warnings {
                        assert!(w.line >= 1 && w.line <= lines.len(), "{name} #{k}: {w}");
                    }
                }
                Err(e) => {
                    rejected += 1;
                    assert!(e.line <= lines.len(), "{name} #{k}: {e}");
                    assert!(!e.message.is_empty() && !e.to_string().is_empty());
                }
            }
        }
    }
    // Both outcomes must actually occur, or the mutations are not exercising the parser.
    assert!(
        parsed > 50 && rejected > 50,
        "parsed {parsed}, rejected {rejected}"
    );
}
