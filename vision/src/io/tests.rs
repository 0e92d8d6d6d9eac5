use super::*;

#[test]
fn scene_json_errors_name_the_key() {
    let dir = std::env::temp_dir().join(format!("cablebt-vision-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("scene.json"),
        r#"{"board_from_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "empty": "e.ply"}"#,
    )
    .unwrap();
    let m = read_scene(&dir).unwrap_err().to_string();
    assert!(m.contains("goal"), "{m}");
    std::fs::write(dir.join("scene.json"), r#"{"board_from_camera": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "empty": "e.ply", "goal": "g.ply"}"#).unwrap();
    let m = read_scene(&dir).unwrap_err().to_string();
    assert!(
        m.contains("board_from_camera") && m.contains("rotation"),
        "{m}"
    );
    std::fs::write(dir.join("scene.json"), r#"{"board_from_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "empty": "e.ply", "goal": "g.ply"}"#).unwrap();
    let e = read_scene(&dir).unwrap_err();
    assert_eq!(e.kind(), crate::VisionErrorKind::Io);
    assert!(e.to_string().contains("e.ply"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}
