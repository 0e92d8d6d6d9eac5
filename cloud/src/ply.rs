//! PLY reader and writer. The reader takes `ascii` or `binary_little_endian`, element `vertex` first, with
//! `x y z` (float or double) and `red green blue` (uchar; other integer types
//! are clamped into 0..=255). Other fixed-size vertex properties are skipped;
//! list properties in the vertex element are refused. Elements after the
//! vertices (faces) are ignored.

use std::path::Path;

use nalgebra::Point3;

use crate::scalar::Scalar;
use crate::{Cloud, CloudError, format_error, read_bytes};

/// Reads a PLY file.
pub fn read_ply(path: &Path) -> Result<Cloud, CloudError> {
    parse_ply(path, &read_bytes(path)?)
}

/// Parses the bytes of a PLY file; `path` only names it in errors.
pub fn parse_ply(path: &Path, bytes: &[u8]) -> Result<Cloud, CloudError> {
    let bad = |field: &str, problem: String| format_error(path, field, problem);
    let (header, body) = split_header(bytes, b"end_header")
        .ok_or_else(|| bad("end_header", "the header never ends".into()))?;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(bad("magic", "not a PLY file (no `ply` first line)".into()));
    }
    let mut binary = None;
    let mut count = None;
    let mut props: Vec<(String, Scalar)> = Vec::new();
    let mut in_vertex = false;
    let mut seen_element = false;
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", "ascii", _] => binary = Some(false),
            ["format", "binary_little_endian", _] => binary = Some(true),
            ["format", other, ..] => {
                return Err(bad("format", format!("{other} is not supported")));
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, n] => {
                if !seen_element && *name != "vertex" {
                    return Err(bad("element", "the vertex element must come first".into()));
                }
                seen_element = true;
                in_vertex = *name == "vertex";
                if in_vertex {
                    count = Some(
                        n.parse::<usize>()
                            .map_err(|_| bad("element vertex", format!("{n:?} is not a count")))?,
                    );
                }
            }
            ["property", "list", ..] if in_vertex => {
                return Err(bad(
                    "property list",
                    "list properties in the vertex element are not supported".into(),
                ));
            }
            ["property", ty, name] if in_vertex => {
                let scalar = Scalar::parse(ty).ok_or_else(|| {
                    bad(&format!("property {name}"), format!("unknown type {ty}"))
                })?;
                props.push(((*name).to_owned(), scalar));
            }
            ["property", ..] => {}
            _ => return Err(bad("header", format!("unexpected line {line:?}"))),
        }
    }
    let binary = binary.ok_or_else(|| bad("format", "missing".into()))?;
    let n = count.ok_or_else(|| bad("element vertex", "missing".into()))?;
    let layout = Layout::new(path, &props)?;
    if binary {
        let stride: usize = props.iter().map(|(_, s)| s.size()).sum();
        let need = stride.saturating_mul(n);
        if body.len() < need {
            return Err(bad(
                "vertex",
                format!(
                    "the body holds {} of {n} vertices",
                    body.len() / stride.max(1)
                ),
            ));
        }
        let mut cloud = Cloud {
            points_m: Vec::with_capacity(n),
            colours: Vec::with_capacity(n),
        };
        for record in body[..need].chunks_exact(stride) {
            layout.push_binary(record, &mut cloud);
        }
        Ok(cloud)
    } else {
        let text = std::str::from_utf8(body)
            .map_err(|_| bad("vertex", "ascii body is not UTF-8".into()))?;
        let mut rows = text.lines().filter(|l| !l.trim().is_empty());
        let mut cloud = Cloud {
            points_m: Vec::with_capacity(n),
            colours: Vec::with_capacity(n),
        };
        let mut values = vec![0.0; props.len()];
        for v in 0..n {
            let row = rows
                .next()
                .ok_or_else(|| bad("vertex", format!("only {v} of {n} vertices")))?;
            let mut words = row.split_whitespace();
            for (k, value) in values.iter_mut().enumerate() {
                *value = words
                    .next()
                    .and_then(|w| w.parse::<f64>().ok())
                    .ok_or_else(|| {
                        bad(&props[k].0, format!("vertex {v}: missing or not a number"))
                    })?;
            }
            layout.push_values(&values, &mut cloud);
        }
        Ok(cloud)
    }
}

/// Splits a file at the line holding `marker`: the header text before it and
/// the body after its newline.
pub(crate) fn split_header<'a>(bytes: &'a [u8], marker: &[u8]) -> Option<(&'a str, &'a [u8])> {
    let mut start = 0;
    while start < bytes.len() {
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| start + i);
        let line = &bytes[start..end];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        if line.starts_with(marker) {
            let header = std::str::from_utf8(&bytes[..start]).ok()?;
            let body = &bytes[(end + 1).min(bytes.len())..];
            return Some((header, body));
        }
        start = end + 1;
    }
    None
}

/// Where x, y, z and the colour sit in a vertex record.
struct Layout {
    offsets: Vec<usize>,
    types: Vec<Scalar>,
    xyz: [usize; 3],
    rgb: Option<[usize; 3]>,
}

impl Layout {
    fn new(path: &Path, props: &[(String, Scalar)]) -> Result<Self, CloudError> {
        let index = |name: &str| props.iter().position(|(p, _)| p == name);
        let mut xyz = [0; 3];
        for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
            *slot = index(name)
                .ok_or_else(|| format_error(path, &format!("property {name}"), "missing".into()))?;
            if !matches!(props[*slot].1, Scalar::F32 | Scalar::F64) {
                return Err(format_error(
                    path,
                    &format!("property {name}"),
                    "must be float or double".into(),
                ));
            }
        }
        let rgb = match [index("red"), index("green"), index("blue")] {
            [Some(r), Some(g), Some(b)] => Some([r, g, b]),
            [None, None, None] => None,
            _ => {
                return Err(format_error(
                    path,
                    "property red/green/blue",
                    "only some of the three colour channels are present".into(),
                ));
            }
        };
        let mut offsets = Vec::with_capacity(props.len());
        let mut at = 0;
        for (_, s) in props {
            offsets.push(at);
            at += s.size();
        }
        Ok(Self {
            offsets,
            types: props.iter().map(|(_, s)| *s).collect(),
            xyz,
            rgb,
        })
    }

    fn push_binary(&self, record: &[u8], cloud: &mut Cloud) {
        let get = |k: usize| self.types[k].read_le(&record[self.offsets[k]..]);
        // Narrowing to f32 keeps sub-micrometre resolution at a camera's ranges.
        let [x, y, z] = self.xyz.map(|k| get(k) as f32);
        cloud.points_m.push(Point3::new(x, y, z));
        cloud.colours.push(
            self.rgb
                .map_or([255; 3], |c| c.map(|k| get(k).clamp(0.0, 255.0) as u8)),
        );
    }

    fn push_values(&self, values: &[f64], cloud: &mut Cloud) {
        let [x, y, z] = self.xyz.map(|k| values[k] as f32);
        cloud.points_m.push(Point3::new(x, y, z));
        cloud.colours.push(
            self.rgb
                .map_or([255; 3], |c| c.map(|k| values[k].clamp(0.0, 255.0) as u8)),
        );
    }
}

/// The bytes of `cloud` as a binary little-endian PLY (`float x y z`,
/// `uchar red green blue`), with a `comment` line if given.
pub fn encode_ply(cloud: &Cloud, comment: Option<&str>) -> Vec<u8> {
    let n = cloud.len().min(cloud.colours.len());
    let comment = comment.map_or_else(String::new, |c| format!("comment {c}\n"));
    let mut bytes = format!(
        "ply\nformat binary_little_endian 1.0\n{comment}element vertex {n}\nproperty float x\n\
         property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nend_header\n"
    )
    .into_bytes();
    bytes.reserve(n * 15);
    for (p, c) in cloud.points_m.iter().zip(&cloud.colours) {
        for v in [p.x, p.y, p.z] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(c);
    }
    bytes
}

/// Writes `cloud` as a binary little-endian PLY ([`encode_ply`]).
pub fn write_ply(path: &Path, cloud: &Cloud, comment: Option<&str>) -> Result<(), CloudError> {
    std::fs::write(path, encode_ply(cloud, comment)).map_err(|source| CloudError::Io {
        path: path.to_owned(),
        source,
    })
}
