//! Each execution's MCAP recording, read back with the `mcap` crate's reader:
//! every channel that must have data has some, the images are whole frames,
//! and the recording path is the one GetExecution gives.

use std::collections::BTreeMap;

use cablebt_proto::v1;

use crate::harness::{
    TestServer, collect_events, example_task, fast, final_result, scripted_mock, stored_config,
    temp_dir,
};

/// Messages a topic in `bytes`, read linearly up to the first unreadable
/// record (a killed server's file ends mid-way).
pub fn count_messages(bytes: &[u8]) -> BTreeMap<String, usize> {
    let mut counts = BTreeMap::new();
    let Ok(stream) = mcap::MessageStream::new(bytes) else {
        return counts;
    };
    for message in stream {
        match message {
            Ok(m) => *counts.entry(m.channel.topic.clone()).or_default() += 1,
            Err(_) => break,
        }
    }
    counts
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_execution_is_recorded_in_an_mcap_file_with_every_channel() {
    let dir = temp_dir("recording");
    let server = TestServer::start_configured(
        scripted_mock(),
        cablebt::plan::SkillSet::baseline().unwrap(),
        stored_config(&dir, fast()),
    )
    .await;
    let mut client = server.client().await;
    let start = client
        .start_execution(v1::StartExecutionRequest {
            task: Some(example_task()),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let id = start.execution_id;
    let path = start.execution.unwrap().recording_path;
    assert!(path.ends_with(&format!("{id}.mcap")), "{path}");
    let events = collect_events(&mut client, &id, 0).await;
    let result = final_result(&events);
    assert_eq!(result.state(), v1::ExecutionState::Succeeded);
    // Stopping joins the recorder, which finishes the file.
    server.stop().await;

    let bytes = std::fs::read(&path).unwrap();
    let counts = count_messages(&bytes);
    println!(
        "{path}: {} bytes, {:.1} s of rig time, {counts:?}",
        bytes.len(),
        result.elapsed_s
    );
    for topic in [
        "/tree/transitions",
        "/events",
        "/gelsight/image",
        "/tactile/state",
        "/arm/tcp_pose",
        "/gripper",
    ] {
        assert!(
            counts.get(topic).copied().unwrap_or(0) > 0,
            "{topic} is empty: {counts:?}"
        );
    }
    assert_eq!(counts["/events"], events.len(), "every event of the log");
    let transitions = events
        .iter()
        .filter(|e| {
            matches!(
                e.event,
                Some(v1::execution_event::Event::NodeStatusChanged(_))
            )
        })
        .count();
    assert_eq!(counts["/tree/transitions"], transitions);
    // About 10 frames and 50 state samples a second of rig time.
    let frames = counts["/gelsight/image"] as f64;
    assert!(
        (frames - 10.0 * result.elapsed_s).abs() <= 0.1 * 10.0 * result.elapsed_s + 2.0,
        "{frames} frames in {} s",
        result.elapsed_s
    );

    // A finished file has its summary: schemas and per-channel statistics.
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count as usize, counts.values().sum::<usize>());
    let image = mcap::MessageStream::new(&bytes)
        .unwrap()
        .filter_map(Result::ok)
        .find(|m| m.channel.topic == "/gelsight/image")
        .unwrap();
    let schema = image.channel.schema.as_ref().unwrap();
    assert_eq!(schema.name, "foxglove.CompressedImage");
    assert_eq!(image.channel.message_encoding, "json");
    let json: serde_json::Value = serde_json::from_slice(&image.data).unwrap();
    assert_eq!(json["format"], "png");
    // A whole frame, losslessly: the PNG decodes to the sensor's 320 x 240 RGB.
    let png_bytes = unbase64(json["data"].as_str().unwrap());
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes.as_slice()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!(
        (info.width, info.height, info.color_type),
        (320, 240, png::ColorType::Rgb)
    );
    assert_eq!(info.buffer_size(), 320 * 240 * 3);
    println!(
        "a GelSight frame: {} bytes of PNG for {} raw",
        png_bytes.len(),
        info.buffer_size()
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Standard base64 (RFC 4648, padded) back to bytes.
fn unbase64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    for chunk in text.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let mut n: u32 = 0;
        for &c in chunk {
            n = (n << 6) | if c == b'=' { 0 } else { u32::from(value(c)) };
        }
        let bytes = n.to_be_bytes();
        out.extend_from_slice(&bytes[1..4 - pad]);
    }
    out
}
