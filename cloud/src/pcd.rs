//! PCD reader (Point Cloud Library, v0.7): `DATA ascii` or `DATA binary`
//! (`binary_compressed` is refused). Fields `x y z` (F 4 or F 8) and the
//! colour either packed in one `rgb`/`rgba` field (PCL's float-reinterpreted
//! or U 4 `0x00RRGGBB`) or as separate `r g b` fields. Points with a
//! non-finite coordinate (organised clouds' holes) are dropped.

use std::path::Path;

use nalgebra::Point3;

use crate::ply::split_header;
use crate::scalar::Scalar;
use crate::{Cloud, CloudError, format_error, read_bytes};

/// Reads a PCD file.
pub fn read_pcd(path: &Path) -> Result<Cloud, CloudError> {
    parse_pcd(path, &read_bytes(path)?)
}

/// How the colour is stored.
enum Colour {
    None,
    Packed(usize),
    Separate([usize; 3]),
}

/// Parses the bytes of a PCD file; `path` only names it in errors.
pub fn parse_pcd(path: &Path, bytes: &[u8]) -> Result<Cloud, CloudError> {
    let bad = |field: &str, problem: String| format_error(path, field, problem);
    let (header, body) =
        split_header(bytes, b"DATA").ok_or_else(|| bad("DATA", "missing".into()))?;
    // split_header stops before the DATA line: find it again for its value.
    let data_line = std::str::from_utf8(&bytes[header.len()..])
        .ok()
        .or_else(|| {
            let end = bytes[header.len()..].iter().position(|&b| b == b'\n')?;
            std::str::from_utf8(&bytes[header.len()..header.len() + end]).ok()
        })
        .and_then(|s| s.lines().next())
        .unwrap_or("");
    let mode = data_line.split_whitespace().nth(1).unwrap_or("");
    if !matches!(mode, "ascii" | "binary") {
        return Err(bad(
            "DATA",
            format!("{mode:?} is not supported (ascii or binary)"),
        ));
    }
    let mut fields: Vec<String> = Vec::new();
    let mut sizes: Vec<usize> = Vec::new();
    let mut types: Vec<char> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    let mut points = None;
    let mut width_height = (None, None);
    for line in header.lines() {
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        let numbers = |key: &str| -> Result<Vec<usize>, CloudError> {
            rest.iter()
                .map(|w| {
                    w.parse::<usize>()
                        .map_err(|_| bad(key, format!("{w:?} is not a number")))
                })
                .collect()
        };
        match key {
            k if k.starts_with('#') => {}
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" => fields = rest.iter().map(|s| (*s).to_owned()).collect(),
            "SIZE" => sizes = numbers("SIZE")?,
            "TYPE" => {
                types = rest
                    .iter()
                    .map(|w| match *w {
                        "F" | "U" | "I" => Ok(w.chars().next().unwrap_or('F')),
                        other => Err(bad("TYPE", format!("{other:?} is not F, U or I"))),
                    })
                    .collect::<Result<_, _>>()?;
            }
            "COUNT" => counts = numbers("COUNT")?,
            "WIDTH" => width_height.0 = numbers("WIDTH")?.first().copied(),
            "HEIGHT" => width_height.1 = numbers("HEIGHT")?.first().copied(),
            "POINTS" => points = numbers("POINTS")?.first().copied(),
            other => return Err(bad(other, "unknown header key".into())),
        }
    }
    if fields.is_empty() {
        return Err(bad("FIELDS", "missing".into()));
    }
    if counts.is_empty() {
        counts = vec![1; fields.len()];
    }
    if sizes.len() != fields.len() || types.len() != fields.len() || counts.len() != fields.len() {
        return Err(bad(
            "SIZE/TYPE/COUNT",
            format!("not one entry for each of the {} fields", fields.len()),
        ));
    }
    let n = match (points, width_height) {
        (Some(n), _) => n,
        (None, (Some(w), Some(h))) => w * h,
        _ => return Err(bad("POINTS", "missing (and no WIDTH and HEIGHT)".into())),
    };
    let scalars: Vec<Scalar> = (0..fields.len())
        .map(|k| {
            Scalar::from_pcd(types[k], sizes[k]).ok_or_else(|| {
                bad(
                    &format!("field {}", fields[k]),
                    format!("type {} of size {} is not supported", types[k], sizes[k]),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let index = |name: &str| fields.iter().position(|f| f == name);
    let mut xyz = [0; 3];
    for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = index(name).ok_or_else(|| bad(&format!("field {name}"), "missing".into()))?;
        if !matches!(scalars[*slot], Scalar::F32 | Scalar::F64) {
            return Err(bad(&format!("field {name}"), "must be F 4 or F 8".into()));
        }
    }
    let colour = match (
        index("rgb").or(index("rgba")),
        index("r"),
        index("g"),
        index("b"),
    ) {
        (Some(k), ..) => Colour::Packed(k),
        (None, Some(r), Some(g), Some(b)) => Colour::Separate([r, g, b]),
        _ => Colour::None,
    };
    // Offsets of each field's first element in a record.
    let mut offsets = Vec::with_capacity(fields.len());
    let mut at = 0;
    for k in 0..fields.len() {
        offsets.push(at);
        at += sizes[k] * counts[k];
    }
    let stride = at;
    let mut cloud = Cloud {
        points_m: Vec::with_capacity(n),
        colours: Vec::with_capacity(n),
    };
    let mut push = |get: &dyn Fn(usize) -> f64, raw: &dyn Fn(usize) -> u32| {
        let [x, y, z] = xyz.map(get);
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return;
        }
        let rgb = match colour {
            Colour::None => [255; 3],
            Colour::Packed(k) => {
                let v = raw(k);
                [(v >> 16) as u8, (v >> 8) as u8, v as u8]
            }
            Colour::Separate(c) => c.map(|k| get(k).clamp(0.0, 255.0) as u8),
        };
        // Narrowing to f32: sub-micrometre resolution at a camera's ranges.
        cloud
            .points_m
            .push(Point3::new(x as f32, y as f32, z as f32));
        cloud.colours.push(rgb);
    };
    match mode {
        "binary" => {
            let need = stride.saturating_mul(n);
            if body.len() < need {
                return Err(bad(
                    "DATA",
                    format!(
                        "the body holds {} of {n} points",
                        body.len() / stride.max(1)
                    ),
                ));
            }
            for record in body[..need].chunks_exact(stride) {
                let get = |k: usize| scalars[k].read_le(&record[offsets[k]..]);
                let raw = |k: usize| {
                    let b = &record[offsets[k]..];
                    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
                };
                push(&get, &raw);
            }
        }
        "ascii" => {
            let text = std::str::from_utf8(body)
                .map_err(|_| bad("DATA", "ascii body is not UTF-8".into()))?;
            let mut rows = text.lines().filter(|l| !l.trim().is_empty());
            // Column of each field's first element.
            let mut columns = Vec::with_capacity(fields.len());
            let mut c = 0;
            for &count in &counts {
                columns.push(c);
                c += count;
            }
            let mut words: Vec<&str> = Vec::with_capacity(c);
            for v in 0..n {
                let row = rows
                    .next()
                    .ok_or_else(|| bad("DATA", format!("only {v} of {n} points")))?;
                words.clear();
                words.extend(row.split_whitespace());
                if words.len() < c {
                    return Err(bad(
                        "DATA",
                        format!("point {v}: {} of {c} values", words.len()),
                    ));
                }
                let mut values = vec![0.0; fields.len()];
                let mut raws = vec![0u32; fields.len()];
                for k in 0..fields.len() {
                    let w = words[columns[k]];
                    let value = w.parse::<f64>().map_err(|_| {
                        bad(&fields[k], format!("point {v}: {w:?} is not a number"))
                    })?;
                    values[k] = value;
                    raws[k] = match scalars[k] {
                        // A float rgb is PCL's packed u32 reinterpreted.
                        Scalar::F32 => (value as f32).to_bits(),
                        _ => value.clamp(0.0, f64::from(u32::MAX)) as u32,
                    };
                }
                push(&|k| values[k], &|k| raws[k]);
            }
        }
        other => {
            return Err(bad(
                "DATA",
                format!("{other:?} is not supported (ascii or binary)"),
            ));
        }
    }
    Ok(cloud)
}
