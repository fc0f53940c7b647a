//! Property tests of the b-CAP codec: every VARIANT type round-trips, nested arrays included,
//! and no input (truncated, mangled or random) makes the decoder panic.

use driver_bcap::protocol::{Array, Packet, Variant, frame_len};
use proptest::prelude::*;

fn finite_f64() -> impl Strategy<Value = f64> {
    prop::num::f64::NORMAL | prop::num::f64::ZERO | prop::num::f64::SUBNORMAL
}

fn finite_f32() -> impl Strategy<Value = f32> {
    prop::num::f32::NORMAL | prop::num::f32::ZERO
}

fn scalar() -> impl Strategy<Value = Variant> {
    prop_oneof![
        Just(Variant::Empty),
        any::<i16>().prop_map(Variant::I2),
        any::<i32>().prop_map(Variant::I4),
        finite_f32().prop_map(Variant::R4),
        finite_f64().prop_map(Variant::R8),
        any::<i64>().prop_map(Variant::Cy),
        finite_f64().prop_map(Variant::Date),
        ".{0,12}".prop_map(Variant::Bstr),
        any::<i32>().prop_map(Variant::Error),
        any::<bool>().prop_map(Variant::Bool),
        any::<u8>().prop_map(Variant::Ui1),
        any::<u16>().prop_map(Variant::Ui2),
        any::<u32>().prop_map(Variant::Ui4),
        any::<i64>().prop_map(Variant::I8),
        any::<u64>().prop_map(Variant::Ui8),
    ]
}

fn typed_array() -> impl Strategy<Value = Variant> {
    let n = 0..6usize;
    prop_oneof![
        prop::collection::vec(any::<i16>(), n.clone()).prop_map(Array::I2),
        prop::collection::vec(any::<i32>(), n.clone()).prop_map(Array::I4),
        prop::collection::vec(finite_f32(), n.clone()).prop_map(Array::R4),
        prop::collection::vec(finite_f64(), n.clone()).prop_map(Array::R8),
        prop::collection::vec(any::<i64>(), n.clone()).prop_map(Array::Cy),
        prop::collection::vec(finite_f64(), n.clone()).prop_map(Array::Date),
        prop::collection::vec(".{0,6}", n.clone()).prop_map(Array::Bstr),
        prop::collection::vec(any::<i32>(), n.clone()).prop_map(Array::Error),
        prop::collection::vec(any::<bool>(), n.clone()).prop_map(Array::Bool),
        prop::collection::vec(any::<u8>(), n.clone()).prop_map(Array::Ui1),
        prop::collection::vec(any::<u16>(), n.clone()).prop_map(Array::Ui2),
        prop::collection::vec(any::<u32>(), n.clone()).prop_map(Array::Ui4),
        prop::collection::vec(any::<i64>(), n.clone()).prop_map(Array::I8),
        prop::collection::vec(any::<u64>(), n).prop_map(Array::Ui8),
    ]
    .prop_map(Variant::Array)
}

fn variant() -> impl Strategy<Value = Variant> {
    let leaf = prop_oneof![scalar(), typed_array()];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop::collection::vec(inner, 0..4).prop_map(Variant::variant_array)
    })
}

fn packet() -> impl Strategy<Value = Packet> {
    (
        any::<u16>(),
        any::<u16>(),
        any::<i32>(),
        prop::collection::vec(variant(), 0..4),
    )
        .prop_map(|(serial, reserve, id, args)| Packet {
            serial,
            reserve,
            id,
            args,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn packets_round_trip(p in packet()) {
        let bytes = p.encode().unwrap();
        prop_assert_eq!(frame_len(&bytes).unwrap(), Some(bytes.len()));
        prop_assert_eq!(&Packet::decode(&bytes).unwrap(), &p);
        let framed = p.encode_with_crc().unwrap();
        prop_assert_eq!(&Packet::decode_with_crc(&framed).unwrap(), &p);
    }

    #[test]
    fn truncation_is_an_error_not_a_panic(p in packet(), cut in any::<prop::sample::Index>()) {
        let bytes = p.encode().unwrap();
        let n = cut.index(bytes.len());
        prop_assert!(Packet::decode(&bytes[..n]).is_err());
        let _ = frame_len(&bytes[..n]);
    }

    #[test]
    fn mangled_packets_never_panic(p in packet(), flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let mut bytes = p.encode().unwrap();
        for (i, b) in flips {
            let i = i.index(bytes.len());
            bytes[i] = b;
        }
        let _ = Packet::decode(&bytes);
        let _ = Packet::decode_with_crc(&bytes);
        let _ = frame_len(&bytes);
    }

    #[test]
    fn random_bytes_never_panic(mut bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = Packet::decode(&bytes);
        // Give them a plausible header so the argument decoder is reached.
        if bytes.len() >= 16 {
            let n = bytes.len() as u32;
            bytes[0] = 1;
            bytes[1..5].copy_from_slice(&n.to_le_bytes());
            let last = bytes.len() - 1;
            bytes[last] = 4;
            let _ = Packet::decode(&bytes);
            let _ = Packet::decode_with_crc(&bytes);
        }
    }
}
