//! Fields: a table is read a line at a time (at most [`crate::MAX_LINE_BYTES`] each, by the
//! crate's one capped line reader, so a file without newlines cannot fill the memory), each
//! line split at the separator with
//! `"…"` quoting (a quoted field may hold the separator; `""` is a quote; a field cannot span
//! lines), and numbers parsed with the table's decimal mark.

use std::borrow::Cow;

use super::mapping::{Decimal, Scale};

/// Splits `line` at `separator`, unquoting `"…"` fields and trimming blanks (spaces and tabs
/// unless the separator is a tab) around unquoted ones.
pub(crate) fn split(line: &str, separator: u8) -> Result<Vec<String>, String> {
    let sep = separator as char;
    let blank = |c: char| c == ' ' || (c == '\t' && sep != '\t');
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|&c| blank(c)) {
            chars.next();
        }
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => {
                        return Err(format!(
                            "field {} opens a quote it does not close",
                            fields.len() + 1
                        ));
                    }
                }
            }
            while chars.peek().is_some_and(|&c| blank(c)) {
                chars.next();
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(c) if c == sep => {}
                Some(c) => {
                    return Err(format!(
                        "field {} has {c:?} after its closing quote",
                        fields.len() + 1
                    ));
                }
            }
        } else {
            let mut end = true;
            for c in chars.by_ref() {
                if c == sep {
                    end = false;
                    break;
                }
                field.push(c);
            }
            let trimmed = field.trim_end_matches(blank).len();
            field.truncate(trimmed);
            fields.push(field);
            if end {
                return Ok(fields);
            }
            continue;
        }
        fields.push(field);
    }
}

/// Parses one number: finite, with the decimal mark of the table, converted by `scale`.
/// `what` names the field in the message.
pub(crate) fn number(
    field: &str,
    decimal: Decimal,
    scale: Scale,
    what: &str,
) -> Result<f64, String> {
    if field.is_empty() {
        return Err(format!("{what} is empty"));
    }
    let text = match decimal {
        Decimal::Point => Cow::Borrowed(field),
        Decimal::Comma if field.contains('.') => {
            return Err(format!(
                "{what} = {field:?} is not a number (the table's decimal mark is a comma)"
            ));
        }
        Decimal::Comma => Cow::Owned(field.replace(',', ".")),
    };
    let v: f64 = text.parse().map_err(|_| {
        let hint = if decimal == Decimal::Point && field.contains(',') {
            " (a decimal comma? set \"decimal\": \",\" in the mapping)"
        } else {
            ""
        };
        format!("{what} = {field:?} is not a number{hint}")
    })?;
    if !v.is_finite() {
        return Err(format!("{what} = {field} is not finite"));
    }
    let v = if scale.exp10 == 0 {
        v
    } else {
        // The text parsed, so it is a decimal number, with or without an exponent.
        let (mantissa, exponent) = match text.find(['e', 'E']) {
            Some(at) => (&text[..at], text[at + 1..].parse::<i32>().unwrap_or(0)),
            None => (&text[..], 0),
        };
        format!("{mantissa}e{}", exponent.saturating_add(scale.exp10))
            .parse()
            .unwrap_or(f64::NAN)
    };
    let v = v * scale.factor;
    if !v.is_finite() {
        return Err(format!("{what} = {field} is not finite in SI units"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_split_unquoted_and_trimmed() {
        let s = |line: &str, sep: u8| split(line, sep);
        assert_eq!(s("a; b ;c", b';').unwrap(), ["a", "b", "c"]);
        assert_eq!(s("a;;", b';').unwrap(), ["a", "", ""]);
        assert_eq!(s("", b',').unwrap(), [""]);
        assert_eq!(
            s(r#" "x, y" ,"say ""hi""",z"#, b',').unwrap(),
            ["x, y", r#"say "hi""#, "z"]
        );
        assert_eq!(s("a\t\tb ", b'\t').unwrap(), ["a", "", "b"]);
        assert!(
            s(r#""open"#, b',')
                .unwrap_err()
                .contains("field 1 opens a quote")
        );
        assert!(
            s(r#"a,"b"c"#, b',')
                .unwrap_err()
                .contains("field 2 has 'c'")
        );
    }

    #[test]
    fn numbers_follow_the_decimal_mark() {
        let one = Scale::ONE;
        assert_eq!(number("0,5", Decimal::Comma, one, "x"), Ok(0.5));
        assert_eq!(number("-1,5e-3", Decimal::Comma, one, "x"), Ok(-1.5e-3));
        assert_eq!(number("2", Decimal::Comma, one, "x"), Ok(2.0));
        assert_eq!(number("0.5", Decimal::Point, one, "x"), Ok(0.5));
        // Millimetres: the f64 nearest the decimal in metres (dividing by 1000 gives
        // 0.20172621000000002 here).
        let mm = super::super::LengthUnit::Mm.scale();
        assert_ne!(201.72621 / 1000.0, 0.20172621);
        assert_eq!(number("201,72621", Decimal::Comma, mm, "x"), Ok(0.20172621));
        assert_eq!(
            number("2.0172621E+2", Decimal::Point, mm, "x"),
            Ok(0.20172621)
        );
        assert_eq!(number("-5", Decimal::Point, mm, "x"), Ok(-0.005));
        assert_eq!(number("1e-400", Decimal::Point, mm, "x"), Ok(0.0));
        let e = |f: &str, d| number(f, d, one, "column x").unwrap_err();
        assert!(e("1.000,5", Decimal::Comma).contains("decimal mark is a comma"));
        assert!(e("0,5", Decimal::Point).contains("a decimal comma?"));
        assert_eq!(e("", Decimal::Point), "column x is empty");
        assert_eq!(e("inf", Decimal::Point), "column x = inf is not finite");
        assert_eq!(e("1e999", Decimal::Point), "column x = 1e999 is not finite");
        assert!(e("0x10", Decimal::Point).contains("is not a number"));
    }
}
