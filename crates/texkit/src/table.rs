//! CSV tables of numbers, as `texkit sample` (lookups) and `texkit noise`
//! (points) read them: a header line naming the columns, then one row of
//! numbers a line. Blank lines are skipped and fields are trimmed; numbers
//! are Rust float syntax, so `nan` and `inf` parse unless the table asks
//! for finite values. Errors name the file and the line.

use crate::error::{Error, Result};
use crate::glam::{DVec3, Vec2};
use crate::texture::{Filter, TexCoord};

/// The columns of a table of lookups (`texkit sample`).
pub const LOOKUP_COLUMNS: [&str; 6] = ["u", "v", "dudx", "dvdx", "dudy", "dvdy"];
/// The columns of a table of points (`texkit noise`).
pub const POINT_COLUMNS: [&str; 3] = ["x", "y", "z"];

/// An error at `name:line` (or `name` for the whole file).
fn bad(name: &str, line: Option<usize>, message: String) -> Error {
    Error::Parse {
        path: match line {
            Some(l) => format!("{name}:{l}").into(),
            None => name.into(),
        },
        format: "CSV",
        message,
    }
}

/// Reads the rows of `text` (named `name` in errors) whose header is one
/// of `headers`: the header's index, and every row's values in order.
/// `finite` refuses NaN and infinities.
pub fn read_rows(
    text: &str,
    name: &str,
    headers: &[&[&str]],
    finite: bool,
) -> Result<(usize, Vec<Vec<f64>>)> {
    let shown = || {
        headers
            .iter()
            .map(|h| h.join(","))
            .collect::<Vec<_>>()
            .join(" or ")
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(bad(
            name,
            None,
            format!("empty file; expected the header {}", shown()),
        ));
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let Some(which) = headers.iter().position(|h| *h == columns.as_slice()) else {
        return Err(bad(
            name,
            Some(hline),
            format!(
                "header '{}'; expected {}",
                crate::error::printable(header),
                shown()
            ),
        ));
    };
    let names = headers[which];
    let mut rows = Vec::new();
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(bad(
                name,
                Some(line),
                format!(
                    "{} values; expected {} ({})",
                    fields.len(),
                    names.len(),
                    names.join(",")
                ),
            ));
        }
        let values = fields
            .iter()
            .zip(names)
            .map(|(f, column)| {
                f.parse::<f64>()
                    .ok()
                    .filter(|v| !finite || v.is_finite())
                    .ok_or_else(|| {
                        bad(
                            name,
                            Some(line),
                            format!(
                                "'{}' in column {column} is not a{} number",
                                crate::error::printable(f),
                                if finite { " finite" } else { "" }
                            ),
                        )
                    })
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(values);
    }
    Ok((which, rows))
}

/// A table of lookups: `u,v,dudx,dvdx,dudy,dvdy`, or `u,v` for filters
/// that use no derivatives ([`Filter::uses_derivatives`]).
pub fn read_lookups(text: &str, name: &str, filter: Filter) -> Result<Vec<TexCoord>> {
    let (which, rows) = read_rows(text, name, &[&LOOKUP_COLUMNS, &LOOKUP_COLUMNS[..2]], false)?;
    if which == 1 && filter.uses_derivatives() {
        return Err(bad(
            name,
            None,
            format!(
                "the {filter} filter needs derivatives; expected the header {}",
                LOOKUP_COLUMNS.join(",")
            ),
        ));
    }
    Ok(rows
        .iter()
        .map(|r| {
            let v = |k: usize| r.get(k).map_or(0.0, |&x| x as f32);
            TexCoord::new(
                Vec2::new(v(0), v(1)),
                Vec2::new(v(2), v(3)),
                Vec2::new(v(4), v(5)),
            )
        })
        .collect())
}

/// A table of finite points `x,y,z`.
pub fn read_points(text: &str, name: &str) -> Result<Vec<DVec3>> {
    let (_, rows) = read_rows(text, name, &[&POINT_COLUMNS], true)?;
    Ok(rows.iter().map(|r| DVec3::new(r[0], r[1], r[2])).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookups_parse_both_headers_and_special_values() {
        let c = read_lookups("u,v\n0.5, 0.25\n\nnan,inf\n", "x", Filter::Bilinear).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].uv, Vec2::new(0.5, 0.25));
        assert!(c[1].uv.x.is_nan());
        let c = read_lookups(
            "u,v,dudx,dvdx,dudy,dvdy\r\n1,2,3,4,5,6\r\n",
            "x",
            Filter::Trilinear,
        )
        .unwrap();
        assert_eq!(c[0].dy, Vec2::new(5.0, 6.0));
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let e = |t: &str, f| read_lookups(t, "c.csv", f).unwrap_err().to_string();
        assert_eq!(
            e("u,v\n1,2\n1,x\n", Filter::Nearest),
            "c.csv:3: not a valid CSV file: 'x' in column v is not a number"
        );
        assert!(e("u,v\n1,2,3\n", Filter::Nearest)
            .contains("c.csv:2: not a valid CSV file: 3 values; expected 2 (u,v)"));
        assert!(e("u,v\n", Filter::Trilinear).contains("needs derivatives"));
        assert!(e("", Filter::Nearest).contains("empty file"));
        assert!(e("x,y\n", Filter::Nearest).contains("expected u,v,dudx,dvdx,dudy,dvdy or u,v"));
        let p = read_points("x,y,z\n\0,1,2\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(
            p.contains("'\\0' in column x is not a finite number"),
            "{p}"
        );
        assert!(read_points("x,y,z\n1,2,inf\n", "p.csv").is_err());
        assert_eq!(
            read_points("x,y,z\n1,2,3\n", "p.csv").unwrap(),
            [DVec3::new(1.0, 2.0, 3.0)]
        );
    }
}
