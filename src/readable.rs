//! Numbers and bytes as a person reads them: to the precision the quantity has, never as float
//! noise (`117.75999999999999`) or Rust's `Debug` (`[68, 65, 6c, 6c]`). Data files keep full
//! precision; these are for the console, reports and plot labels.

/// `x` to `digits` significant figures, in plain decimals between 1e-3 and 1e6 and with an
/// exponent outside; trailing zeros kept (they say the precision), `∞` for infinities.
pub fn sig(x: f64, digits: usize) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "∞".into() } else { "−∞".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    // Round first, so that 9.9996 to 4 figures is 10.00, not 9.9996 shown as 10.000.
    let mag = x.abs().log10().floor() as i32;
    let rounded: f64 = format!("{:.*e}", digits - 1, x).parse().unwrap_or(x);
    let mag = if rounded.abs() >= 10f64.powi(mag + 1) { mag + 1 } else { mag };
    if (-3..6).contains(&mag) {
        let decimals = (digits as i32 - 1 - mag).max(0) as usize;
        format!("{rounded:.decimals$}")
    } else {
        format!("{:.*e}", digits - 1, x)
    }
}

/// `x` to `digits` significant figures with trailing zeros dropped, for values a person typed
/// or that are exact (`5`, `0.25`, `1.5e-5`): `short(5.0, 4)` is `5`, `short(1.0 / 3.0, 4)` `0.3333`.
pub fn short(x: f64, digits: usize) -> String {
    let s = sig(x, digits);
    let (mantissa, exponent) = match s.split_once('e') {
        Some((m, e)) => (m.to_string(), format!("e{e}")),
        None => (s.clone(), String::new()),
    };
    let mantissa = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        mantissa
    };
    mantissa + &exponent
}

/// `x` with the decimals that resolve `step` (a frame interval, a pixel, a grid spacing): the
/// first decimal at or below a tenth of it. `to_step(0.0209999, 1e-3)` is `0.0210`.
pub fn to_step(x: f64, step: f64) -> String {
    if !(x.is_finite() && step.is_finite() && step > 0.0) {
        return sig(x, 6);
    }
    let decimals = (-(step / 10.0).log10()).ceil().clamp(0.0, 15.0) as usize;
    let s = format!("{x:.decimals$}");
    // No "-0.000".
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// `x` to the precision its interval `[lo, hi]` gives it: the decimals that resolve a tenth of
/// the half-width (`to_interval(9.8995, 6.92, 14.15)` is `9.9`); 3 significant figures when
/// the interval is open or empty.
pub fn to_interval(x: f64, lo: f64, hi: f64) -> String {
    let half = (hi - lo).abs() / 2.0;
    if x.is_finite() && half.is_finite() && half > 0.0 {
        // Never more figures than 6, whatever the interval.
        let step = half.max(x.abs() * 1e-5);
        to_step(x, step)
    } else {
        sig(x, 3)
    }
}

/// Bytes as what they read as and what they are: `"hell" (68 65 6c 6c)`, non-printing bytes as `·`.
pub fn bytes_as_text(bytes: &[u8]) -> String {
    let text: String =
        bytes.iter().map(|&b| if b.is_ascii_graphic() || b == b' ' { b as char } else { '·' }).collect();
    let hex: Vec<String> = bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!("\"{text}\" (bytes {})", hex.join(" "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_figures() {
        assert_eq!(sig(117.75999999999999, 4), "117.8");
        assert_eq!(sig(53.91666666666668, 3), "53.9");
        assert_eq!(sig(9.9996, 4), "10.00");
        assert_eq!(sig(0.0015706, 3), "0.00157");
        assert_eq!(sig(2.873e-7, 3), "2.87e-7");
        assert_eq!(sig(1.5e7, 2), "1.5e7");
        assert_eq!(sig(-0.25, 2), "-0.25");
        assert_eq!(sig(f64::INFINITY, 3), "∞");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(short(5.0, 4), "5");
        assert_eq!(short(0.25, 4), "0.25");
        assert_eq!(short(1.0 / 3.0, 4), "0.3333");
        assert_eq!(short(1.5e-5, 4), "1.5e-5");
        assert_eq!(short(120.0, 4), "120");
    }

    #[test]
    fn to_the_step() {
        assert_eq!(to_step(0.020999999999999998, 1e-3), "0.0210");
        assert_eq!(to_step(0.0, 1.0 / 6200.0), "0.00000");
        assert_eq!(to_step(-1e-12, 1e-3), "0.0000");
        assert_eq!(to_step(27.999999999999996, 1.0), "28.0");
        assert_eq!(to_step(0.010000000009313226, 0.01), "0.010");
        assert_eq!(to_interval(9.899494936611667, 6.924567043156159, 14.15250937556558), "9.9");
        assert_eq!(to_interval(50.83946558403039, 50.1, 51.5), "50.84");
        assert_eq!(to_interval(17.699676570452112, 0.0, f64::INFINITY), "17.7");
    }

    #[test]
    fn bytes() {
        assert_eq!(bytes_as_text(b"hell"), "\"hell\" (bytes 68 65 6c 6c)");
        assert_eq!(bytes_as_text(&[0x49, 0x49, 0x2a, 0x00]), "\"II*·\" (bytes 49 49 2a 00)");
    }
}
