//! The decoder against cantools on real DBC files (opendbc's Ford `WheelSpeed` 535 and
//! Toyota `WHEEL_SPEEDS` 170, among others) and a synthetic one: every vector of
//! `data/vectors.json` (made by `data/make_vectors.py`) decodes to cantools' physical values.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use std::collections::BTreeMap;
use std::path::Path;

use itpms_can::Database;

#[test]
fn cantools_vectors_decode_to_the_same_values() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let vectors: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("vectors.json")).unwrap()).unwrap();
    let mut dbs = BTreeMap::new();
    let mut compared = BTreeMap::<String, usize>::new();
    let mut worst: f64 = 0.0;
    for v in &vectors {
        let dbc = v["dbc"].as_str().unwrap();
        let db = dbs
            .entry(dbc.to_string())
            .or_insert_with(|| Database::from_file(&dir.join(dbc)).unwrap());
        let id = v["id"].as_u64().unwrap() as u32;
        let m = db.message(id, v["extended"].as_bool().unwrap()).unwrap();
        assert_eq!(m.name, v["message"].as_str().unwrap());
        let data: Vec<u8> = (0..v["data"].as_str().unwrap().len() / 2)
            .map(|i| {
                u8::from_str_radix(&v["data"].as_str().unwrap()[2 * i..2 * i + 2], 16).unwrap()
            })
            .collect();
        let decoded = m.decode(&data);
        assert_eq!(decoded.short, 0);
        let ours: BTreeMap<&str, f64> = decoded
            .values
            .iter()
            .map(|(i, x)| (m.signals[*i].name.as_str(), *x))
            .collect();
        let theirs = v["signals"].as_object().unwrap();
        assert_eq!(ours.len(), theirs.len(), "{} {:?}", m.name, ours.keys());
        for (name, value) in theirs {
            let expected = value.as_f64().unwrap();
            let got = ours[name.as_str()];
            let err = (got - expected).abs() / expected.abs().max(1.0);
            worst = worst.max(err);
            assert!(err <= 1e-9, "{} {name}: {got} vs {expected}", m.name);
        }
        *compared.entry(format!("{dbc} {}", m.name)).or_default() += 1;
    }
    println!(
        "{} vectors, worst relative difference {worst:.1e}: {compared:?}",
        vectors.len()
    );
    assert!(compared.contains_key("ford_lincoln_base_pt.dbc WheelSpeed"));
    assert!(compared.contains_key("toyota_2017.dbc WHEEL_SPEEDS"));
}

/// Every message of the real Ford DBC parses; extended identifiers are there.
#[test]
fn the_ford_database_parses_whole() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let db = Database::from_file(&dir.join("ford_lincoln_base_pt.dbc")).unwrap();
    let extended = db.messages().iter().filter(|m| m.extended).count();
    println!("{} messages, {extended} extended", db.messages().len());
    assert!(db.messages().len() > 100 && extended > 0);
    let e = Database::parse("BO_ 1 X: 8 Y\n SG_ S : 0|0@1+ (1,0) [0|0] \"\" Z\n").unwrap_err();
    assert!(e.to_string().contains("length 0"), "{e}");
}
