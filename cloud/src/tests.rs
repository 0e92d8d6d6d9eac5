//! The readers' and the writer's tests: every format and writer, and the
//! errors naming the file and the field.

use std::path::Path;

use super::*;
use nalgebra::Point3;

fn sample() -> Vec<([f32; 3], [u8; 3])> {
    vec![
        ([0.1, -0.2, 0.85], [40, 90, 220]),
        ([0.0, 0.0, 0.9], [240, 240, 240]),
        ([-0.25, 0.125, 0.8], [0, 1, 255]),
    ]
}

fn check(cloud: &Cloud) {
    let s = sample();
    assert_eq!(cloud.len(), s.len());
    for (k, (p, c)) in s.iter().enumerate() {
        let q = cloud.points_m[k];
        assert!(
            (q.x - p[0]).abs() < 1e-6 && (q.y - p[1]).abs() < 1e-6 && (q.z - p[2]).abs() < 1e-6
        );
        assert_eq!(cloud.colours[k], *c);
    }
}

#[test]
fn ply_ascii_and_binary_read_the_same_points() {
    let mut ascii = String::from(
        "ply\nformat ascii 1.0\ncomment test\nelement vertex 3\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
         property float intensity\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
    );
    for (p, c) in sample() {
        ascii.push_str(&format!(
            "{} {} {} {} {} {} 0.5\n",
            p[0], p[1], p[2], c[0], c[1], c[2]
        ));
    }
    check(&parse_ply(Path::new("a.ply"), ascii.as_bytes()).unwrap());
    let mut bin = b"ply\r\nformat binary_little_endian 1.0\r\nelement vertex 3\r\nproperty double x\r\n\
property double y\r\nproperty double z\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\nend_header\r\n"
        .to_vec();
    for (p, c) in sample() {
        for v in p {
            bin.extend_from_slice(&f64::from(v).to_le_bytes());
        }
        bin.extend_from_slice(&c);
    }
    check(&parse_ply(Path::new("b.ply"), &bin).unwrap());
}

#[test]
fn ply_errors_name_the_file_and_the_field() {
    let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n";
    let e = parse_ply(Path::new("bad.ply"), text.as_bytes()).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("bad.ply") && m.contains("property z"), "{m}");
    assert_eq!(e.kind(), CloudErrorKind::Format);
    let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 1\n0 zz 1\n";
    let m = parse_ply(Path::new("bad.ply"), text.as_bytes())
        .unwrap_err()
        .to_string();
    assert!(m.contains("y: vertex 1"), "{m}");
    let bin = b"ply\nformat binary_big_endian 1.0\nelement vertex 0\nend_header\n";
    let m = parse_ply(Path::new("be.ply"), bin).unwrap_err().to_string();
    assert!(m.contains("format"), "{m}");
    let short = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0";
    let m = parse_ply(Path::new("s.ply"), short)
        .unwrap_err()
        .to_string();
    assert!(m.contains("0 of 2"), "{m}");
}

fn packed(c: [u8; 3]) -> u32 {
    (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2])
}

#[test]
fn pcd_ascii_and_binary_read_the_same_points() {
    let mut ascii = String::from(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n\
         WIDTH 4\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n",
    );
    for (p, c) in sample() {
        let f = f32::from_bits(packed(c));
        ascii.push_str(&format!("{} {} {} {:e}\n", p[0], p[1], p[2], f));
    }
    ascii.push_str("nan nan nan 0\n");
    check(&parse_pcd(Path::new("a.pcd"), ascii.as_bytes()).unwrap());
    let mut bin = b"VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n".to_vec();
    for (p, c) in sample() {
        for v in p {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        bin.extend_from_slice(&packed(c).to_le_bytes());
    }
    check(&parse_pcd(Path::new("b.pcd"), &bin).unwrap());
}

#[test]
fn pcd_errors_name_the_file_and_the_field() {
    let text = "VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nPOINTS 0\nDATA ascii\n";
    let m = parse_pcd(Path::new("c.pcd"), text.as_bytes())
        .unwrap_err()
        .to_string();
    assert!(m.contains("c.pcd") && m.contains("field z"), "{m}");
    let text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA binary_compressed\n";
    let m = parse_pcd(Path::new("c.pcd"), text.as_bytes())
        .unwrap_err()
        .to_string();
    assert!(m.contains("DATA"), "{m}");
}

#[test]
fn binary_round_trip_is_exact() {
    let dir = std::env::temp_dir().join(format!("cablebt-cloud-bin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pts = Cloud {
        points_m: vec![Point3::new(0.1, -0.2, 0.85), Point3::new(1e-3, 2.5, 3.0)],
        colours: vec![[1, 2, 3], [240, 240, 240]],
    };
    let path = dir.join("a.ply");
    write_ply(&path, &pts, Some("a test")).unwrap();
    assert_eq!(read_ply(&path).unwrap(), pts);
    assert_eq!(read_cloud(&path).unwrap(), pts);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn unknown_extensions_and_missing_files_are_refused() {
    let e = read_cloud(Path::new("scene.xyz")).unwrap_err();
    assert!(e.to_string().contains("extension"), "{e}");
    let e = read_cloud(Path::new("/no/such/cloud.ply")).unwrap_err();
    assert_eq!(e.kind(), CloudErrorKind::Io);
    assert!(e.to_string().contains("/no/such/cloud.ply"), "{e}");
}

#[test]
fn reads_ascii_with_extra_properties() {
    let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n\
         property double z\nproperty float nx\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nelement face 0\nproperty list uchar int vertex_indices\n\
         end_header\n0 0 1 0.5 10 20 30\n1 2 3 0 40 50 60\n";
    let pts = parse_ply(Path::new("b.ply"), text.as_bytes()).unwrap();
    assert_eq!(pts.points_m[1], Point3::new(1.0, 2.0, 3.0));
    assert_eq!(pts.colours, vec![[10, 20, 30], [40, 50, 60]]);
}

// What the real cell's capture tools write (Open3D, the Azure Kinect SDK).

const POINTS: [([f32; 3], [u8; 3]); 3] = [
    ([0.1, -0.2, 0.85], [40, 90, 220]),
    ([0.0, 0.0, 0.80], [240, 240, 240]),
    ([-0.3, 0.25, 0.9], [215, 40, 40]),
];

/// A binary little-endian PLY with double coordinates, as Open3D writes it.
fn open3d_ply() -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment Created by Open3D\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
        POINTS.len()
    )
    .into_bytes();
    for (p, c) in POINTS {
        for v in p {
            out.extend_from_slice(&f64::from(v).to_le_bytes());
        }
        out.extend_from_slice(&c);
    }
    out
}

/// An ascii PLY in millimetres, as the Kinect SDK's point cloud example writes it.
fn kinect_ply() -> Vec<u8> {
    let mut out = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
        POINTS.len()
    );
    for (p, c) in POINTS {
        out.push_str(&format!(
            "{} {} {} {} {} {}\n",
            p[0] * 1000.0,
            p[1] * 1000.0,
            p[2] * 1000.0,
            c[0],
            c[1],
            c[2]
        ));
    }
    out.into_bytes()
}

fn packed_float(c: [u8; 3]) -> f32 {
    f32::from_bits((u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]))
}

/// A binary PCD with a packed float rgb field, as Open3D writes it, plus one
/// NaN point (an invalid depth pixel) that is dropped.
fn open3d_pcd() -> Vec<u8> {
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n\
         SIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH {n}\nHEIGHT 1\n\
         VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n",
        n = POINTS.len() + 1
    )
    .into_bytes();
    for (p, c) in POINTS {
        for v in p {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&packed_float(c).to_le_bytes());
    }
    for v in [f32::NAN, f32::NAN, f32::NAN, 0.0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

fn ascii_pcd() -> Vec<u8> {
    let mut out = format!(
        "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n\
         WIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA ascii\n",
        n = POINTS.len()
    );
    for (p, c) in POINTS {
        let rgb = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        out.push_str(&format!("{} {} {} {rgb}\n", p[0], p[1], p[2]));
    }
    out.into_bytes()
}

#[test]
fn every_writer_gives_the_same_points_and_colours() {
    for (name, cloud, scale) in [
        (
            "open3d ply",
            parse_ply(Path::new("open3d.ply"), &open3d_ply()).unwrap(),
            1.0,
        ),
        (
            "kinect ply (mm)",
            parse_ply(Path::new("kinect.ply"), &kinect_ply()).unwrap(),
            0.001,
        ),
        (
            "open3d pcd",
            parse_pcd(Path::new("open3d.pcd"), &open3d_pcd()).unwrap(),
            1.0,
        ),
        (
            "ascii pcd",
            parse_pcd(Path::new("ascii.pcd"), &ascii_pcd()).unwrap(),
            1.0,
        ),
    ] {
        assert_eq!(cloud.points_m.len(), POINTS.len(), "{name}");
        let mut worst = 0.0f32;
        for (i, (p, c)) in POINTS.iter().enumerate() {
            for (got, want) in cloud.points_m[i].iter().zip(p) {
                worst = worst.max((got * scale as f32 - want).abs());
            }
            assert_eq!(cloud.colours[i], *c, "{name} point {i}");
        }
        println!("{name}: worst coordinate error {worst:e} m");
        assert!(worst < 1e-6, "{name}: {worst}");
    }
}

#[test]
fn truncated_and_unknown_files_are_refused_with_their_reason() {
    let mut ply = open3d_ply();
    ply.truncate(ply.len() - 5);
    let err = parse_ply(Path::new("t.ply"), &ply).unwrap_err();
    println!("{err}");
    assert_eq!(err.kind(), CloudErrorKind::Format);
    let err = parse_pcd(
        Path::new("c.pcd"),
        b"VERSION 0.7\nFIELDS x y z\nPOINTS 1\nDATA binary_compressed\n",
    )
    .unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("binary_compressed"), "{err}");
    assert!(parse_ply(Path::new("n.ply"), b"not a ply").is_err());
}
