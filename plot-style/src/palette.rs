//! Okabe and Ito's palette (*Color Universal Design*, 2008): eight colours that stay apart
//! for the common colour-vision deficiencies, and the roles the workspace's plots give them.

use plotters::style::RGBColor;

/// Black.
pub const BLACK: RGBColor = RGBColor(0, 0, 0);
/// Orange.
pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
/// Sky blue.
pub const SKY_BLUE: RGBColor = RGBColor(86, 180, 233);
/// Bluish green.
pub const GREEN: RGBColor = RGBColor(0, 158, 115);
/// Yellow (faint on white: last in [`SERIES`]).
pub const YELLOW: RGBColor = RGBColor(240, 228, 66);
/// Blue.
pub const BLUE: RGBColor = RGBColor(0, 114, 178);
/// Vermillion.
pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
/// Reddish purple.
pub const PURPLE: RGBColor = RGBColor(204, 121, 167);
/// Grey, for reference lines (the count's level, a noise floor), never for data.
pub const GREY: RGBColor = RGBColor(120, 120, 120);

/// Colours for categories, in the order they are handed out.
pub const SERIES: [RGBColor; 8] =
    [BLUE, VERMILLION, GREEN, ORANGE, PURPLE, SKY_BLUE, BLACK, YELLOW];

/// Before a change (the ideal or the previous model, the uncorrected position).
pub const BEFORE: RGBColor = VERMILLION;
/// After it (the new model, the corrected position).
pub const AFTER: RGBColor = BLUE;
/// The time-stamp fit (the estimate).
pub const FIT: RGBColor = BLUE;
/// The plain count and its finite difference (what the fit is compared with).
pub const COUNT: RGBColor = ORANGE;
/// The truth (the simulator's angle, a reference).
pub const TRUTH: RGBColor = BLACK;

/// The `k`-th colour of [`SERIES`], wrapping around.
pub fn series(k: usize) -> RGBColor {
    SERIES[k % SERIES.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_colours_are_all_different_and_wrap() {
        for (i, a) in SERIES.iter().enumerate() {
            for b in &SERIES[i + 1..] {
                assert_ne!(a, b);
            }
        }
        assert_eq!(series(SERIES.len() + 1), SERIES[1]);
        assert_ne!(BEFORE, AFTER);
        assert_ne!(FIT, COUNT);
    }
}
