//! `cablebt.v1.SceneParser`: the vision parser (cablebt-vision) over gRPC.
//! A request carries the camera pose and the two clouds as PLY or PCD file
//! bytes; the parse runs on a blocking thread.

use std::path::Path;

use cablebt_proto::v1;
use cablebt_vision::{Scene, VisionErrorKind, VisionParams};
use tonic::{Request, Response, Status};

pub use cablebt_proto::v1::scene_parser_server::SceneParserServer;

/// Largest request: two 300k-point binary clouds and room to spare, bytes.
pub const MAX_SCENE_REQUEST_BYTES: usize = 64 << 20;

/// The service (stateless).
#[derive(Debug, Clone, Copy, Default)]
pub struct SceneParserService;

/// The service ready to add to a tonic server.
pub fn server() -> SceneParserServer<SceneParserService> {
    SceneParserServer::new(SceneParserService).max_decoding_message_size(MAX_SCENE_REQUEST_BYTES)
}

/// The scene a request describes; errors name the field.
fn scene_of(request: &v1::ParseSceneRequest) -> Result<Scene, Status> {
    let rows: [[f64; 4]; 4] = match request.board_from_camera.as_slice() {
        m if m.len() == 16 => std::array::from_fn(|r| std::array::from_fn(|c| m[r * 4 + c])),
        m => {
            return Err(Status::invalid_argument(format!(
                "board_from_camera: {} numbers, need 16 (a 4 x 4, row-major)",
                m.len()
            )));
        }
    };
    let board_from_camera =
        cablebt_vision::io::scene::isometry_from_rows(Path::new("request"), &rows)
            .map_err(|e| Status::invalid_argument(e.to_string()))?;
    let cloud = |field: &str, bytes: &[u8]| -> Result<cablebt_vision::Cloud, Status> {
        let name = Path::new(field);
        let parsed = match request.format.to_ascii_lowercase().as_str() {
            "ply" => cablebt_vision::io::parse_ply(name, bytes),
            "pcd" => cablebt_vision::io::parse_pcd(name, bytes),
            other => {
                return Err(Status::invalid_argument(format!(
                    "format: {other:?} is neither \"ply\" nor \"pcd\""
                )));
            }
        };
        parsed.map_err(|e| Status::invalid_argument(e.to_string()))
    };
    Ok(Scene {
        board_from_camera,
        empty_in_camera: cloud("empty_cloud", &request.empty_cloud)?,
        goal_in_camera: cloud("goal_cloud", &request.goal_cloud)?,
    })
}

#[tonic::async_trait]
impl v1::scene_parser_server::SceneParser for SceneParserService {
    async fn parse_scene(
        &self,
        request: Request<v1::ParseSceneRequest>,
    ) -> Result<Response<v1::ParseSceneResponse>, Status> {
        let request = request.into_inner();
        if request.board_id.len() > cablebt_core::MAX_ID_BYTES {
            return Err(crate::status_of(&crate::ApiError::TooLong {
                field: "board_id",
                len: request.board_id.len(),
                max: cablebt_core::MAX_ID_BYTES,
            }));
        }
        let board_id = if request.board_id.is_empty() {
            "parsed".to_owned()
        } else {
            request.board_id.clone()
        };
        let parsed = tokio::task::spawn_blocking(move || {
            let scene = scene_of(&request)?;
            cablebt_vision::parse_scene(&scene, &board_id, &VisionParams::default()).map_err(|e| {
                match e.kind() {
                    VisionErrorKind::Format => Status::invalid_argument(e.to_string()),
                    VisionErrorKind::Io => Status::internal(e.to_string()),
                    _ => Status::failed_precondition(e.to_string()),
                }
            })
        })
        .await
        .map_err(|e| Status::internal(format!("the parse did not finish: {e}")))??;
        let unrouted = parsed
            .unrouted
            .iter()
            .map(|d| cablebt_core::Fixture {
                id: String::new(),
                kind: Some(d.kind),
                pose: cablebt_core::Pose2D {
                    x: d.centre().x,
                    y: d.centre().y,
                    yaw: d.footprint.axis_rad,
                },
                wrap: None,
            })
            .collect();
        let unrouted = crate::convert::task_to_proto(&cablebt_core::Task {
            board_id: String::new(),
            route: unrouted,
        })
        .route;
        Ok(Response::new(v1::ParseSceneResponse {
            task: Some(crate::convert::task_to_proto(&parsed.task)),
            unrouted,
            elapsed_s: parsed.elapsed_s,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use v1::scene_parser_server::SceneParser;

    fn request(n: usize) -> v1::ParseSceneRequest {
        let dir = std::env::temp_dir().join(format!("cablebt-parse-rpc-{}", std::process::id()));
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("boards/board{n}.json"));
        let task = cablebt_core::taskfile::read_task_file(&path).unwrap();
        cablebt_sim::sensors::render::render_scene(&task, 1, &dir).unwrap();
        let scene = cablebt_vision::read_scene(&dir).unwrap();
        let m = scene.board_from_camera.to_homogeneous();
        let req = v1::ParseSceneRequest {
            board_from_camera: (0..16).map(|k| m[(k / 4, k % 4)]).collect(),
            empty_cloud: std::fs::read(dir.join("empty.ply")).unwrap(),
            goal_cloud: std::fs::read(dir.join("goal.ply")).unwrap(),
            format: "ply".into(),
            board_id: format!("board{n}"),
        };
        std::fs::remove_dir_all(dir).unwrap();
        req
    }

    #[tokio::test]
    async fn parse_scene_returns_the_route_and_names_bad_fields() {
        let req = request(1);
        let reply = SceneParserService
            .parse_scene(Request::new(req.clone()))
            .await
            .unwrap()
            .into_inner();
        let task = reply.task.unwrap();
        let ids: Vec<&str> = task.route.iter().map(|f| f.id.as_str()).collect();
        assert_eq!(ids, ["start", "p1", "s1", "p2", "conn"]);
        assert_eq!(task.board_id, "board1");

        let mut bad = req.clone();
        bad.board_from_camera.pop();
        let status = SceneParserService
            .parse_scene(Request::new(bad))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument);
        assert!(
            status.message().contains("board_from_camera"),
            "{}",
            status.message()
        );

        let mut bad = req.clone();
        bad.goal_cloud.truncate(100);
        let status = SceneParserService
            .parse_scene(Request::new(bad))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument);
        assert!(
            status.message().contains("goal_cloud"),
            "{}",
            status.message()
        );

        let mut no_cable = req;
        no_cable.goal_cloud = no_cable.empty_cloud.clone();
        let status = SceneParserService
            .parse_scene(Request::new(no_cable))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::FailedPrecondition);
        assert!(
            status.message().contains("no cable"),
            "{}",
            status.message()
        );
    }
}
