//! The model loader never panics: any bytes as a description, and the random-init GRU's real
//! description with one field replaced by an arbitrary value, give a model or an error naming
//! the description; a model that loads runs (every frame in gives one frame of logits out).
//! (The cargo-fuzz target `fuzz/fuzz_targets/acoustic_model.rs` is the longer run.)

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;
use serde_json::Value;
use xsheet_acoustic::Network;

fn gru() -> &'static (Value, Vec<u8>) {
    static GRU: OnceLock<(Value, Vec<u8>)> = OnceLock::new();
    GRU.get_or_init(|| {
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let text = std::fs::read_to_string(data.join("random-gru.json")).expect("json");
        let bin = std::fs::read(data.join("random-gru.bin")).expect("bin");
        (serde_json::from_str(&text).expect("json"), bin)
    })
}

fn load(text: &[u8]) -> Result<Network, xsheet_acoustic::Error> {
    let bin = &gru().1;
    Network::from_bytes(Path::new("fuzz.json"), text, |_| Ok(bin.clone()))
}

fn runs(mut net: Network) {
    let mut n = 0;
    for _ in 0..6 {
        net.push(&[0.25f32; 40], |_| n += 1);
    }
    net.finish(|_| n += 1);
    assert_eq!(n, 6);
}

fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        any::<i64>().prop_map(Value::from),
        (0u64..1000).prop_map(Value::from),
        any::<f64>().prop_map(Value::from),
        "[a-z0-9]{0,8}".prop_map(Value::from),
        Just(Value::Null),
        prop::collection::vec(0u64..500, 0..4).prop_map(Value::from),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn any_bytes_are_refused_by_name(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        match load(&bytes) {
            Ok(net) => runs(net),
            Err(e) => prop_assert!(e.to_string().contains("fuzz.json"), "{}", e),
        }
    }

    #[test]
    fn one_field_changed_gives_a_model_or_an_error(
        layer in 0usize..5,
        field in prop::sample::select(vec!["in", "out", "kernel", "dilation", "right", "dim", "hidden", "type"]),
        param in prop::sample::select(vec!["weight", "bias", "w_ih", "w_hh", "b_ih", "b_hh", "gain"]),
        which in 0usize..4,
        v in value(),
    ) {
        let mut desc = gru().0.clone();
        match which {
            0 => desc["layers"][layer][field] = v,
            1 => desc["layers"][layer]["params"][param]["offset"] = v,
            2 => desc["layers"][layer]["params"][param]["shape"] = v,
            _ => desc["right_context"] = v,
        }
        let text = serde_json::to_vec(&desc).expect("json");
        match load(&text) {
            Ok(net) => runs(net),
            Err(e) => prop_assert!(e.to_string().contains("fuzz.json"), "{}", e),
        }
    }
}
