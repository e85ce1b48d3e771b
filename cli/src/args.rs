//! Value parsers for the numeric flags of every cosim binary (clap's `value_parser`), so
//! that NaN, infinities, zero and negative numbers are refused with the same words
//! before a command starts. Integer ranges use clap's own `RangedU64ValueParser`.

/// A finite number > 0 (a period, a duration, a tolerance, a speed).
pub fn positive(text: &str) -> Result<f64, String> {
    let v = number(text)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{text} is not > 0: give a positive number"))
    }
}

/// A finite number >= 0.
pub fn non_negative(text: &str) -> Result<f64, String> {
    let v = number(text)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{text} is negative: give a number >= 0"))
    }
}

/// A finite number.
pub fn number(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{text} is not a finite number"))
    }
}

/// Three finite numbers separated by commas (`0,0,-9.81`): a vector such as `--gravity`.
pub fn vector3(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "`{text}` is not three numbers separated by commas (x,y,z, such as 0,0,-9.81)"
        ));
    }
    let mut v = [0.0; 3];
    for (slot, part) in v.iter_mut().zip(parts) {
        *slot = number(part)?;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_zero_and_negative_are_refused_in_words() {
        assert_eq!(positive("0.5"), Ok(0.5));
        for bad in ["nan", "inf", "-inf", "0", "-1", "x", ""] {
            assert!(positive(bad).is_err(), "{bad}");
        }
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(non_negative("-0.1").is_err());
        assert!(number("1e999").is_err());
    }

    #[test]
    fn vectors_are_three_finite_numbers() {
        assert_eq!(vector3("0,0,-9.81"), Ok([0.0, 0.0, -9.81]));
        assert_eq!(vector3("-1, 2.5 ,3"), Ok([-1.0, 2.5, 3.0]));
        for bad in [
            "",
            "1,2",
            "1,2,3,4",
            "0,0,nan",
            "0,inf,0",
            "a,b,c",
            "0 0 -9.81",
        ] {
            assert!(vector3(bad).is_err(), "{bad}");
        }
    }
}
