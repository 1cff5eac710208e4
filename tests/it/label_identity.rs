//! The speed-ups of labelling change no label: the embedded validation split's 45 objects
//! (316 800 candidates) labelled by the library now hash, candidate by candidate, to what the
//! binary of commit 7bfd00b wrote before them (tests/fixtures/labels_7bfd00b_val.digest, made
//! by tests/oracles/label_digest.py from its label files). Every outcome field is compared bit
//! for bit, except the residual of a failed first IK solve (ik_failed at waypoint 0): where the
//! reach bound proves a solve cannot converge it is skipped and reports the bound instead.
//! The digest was made on an x86-64 CPU with FMA and AVX2 and without AVX-512; it holds as well
//! where matrixmultiply runs its AVX-512 kernel (the dev machine's), whose J Jᵀ sums the same
//! fused multiply-adds in the same order. On a CPU without FMA the old binary's labels
//! themselves would differ in their last bits, and this digest with them.

use mpao::pipeline::{Dataset, Decode, Decoder, SceneCache};
use mpao::split::{Split, Splits};
use serde_json::Value;
use std::collections::BTreeMap;

/// As tests/oracles/label_digest.py: keys sorted, integers as written, floats as IEEE bits.
fn canon(v: &Value) -> String {
    match v {
        Value::Bool(b) => b.to_string(),
        Value::Number(n) if n.is_u64() || n.is_i64() => n.to_string(),
        Value::Number(n) => format!("{:016x}", n.as_f64().unwrap().to_bits()),
        Value::String(s) => s.clone(),
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            format!("{{{}}}", keys.iter().map(|k| format!("{k}:{}", canon(&m[*k]))).collect::<Vec<_>>().join(","))
        }
        Value::Array(a) => format!("[{}]", a.iter().map(canon).collect::<Vec<_>>().join(",")),
        Value::Null => "null".into(),
    }
}

fn outcome_line(v: &Value) -> String {
    let f = &v["failure"];
    if f["reason"] == "ik_failed" && f["waypoint"] == 0 { "ik0".into() } else { canon(v) }
}

fn fnv(lines: impl Iterator<Item = String>) -> u64 {
    let mut h: u64 = 0xCBF29CE484222325;
    for line in lines {
        for b in line.bytes().chain(std::iter::once(b'\n')) {
            h = (h ^ b as u64).wrapping_mul(0x100000001B3);
        }
    }
    h
}

#[test]
fn labels_match_the_binary_before_the_speed_ups() {
    let root = crate::common::root();
    let want: BTreeMap<String, (usize, usize, u64)> =
        std::fs::read_to_string(root.join("tests/fixtures/labels_7bfd00b_val.digest"))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (
                    f[0].to_string(),
                    (f[1].parse().unwrap(), f[2].parse().unwrap(), u64::from_str_radix(f[3], 16).unwrap()),
                )
            })
            .collect();
    assert_eq!(want.len(), 45);
    let ds = Dataset::open(&root.join("assets/dataset")).unwrap();
    let d = Decode::preset(Decoder::Dense);
    let robots = d.robots().unwrap();
    let mut scenes = SceneCache::new(d.up);
    let mut seen = 0;
    let mut wrong = Vec::new();
    for item in ds.objects(Splits::Only(Split::Val)).unwrap() {
        let obj = ds.load_object(item).unwrap();
        let scene = scenes.scene(&ds, item.scene).unwrap();
        let stat = scene.without_part(&obj).unwrap();
        let l = d.label(&obj, scene, &stat, &robots).unwrap();
        let lines = l.candidates.iter().map(|c| outcome_line(&serde_json::to_value(&c.outcome).unwrap()));
        let got = (l.candidates.len(), l.successes, fnv(lines));
        let exp = want.get(&obj.id).unwrap_or_else(|| panic!("{} is not in the digest", obj.id));
        if got != *exp {
            wrong.push(format!("{}: {got:?}, before {exp:?}", obj.id));
        }
        seen += 1;
    }
    assert_eq!(seen, 45);
    assert!(wrong.is_empty(), "labels changed:\n{}", wrong.join("\n"));
}
