//! Human-readable numbers for summaries and terminal tables.

/// Formats `value` in `unit` with an SI prefix chosen so the mantissa is in [1, 1000),
/// e.g. `eng(2.5e-8, "N")` gives `25.00 nN`.
pub fn eng(value: f64, unit: &str) -> String {
    if !value.is_finite() {
        return format!("{value} {unit}");
    }
    if value == 0.0 {
        return format!("0 {unit}");
    }
    const PREFIXES: [(&str, i32); 11] = [
        ("f", -15),
        ("p", -12),
        ("n", -9),
        ("µ", -6),
        ("m", -3),
        ("", 0),
        ("k", 3),
        ("M", 6),
        ("G", 9),
        ("T", 12),
        ("P", 15),
    ];
    let exp = value.abs().log10().floor() as i32;
    let e3 = (exp.div_euclid(3) * 3).clamp(-15, 15);
    let prefix = PREFIXES
        .iter()
        .find(|(_, e)| *e == e3)
        .map_or("", |(p, _)| *p);
    let mantissa = value / 10f64.powi(e3);
    let digits = if mantissa.abs() >= 100.0 {
        1
    } else if mantissa.abs() >= 10.0 {
        2
    } else {
        3
    };
    format!("{mantissa:.digits$} {prefix}{unit}")
}

/// "1 particle", "2 particles": a count with its noun in the right number (English `s` plural).
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// A length in nm with one decimal; `n/a` when there is none (a statistic over no trials, or
/// one that reaches a lost trial's infinite error).
pub fn nm_or_na(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_string(), |v| format!("{:.1} nm", v * 1e9))
}

#[cfg(test)]
mod tests {
    use super::{counted, eng};

    #[test]
    fn prefixes() {
        assert_eq!(eng(2.5e-8, "N"), "25.00 nN");
        assert_eq!(eng(114.04e-9, "N"), "114.0 nN");
        assert_eq!(eng(16.9, "N/m"), "16.90 N/m");
        assert_eq!(eng(137.5e3, "Hz"), "137.5 kHz");
        assert_eq!(eng(0.0, "m"), "0 m");
    }

    #[test]
    fn plurals() {
        assert_eq!(counted(1, "particle"), "1 particle");
        assert_eq!(counted(0, "particle"), "0 particles");
        assert_eq!(counted(3, "trace"), "3 traces");
    }
}
