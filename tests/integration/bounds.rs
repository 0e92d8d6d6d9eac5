//! Bounded inputs, the parts `limits` leaves out: StartExecution refuses the
//! 5,000-fixture task as quickly as ValidateTask does; the scene parser takes
//! messages up to 64 MB (point clouds) where the skill server takes 1 MB, and
//! refuses more; its board id has the id length limit.

use std::time::Instant;

use cablebt_proto::v1;
use cablebt_proto::v1::scene_parser_client::SceneParserClient;
use tonic::Code;

use crate::harness::{TestServer, long_task, start_request_for};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn start_execution_refuses_a_5000_fixture_route_at_once_naming_the_route() {
    let server = TestServer::start().await;
    let mut client = server.client().await;
    let started = Instant::now();
    let status = client
        .start_execution(start_request_for(long_task(5000)))
        .await
        .unwrap_err();
    let elapsed = started.elapsed();
    println!(
        "StartExecution of 5000 fixtures refused in {:.1} ms: {:.120}",
        elapsed.as_secs_f64() * 1e3,
        status.message()
    );
    assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    assert!(
        status
            .message()
            .contains("route: has 5000 fixtures; at most 64"),
        "{}",
        status.message()
    );
    assert!(elapsed.as_millis() < 100, "{} ms", elapsed.as_millis());
    // Nothing moved, and the cell is free.
    assert!(server.mock.arm.commands().is_empty());
    let list = client
        .list_executions(v1::ListExecutionsRequest::default())
        .await
        .unwrap()
        .into_inner();
    assert!(list.executions.is_empty(), "{:?}", list.executions);
    server.stop().await;
}

fn scene_request(cloud_bytes: usize, board_id: &str) -> v1::ParseSceneRequest {
    v1::ParseSceneRequest {
        board_from_camera: vec![0.0; 16],
        empty_cloud: vec![b'x'; cloud_bytes],
        goal_cloud: Vec::new(),
        format: "ply".into(),
        board_id: board_id.to_owned(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_scene_parser_takes_point_cloud_sized_messages_and_refuses_more() {
    let server = TestServer::start().await;
    let mut scenes = SceneParserClient::new(server.channel().await)
        .max_encoding_message_size(usize::MAX)
        .max_decoding_message_size(usize::MAX);

    // 8 MB: over the skill server's 1 MB, within the 64 MB for clouds. It
    // reaches the parser, which names the field it cannot read.
    let size_b = 8 << 20;
    assert!(size_b > cablebt::MAX_REQUEST_BYTES);
    let status = scenes
        .parse_scene(scene_request(size_b, ""))
        .await
        .unwrap_err();
    println!("8 MB scene: {:?}: {:.160}", status.code(), status.message());
    assert_ne!(status.code(), Code::OutOfRange, "{status:?}");
    assert_ne!(status.code(), Code::ResourceExhausted, "{status:?}");

    // Over 64 MB: refused before it is decoded.
    let status = scenes
        .parse_scene(scene_request(
            cablebt::vision_service::MAX_SCENE_REQUEST_BYTES + 1,
            "",
        ))
        .await
        .unwrap_err();
    println!("64 MB + 1 scene: {:?}", status.code());
    assert_eq!(status.code(), Code::OutOfRange, "{status:?}");

    // The board id has the id length limit.
    let long = "b".repeat(cablebt_core::MAX_ID_BYTES + 1);
    let status = scenes
        .parse_scene(scene_request(16, &long))
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    assert!(
        status.message().contains("board_id is 129 bytes long"),
        "{}",
        status.message()
    );
    server.stop().await;
}
