//! Number formatting as the reference simulator writes numbers (C `%g` with 6 significant digits,
//! `%f`) and as clients should write them (shortest round-trip decimal, never exponent notation).

use std::fmt::Write as _;

/// A fixed stack buffer implementing `fmt::Write`, so formatting allocates nothing.
struct StackBuf {
    bytes: [u8; 64],
    len: usize,
}

impl StackBuf {
    fn new() -> Self {
        StackBuf {
            bytes: [0; 64],
            len: 0,
        }
    }
    fn as_str(&self) -> &str {
        // Only `write_str` fills the buffer, with whole UTF-8 strings.
        std::str::from_utf8(self.bytes.get(..self.len).unwrap_or(&[])).unwrap_or("")
    }
}

impl std::fmt::Write for StackBuf {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        let dest = self.bytes.get_mut(self.len..end).ok_or(std::fmt::Error)?;
        dest.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

fn write_integer(out: &mut Vec<u8>, mut v: i64) {
    if v < 0 {
        out.push(b'-');
        v = -v;
    }
    let mut digits = [0u8; 20];
    let mut n = 0;
    let mut u = v as u64;
    loop {
        digits[n] = b'0' + (u % 10) as u8;
        n += 1;
        u /= 10;
        if u == 0 {
            break;
        }
    }
    out.extend(digits[..n].iter().rev());
}

/// Append an unsigned integer (`%u`).
pub fn write_u64(out: &mut Vec<u8>, v: u64) {
    let mut digits = [0u8; 20];
    let mut n = 0;
    let mut u = v;
    loop {
        digits[n] = b'0' + (u % 10) as u8;
        n += 1;
        u /= 10;
        if u == 0 {
            break;
        }
    }
    out.extend(digits[..n].iter().rev());
}

/// Append a signed integer (`%d`).
pub fn write_i64(out: &mut Vec<u8>, v: i64) {
    if v == i64::MIN {
        out.extend_from_slice(b"-9223372036854775808");
    } else {
        write_integer(out, v);
    }
}

fn strip_fraction_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Append `v` formatted like C `printf("%g", v)` (6 significant digits, trailing zeros removed,
/// exponent form outside 1e-4 ≤ |v| < 1e6).
pub fn write_g(out: &mut Vec<u8>, v: f64) {
    if v.is_nan() {
        out.extend_from_slice(if v.is_sign_negative() {
            b"-nan"
        } else {
            b"nan"
        });
        return;
    }
    if v.is_infinite() {
        out.extend_from_slice(if v < 0.0 { b"-inf" } else { b"inf" });
        return;
    }
    if v == 0.0 {
        out.extend_from_slice(if v.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    if v.fract() == 0.0 && v.abs() < 1e6 {
        write_integer(out, v as i64);
        return;
    }
    // Fast path: when the shortest round-trip decimal has at most 6 significant digits and %g
    // would use fixed notation, rounding the exact value to 6 digits gives that same decimal
    // (it lies within half an ulp of it), so %g prints exactly the shortest form.
    if (1e-4..1e6).contains(&v.abs()) {
        let mut shortest = StackBuf::new();
        if write!(shortest, "{v}").is_ok() {
            let digits = shortest.as_str().trim_start_matches(['-', '0', '.']);
            let significant = digits.bytes().filter(u8::is_ascii_digit).count();
            if significant <= 6 {
                out.extend_from_slice(shortest.as_str().as_bytes());
                return;
            }
        }
    }
    let mut sci = StackBuf::new();
    if write!(sci, "{v:.5e}").is_err() {
        // Cannot happen: "-d.ddddde-ddd" is far shorter than the buffer.
        out.extend_from_slice(format!("{v:.5e}").as_bytes());
        return;
    }
    let sci = sci.as_str();
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    if (-4..6).contains(&exponent) {
        let precision = (5 - exponent) as usize;
        let mut fixed = StackBuf::new();
        if write!(fixed, "{v:.precision$}").is_err() {
            out.extend_from_slice(format!("{v:.precision$}").as_bytes());
            return;
        }
        out.extend_from_slice(strip_fraction_zeros(fixed.as_str()).as_bytes());
    } else {
        out.extend_from_slice(strip_fraction_zeros(mantissa).as_bytes());
        out.push(b'e');
        out.push(if exponent < 0 { b'-' } else { b'+' });
        let magnitude = exponent.unsigned_abs();
        if magnitude < 10 {
            out.push(b'0');
        }
        write_u64(out, u64::from(magnitude));
    }
}

/// Append `v` formatted like C `printf("%f", v)` (6 decimals).
pub fn write_f6(out: &mut Vec<u8>, v: f64) {
    let mut buf = StackBuf::new();
    if v.is_nan() {
        out.extend_from_slice(b"nan");
    } else if v.is_infinite() {
        out.extend_from_slice(if v < 0.0 { b"-inf" } else { b"inf" });
    } else if write!(buf, "{v:.6}").is_ok() {
        out.extend_from_slice(buf.as_str().as_bytes());
    } else {
        // More than 400 characters: only for absurd magnitudes; fall back to the heap.
        out.extend_from_slice(format!("{v:.6}").as_bytes());
    }
}

/// Append `v` as the shortest decimal that parses back to the same `f64`, never in exponent
/// notation, zero (either sign) as `0`. Non-finite values are written as `0`, which is what the
/// reference would make of them anyway.
pub fn write_shortest(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 || !v.is_finite() {
        out.push(b'0');
        return;
    }
    if v.fract() == 0.0 && v.abs() < 1e15 {
        write_integer(out, v as i64);
        return;
    }
    let mut buf = StackBuf::new();
    if write!(buf, "{v}").is_ok() {
        out.extend_from_slice(buf.as_str().as_bytes());
    } else {
        out.extend_from_slice(format!("{v}").as_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `%g` into a new string.
    fn format_g(v: f64) -> String {
        let mut out = Vec::new();
        write_g(&mut out, v);
        String::from_utf8(out).unwrap_or_default()
    }

    #[test]
    fn g_matches_c_printf() {
        let cases: &[(f64, &str)] = &[
            (0.0, "0"),
            (-0.0, "-0"),
            (0.3, "0.3"),
            (12.345678, "12.3457"),
            (-90.0, "-90"),
            (100.0, "100"),
            (999999.0, "999999"),
            (1e6, "1e+06"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001234, "1.234e-05"),
            (9.9999996, "10"),
            (999999.7, "1e+06"),
            (std::f64::consts::PI, "3.14159"),
            (5.40117, "5.40117"),
            (842.2, "842.2"),
            (-45.1, "-45.1"),
            (1e-300, "1e-300"),
            (2.5e22, "2.5e+22"),
            (0.1 + 0.2, "0.3"),
            (0.00012, "0.00012"),
            (-0.000123456789, "-0.000123457"),
            (123456.4, "123456"),
            (99999.95, "99999.9"),
            (1.0 / 3.0, "0.333333"),
            (840.1877 + 2.0, "842.188"),
        ];
        for &(v, want) in cases {
            assert_eq!(format_g(v), want, "{v}");
        }
    }

    /// The fast path and the general path agree on a sweep of values.
    #[test]
    fn g_fast_path_agrees_with_the_general_path() {
        fn general(v: f64) -> String {
            let sci = format!("{v:.5e}");
            let (mantissa, exponent) = sci.split_once('e').unwrap();
            let exponent: i32 = exponent.parse().unwrap();
            if (-4..6).contains(&exponent) {
                let precision = (5 - exponent) as usize;
                strip_fraction_zeros(&format!("{v:.precision$}")).to_string()
            } else {
                format!(
                    "{}e{}{:02}",
                    strip_fraction_zeros(mantissa),
                    if exponent < 0 { '-' } else { '+' },
                    exponent.unsigned_abs()
                )
            }
        }
        let mut v = 1.0e-5_f64;
        while v < 2e6 {
            for x in [
                v,
                -v,
                v * 1.000_000_7,
                (v * 10.0).round() / 10.0,
                (v * 1000.0).round() / 1000.0,
            ] {
                assert_eq!(format_g(x), general(x), "{x}");
            }
            v *= 1.0137;
        }
    }

    #[test]
    fn f6_and_shortest() {
        let mut out = Vec::new();
        write_f6(&mut out, std::f64::consts::PI);
        assert_eq!(out, b"3.141593");
        let mut out = Vec::new();
        write_shortest(&mut out, 0.15);
        out.push(b' ');
        write_shortest(&mut out, -0.0);
        out.push(b' ');
        write_shortest(&mut out, 1e-7);
        out.push(b' ');
        write_shortest(&mut out, -3.0);
        assert_eq!(out, b"0.15 0 0.0000001 -3");
    }
}
