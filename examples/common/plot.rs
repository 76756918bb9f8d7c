//! Plotting helpers shared by the examples (included with `#[path]`; not an example of its
//! own).

/// plotters' own format of an f64 tick (5 decimals at most, as its default), except that a
/// tick which rounds to zero prints as `0.0`: a range that starts just below zero puts its
/// zero tick at −0.0, which the default prints as `-0.0`.
pub fn tick_label(y: &f64) -> String {
    let y = if y.abs() < 0.5e-5 { 0.0 } else { *y };
    plotters::data::float::FloatPrettyPrinter { allow_scientific: false, min_decimal: 1, max_decimal: 5 }.print(y)
}
