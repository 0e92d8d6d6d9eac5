//! Bounded inputs: an overlong route is refused at once naming `route`, problem
//! lists are capped, ids have length limits, and oversized messages are refused
//! by the transport; the server stays up throughout.

use std::time::Instant;

use cablebt_proto::v1;
use tonic::Code;
use tonic_types::StatusExt;

use crate::harness::{TestServer, example_task, long_task};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_5000_fixture_route_is_refused_at_once_naming_the_route() {
    let server = TestServer::start().await;
    let mut client = server.client().await;
    let task = long_task(5000);
    let started = Instant::now();
    let status = client
        .validate_task(v1::ValidateTaskRequest { task: Some(task) })
        .await
        .unwrap_err();
    let elapsed = started.elapsed();
    assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    assert!(
        status
            .message()
            .contains("route: has 5000 fixtures; at most 64"),
        "{}",
        status.message()
    );
    assert!(status.message().len() < 1000, "{}", status.message().len());
    // Two orders of magnitude under the quadratic validation's 2.5 s.
    assert!(
        elapsed.as_millis() < 100,
        "refused in {} ms",
        elapsed.as_millis()
    );
    println!(
        "5000-fixture task refused in {:.1} ms",
        elapsed.as_secs_f64() * 1e3
    );

    // The server is still up and validates the sample task.
    let ok = client
        .validate_task(v1::ValidateTaskRequest {
            task: Some(example_task()),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(ok.primitive_count, 6);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn problem_lists_are_capped_with_the_count_of_the_rest() {
    let server = TestServer::start().await;
    let mut client = server.client().await;
    // 64 fixtures, every one at the same place: 2016 overlapping pairs.
    let mut task = long_task(64);
    for f in &mut task.route {
        if let Some(p) = f.pose.as_mut() {
            p.x = 0.2;
            p.y = 0.2;
        }
    }
    let status = client
        .validate_task(v1::ValidateTaskRequest { task: Some(task) })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    // The message spells out the first few and counts the rest.
    assert!(
        status
            .message()
            .contains("and 2013 more problem(s) (2018 in all"),
        "{}",
        status.message()
    );
    let violations = status
        .get_details_bad_request()
        .expect("a google.rpc.BadRequest detail")
        .field_violations;
    let last = violations.last().unwrap();
    assert_eq!(last.field, "task");
    assert!(
        last.description.contains("more problem(s) not listed"),
        "{last:?}"
    );
    // The whole status fits the trailers every client takes (8 KiB).
    let trailer_bytes = status.message().len() + status.details().len() * 4 / 3;
    assert!(trailer_bytes < 8192, "{trailer_bytes} bytes of status");
    println!(
        "2016 overlaps: {} violations listed, {trailer_bytes} bytes of status",
        violations.len() - 1
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overlong_ids_and_oversized_messages_are_refused() {
    let server = TestServer::start().await;
    let mut client = server.client().await;

    let mut task = example_task();
    task.board_id = "b".repeat(cablebt_core::MAX_ID_BYTES + 1);
    task.route[1].id = "s".repeat(1000);
    let status = client
        .validate_task(v1::ValidateTaskRequest { task: Some(task) })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(
        status.message().contains("boardId: is 129 bytes long"),
        "{}",
        status.message()
    );
    assert!(
        status.message().contains("route[1].id: is 1000 bytes long"),
        "{}",
        status.message()
    );

    let status = client
        .get_execution(v1::GetExecutionRequest {
            execution_id: "x".repeat(500),
        })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(
        status.message().contains("execution_id is 500 bytes long"),
        "{}",
        status.message()
    );

    // A request over the service's decoding limit never reaches validation.
    let mut task = example_task();
    task.board_id = "b".repeat(cablebt::MAX_REQUEST_BYTES + 1);
    let status = client
        .validate_task(v1::ValidateTaskRequest { task: Some(task) })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::OutOfRange, "{status:?}");

    let ok = client
        .validate_task(v1::ValidateTaskRequest {
            task: Some(example_task()),
        })
        .await;
    assert!(ok.is_ok(), "{ok:?}");
    server.stop().await;
}
