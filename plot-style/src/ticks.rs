//! Tick labels and scales.

/// The label of tick `value` on a linear axis spanning `span` (its upper minus its lower
/// bound): as many decimals as ticks a twentieth of the span apart need, trailing zeros
/// dropped; scientific notation ("-1.5e-4") when the span is below 0.001 or the value
/// reaches a million.
pub fn tick_label(value: f64, span: f64) -> String {
    if !value.is_finite() {
        return String::new();
    }
    let step = (span.abs() / 20.0).max(f64::MIN_POSITIVE);
    // A value within a thousandth of a step of zero is zero ("-0.000" and "1e-17" are
    // rounding, not data).
    if value.abs() < 1e-3 * step {
        return "0".into();
    }
    let step_exp = step.log10().floor() as i32;
    if span.abs() < 1e-3 || value.abs() >= 1e6 {
        let digits = (value.abs().log10().floor() as i32 - step_exp).clamp(0, 4) as usize;
        return scientific(value, digits);
    }
    let decimals = (-step_exp).clamp(0, 9) as usize;
    trim(format!("{value:.decimals$}"))
}

/// [`tick_label`] for ticks up to `limit`, and no label above it: for an axis drawn beyond the
/// data (headroom for the legend) whose ticks there would read as values.
pub fn tick_label_below(value: f64, limit: f64, span: f64) -> String {
    if value > limit {
        String::new()
    } else {
        tick_label(value, span)
    }
}

/// The label of tick `value` on a logarithmic axis: two significant digits ("0.29",
/// "0.001", "150"), scientific notation below 0.001 and from a million ("1e-5", "2.5e6").
pub fn log_tick_label(value: f64) -> String {
    if !(value.is_finite() && value > 0.0) {
        return String::new();
    }
    if !(1e-3..1e6).contains(&value) {
        return scientific(value, 1);
    }
    let exp = value.log10().floor() as i32;
    let decimals = (1 - exp).max(0) as usize;
    trim(format!("{value:.decimals$}"))
}

/// `value` in scientific notation with `digits` decimals of mantissa, trailing zeros
/// dropped ("1.50e-4" is "1.5e-4").
fn scientific(value: f64, digits: usize) -> String {
    let s = format!("{value:.digits$e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => format!("{}e{exp}", trim(mantissa.to_string())),
        None => s,
    }
}

/// Drops trailing zeros of a decimal fraction, and the point itself ("2.50" is "2.5",
/// "2.0" is "2", "-0" is "0").
fn trim(mut s: String) -> String {
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// The smallest of 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 times a power of ten at least `x`
/// (1 for `x` ≤ 0 or not finite): a scale that ends on a round value, at most 25 % above
/// the data.
pub fn nice_ceil(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let decade = 10f64.powf(x.log10().floor());
    [1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&s| s >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * decade)
}

/// A range symmetric about zero that holds every value: ±[`nice_ceil`] of the largest
/// magnitude, but never narrower than ±`floor`, so that values far below what matters
/// (a residual of 1e-4 counts next to the count's ±0.5) are drawn as the flat line they
/// are instead of being blown up into a pattern.
pub fn symmetric_range(values: impl Iterator<Item = f64>, floor: f64) -> (f64, f64) {
    let largest = values.filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
    let half = if largest > floor { nice_ceil(largest) } else { floor };
    (-half, half)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_labels_have_the_decimals_the_spacing_needs() {
        assert_eq!(tick_label(1.0, 9.0), "1");
        assert_eq!(tick_label(0.30000000000000004, 1.0), "0.3");
        assert_eq!(tick_label(-0.25, 1.0), "-0.25");
        assert_eq!(tick_label(1e-17, 1.0), "0");
        assert_eq!(tick_label(1250.0, 4000.0), "1250");
        assert_eq!(tick_label(0.0001, 0.0004), "1e-4");
        assert_eq!(tick_label(2_500_000.0, 1e6), "2.5e6");
    }

    #[test]
    fn ticks_above_the_limit_have_no_label() {
        assert_eq!(tick_label_below(0.5, 1.0, 2.0), tick_label(0.5, 2.0));
        assert_eq!(tick_label_below(1.0, 1.0, 2.0), "1");
        assert_eq!(tick_label_below(1.5, 1.0, 2.0), "");
    }

    #[test]
    fn log_labels_have_two_significant_digits() {
        assert_eq!(log_tick_label(0.2887), "0.29");
        assert_eq!(log_tick_label(150.0), "150");
        assert_eq!(log_tick_label(3.0), "3");
        assert_eq!(log_tick_label(0.0005), "5e-4");
        assert_eq!(log_tick_label(0.0), "");
    }

    #[test]
    fn nice_scales_end_on_round_values() {
        assert_eq!(nice_ceil(0.7), 0.8);
        assert_eq!(nice_ceil(1.0), 1.0);
        assert_eq!(nice_ceil(1.3), 1.5);
        assert_eq!(nice_ceil(3.0), 3.0);
        assert!((nice_ceil(0.1029) - 0.12).abs() < 1e-12);
        assert_eq!(nice_ceil(809.0), 1000.0);
        assert_eq!(nice_ceil(-1.0), 1.0);
        assert_eq!(symmetric_range([0.35, -0.12].into_iter(), 0.01), (-0.4, 0.4));
        assert_eq!(symmetric_range(std::iter::empty(), 0.01), (-0.01, 0.01));
    }
}
