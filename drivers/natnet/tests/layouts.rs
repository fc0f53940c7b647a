//! The FRAMEOFDATA layouts, byte for byte, against frames built here by hand from the tables
//! of protocols.md §4 (not with the natnet crate), and garbage that must never panic.

use driver_natnet::wire::{self, BodySample, Frame, Incoming, Version};
use proptest::prelude::*;

const V3_1: Version = Version::new(3, 1, 0, 0);
const V4_0: Version = Version::new(4, 0, 0, 0);
const V4_1: Version = Version::new(4, 1, 0, 0);

fn body() -> BodySample {
    BodySample {
        id: 7,
        position: [0.1, 1.25, -0.5],
        orientation: [0.0, 0.0, 0.6, 0.8],
        mean_marker_error: 0.0003,
        tracking_valid: true,
    }
}

fn frame() -> Frame {
    Frame {
        frame_number: 4242,
        bodies: vec![body()],
        timestamp: 35.35,
        camera_mid_exposure: 111,
        transmit: 111,
        params: 0,
    }
}

/// protocols.md §4, FRAMEOFDATA in order; `sized` adds the 4.1 section sizes, the assets
/// section and the precision timestamp.
fn by_hand(sized: bool) -> Vec<u8> {
    let mut p = Vec::new();
    let i32le = |p: &mut Vec<u8>, v: i32| p.extend_from_slice(&v.to_le_bytes());
    let f32le = |p: &mut Vec<u8>, v: f32| p.extend_from_slice(&v.to_le_bytes());
    i32le(&mut p, 4242);
    let empty = |p: &mut Vec<u8>| {
        i32le(p, 0);
        if sized {
            i32le(p, 0);
        }
    };
    empty(&mut p); // marker sets
    empty(&mut p); // other markers
    i32le(&mut p, 1); // rigid bodies
    if sized {
        i32le(&mut p, 38);
    }
    let b = body();
    i32le(&mut p, b.id);
    for v in b.position.iter().chain(&b.orientation) {
        f32le(&mut p, *v);
    }
    f32le(&mut p, b.mean_marker_error);
    p.extend_from_slice(&1u16.to_le_bytes()); // params bit 0: tracking valid
    empty(&mut p); // skeletons
    if sized {
        empty(&mut p); // assets (4.1)
    }
    empty(&mut p); // labeled markers
    empty(&mut p); // force plates
    empty(&mut p); // devices
    p.extend_from_slice(&0u32.to_le_bytes()); // timecode
    p.extend_from_slice(&0u32.to_le_bytes()); // subframe
    p.extend_from_slice(&35.35f64.to_le_bytes());
    for _ in 0..3 {
        p.extend_from_slice(&111u64.to_le_bytes()); // mid-exposure, received, transmit
    }
    if sized {
        p.extend_from_slice(&[0; 8]); // precision timestamp
    }
    p.extend_from_slice(&0u16.to_le_bytes()); // params
    i32le(&mut p, 0); // eod
    let mut d = Vec::new();
    d.extend_from_slice(&7u16.to_le_bytes());
    d.extend_from_slice(&(p.len() as u16).to_le_bytes());
    d.extend_from_slice(&p);
    d
}

#[test]
fn rigid_body_entry_is_38_bytes_and_3x_layout_is_byte_exact() {
    let hand = by_hand(false);
    assert_eq!(wire::frame_datagram(&frame(), V3_1).unwrap(), hand);
    assert_eq!(wire::decode(&hand, V3_1).unwrap(), Incoming::Frame(frame()));
    // frame, marker sets, other markers, RB count, one RB, four empty sections, timecode,
    // timestamp, three u64 stamps, params, eod.
    assert_eq!(
        hand.len(),
        4 + (4 + 4 + 4 + 4 + 38 + 4 * 4 + 8 + 8 + 24 + 2 + 4)
    );
}

#[test]
fn layout_4_0_is_the_3x_frame() {
    let hand = by_hand(false);
    assert_eq!(wire::frame_datagram(&frame(), V4_0).unwrap(), hand);
    assert_eq!(wire::decode(&hand, V4_0).unwrap(), Incoming::Frame(frame()));
}

#[test]
fn layout_4_1_has_section_sizes_assets_and_precision() {
    let hand = by_hand(true);
    assert_eq!(wire::frame_datagram(&frame(), V4_1).unwrap(), hand);
    assert_eq!(wire::decode(&hand, V4_1).unwrap(), Incoming::Frame(frame()));
}

#[test]
fn a_frame_read_with_the_wrong_layout_is_refused_not_misread() {
    assert!(wire::decode(&by_hand(true), V3_1).is_err());
    assert!(wire::decode(&by_hand(false), V4_1).is_err());
    assert!(matches!(
        wire::decode(&by_hand(false), Version::new(2, 9, 0, 0)),
        Err(wire::DecodeError::UnsupportedVersion(_))
    ));
}

#[test]
fn tracking_valid_bit_and_models_changed_bit() {
    let mut f = frame();
    f.bodies[0].tracking_valid = false;
    f.params = wire::FRAME_MODELS_CHANGED;
    let Incoming::Frame(back) =
        wire::decode(&wire::frame_datagram(&f, V4_1).unwrap(), V4_1).unwrap()
    else {
        panic!("not a frame");
    };
    assert!(!back.bodies[0].tracking_valid);
    assert!(back.models_changed());
}

#[test]
fn implausible_bodies_are_refused() {
    let mut f = frame();
    f.bodies[0].orientation = [0.0, 0.0, 0.0, 3.0];
    let d = wire::frame_datagram(&f, V4_1).unwrap();
    assert!(matches!(
        wire::decode(&d, V4_1),
        Err(wire::DecodeError::Implausible { id: 7, .. })
    ));
    f.bodies[0].orientation = [0.0, 0.0, 0.0, 1.0];
    f.bodies[0].position = [f32::NAN, 0.0, 0.0];
    let d = wire::frame_datagram(&f, V4_1).unwrap();
    assert!(wire::decode(&d, V4_1).is_err());
}

#[test]
fn serverinfo_is_279_bytes_and_modeldef_names_bodies_in_every_version() {
    let info = wire::ServerDescription {
        app_name: "Motive".into(),
        app_version: Version::new(3, 1, 2, 1),
        natnet_version: V4_1,
        high_res_clock_frequency: 10_000_000,
        data_port: 1511,
        multicast: true,
        multicast_group: wire::MULTICAST_GROUP,
    };
    let d = wire::serverinfo_datagram(&info);
    assert_eq!(d.len(), 4 + 279);
    assert_eq!(&d[..4], &[1, 0, 23, 1]); // id 1, 279 bytes
    assert_eq!(&d[4 + 260..4 + 264], &[4, 1, 0, 0]); // NatNet version at 260
    assert_eq!(
        wire::decode(&d, Version::new(0, 0, 0, 0)).unwrap(),
        Incoming::ServerInfo(info)
    );
    let bodies = vec![
        wire::BodyDescription {
            name: "pin".into(),
            id: 1,
            parent_id: -1,
            offset: [0.0; 3],
        },
        wire::BodyDescription {
            name: "stick".into(),
            id: 2,
            parent_id: -1,
            offset: [0.0, 0.01, 0.0],
        },
    ];
    for v in [V3_1, V4_0, V4_1] {
        let d = wire::modeldef_datagram(&bodies, v).unwrap();
        assert_eq!(
            wire::decode(&d, v).unwrap(),
            Incoming::ModelDef(bodies.clone()),
            "{v}"
        );
    }
}

#[test]
fn connect_carries_the_requested_bitstream() {
    let d = wire::connect_datagram(Some(V3_1));
    assert_eq!(d.len(), 4 + 270);
    assert_eq!(wire::connect_requested_version(&d), Some(V3_1));
    assert_eq!(
        wire::connect_requested_version(&wire::connect_datagram(None)),
        None
    );
}

fn arb_body() -> impl Strategy<Value = BodySample> {
    (
        any::<i32>(),
        prop::array::uniform3(-10.0f32..10.0),
        prop::array::uniform4(-1.0f32..1.0),
        any::<bool>(),
    )
        .prop_filter_map("unit quaternion", |(id, position, q, valid)| {
            let n = q.iter().map(|v| v * v).sum::<f32>().sqrt();
            (n > 0.1).then(|| BodySample {
                id,
                position,
                orientation: q.map(|v| v / n),
                mean_marker_error: 0.001,
                tracking_valid: valid,
            })
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn frames_round_trip_in_every_layout(
        n in any::<i32>(),
        bodies in prop::collection::vec(arb_body(), 0..8),
        ts in 0.0f64..1e6,
        params in 0u16..4,
        v in prop::sample::select(vec![V3_1, V4_0, V4_1]),
    ) {
        let f = Frame { frame_number: n, bodies, timestamp: ts, camera_mid_exposure: 5, transmit: 5, params };
        let d = wire::frame_datagram(&f, v).unwrap();
        prop_assert_eq!(wire::decode(&d, v).unwrap(), Incoming::Frame(f));
    }

    #[test]
    fn garbage_never_panics(
        bytes in prop::collection::vec(any::<u8>(), 0..600),
        v in prop::sample::select(vec![V3_1, V4_0, V4_1, Version::new(9, 9, 0, 0)]),
    ) {
        let _ = wire::decode(&bytes, v);
        // The same garbage behind each known header.
        for id in [1u16, 5, 7] {
            let mut d = id.to_le_bytes().to_vec();
            d.extend_from_slice(&(bytes.len() as u16).to_le_bytes());
            d.extend_from_slice(&bytes);
            let _ = wire::decode(&d, v);
        }
    }

    #[test]
    fn truncated_or_flipped_frames_never_panic(
        cut in 0usize..200,
        flip in 0usize..200,
        bit in 0u8..8,
        v in prop::sample::select(vec![V3_1, V4_0, V4_1]),
    ) {
        let d = wire::frame_datagram(&frame(), v).unwrap();
        let _ = wire::decode(&d[..cut.min(d.len())], v);
        let mut m = d.clone();
        let i = flip % m.len();
        m[i] ^= 1 << bit;
        let _ = wire::decode(&m, v);
    }
}
