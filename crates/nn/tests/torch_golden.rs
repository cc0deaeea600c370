//! Matches reppo-nn against PyTorch golden values written by `bench/pytorch/golden.py`:
//! outputs of a sequence batch with episode starts, gradients of a fixed scalar loss
//! (BPTT through `nn.GRU`), and parameters after 3 `torch.optim.Adam` steps.

use reppo_nn::{ActorCritic, Adam, BodyScalar, NetConfig, Real, SeqCache};
use serde_json::Value;
use std::collections::BTreeMap;

struct Golden {
    config: NetConfig,
    t: usize,
    b: usize,
    v: Value,
}

/// The golden files `bench/pytorch/golden.py` writes, one per body configuration.
const GOLDENS: [(&str, &str); 4] = [
    ("omi", include_str!("data/torch_golden_omi.json")),
    (
        "omi-attention",
        include_str!("data/torch_golden_omi-attention.json"),
    ),
    ("mlp", include_str!("data/torch_golden_mlp.json")),
    // OMI with its own map MLP (the `map` option).
    ("omi-map", include_str!("data/torch_golden_omi-map.json")),
];

fn golden(text: &str) -> Golden {
    let v: Value = serde_json::from_str(text).expect("golden JSON");
    let config: NetConfig = serde_json::from_value(v["config"].clone()).expect("config");
    let t = v["t"].as_u64().unwrap() as usize;
    let b = v["b"].as_u64().unwrap() as usize;
    Golden { config, t, b, v }
}

fn vec_of<T: Real>(v: &Value) -> Vec<T> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| T::from_f64(x.as_f64().unwrap()))
        .collect()
}

fn named(v: &Value) -> BTreeMap<String, Vec<f64>> {
    v.as_object()
        .unwrap()
        .iter()
        .map(|(k, x)| (k.clone(), vec_of(x)))
        .collect()
}

/// Writes torch tensors into the flat buffer by name; every name must match both ways.
fn load<T: BodyScalar>(net: &mut ActorCritic<T>, tensors: &BTreeMap<String, Vec<f64>>) {
    let table = net.tensors().to_vec();
    assert_eq!(
        table.len(),
        tensors.len(),
        "tensor count differs from torch's state_dict"
    );
    for ti in table {
        let src = tensors
            .get(&ti.name)
            .unwrap_or_else(|| panic!("torch has no {}", ti.name));
        assert_eq!(src.len(), ti.len(), "{}", ti.name);
        for (d, s) in net.params_mut()[ti.range()].iter_mut().zip(src) {
            *d = T::from_f64(*s);
        }
    }
}

fn assert_close<T: Real>(what: &str, got: &[T], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let err = (g.to_f64() - w).abs() / w.abs().max(1.0);
        assert!(err <= tol, "{what}[{i}]: {g} vs torch {w} (err {err:e})");
    }
}

/// Forward, loss gradient and Adam steps in precision `T`, compared at tolerance `tol`.
fn check<T: BodyScalar>(name: &str, text: &str, tol: f64) {
    let g = golden(text);
    let (t, b) = (g.t, g.b);
    let mut net = ActorCritic::<T>::new(&g.config, 0).unwrap();
    load(&mut net, &named(&g.v["params"]));
    let obs: Vec<T> = vec_of(&g.v["obs"]);
    let h0: Vec<T> = vec_of(&g.v["h0"]);
    let starts: Vec<T> = vec_of(&g.v["starts"]);
    let (c1, c2, c3): (Vec<T>, Vec<T>, Vec<T>) =
        (vec_of(&g.v["c1"]), vec_of(&g.v["c2"]), vec_of(&g.v["c3"]));

    let mut cache = SeqCache::default();
    net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
    eprintln!("{name}");
    assert_close("means", cache.means(), &vec_of::<f64>(&g.v["means"]), tol);
    assert_close(
        "values",
        cache.values(),
        &vec_of::<f64>(&g.v["values"]),
        tol,
    );
    assert_close(
        "final_hidden",
        net.final_hidden(&cache),
        &vec_of::<f64>(&g.v["final_hidden"]),
        tol,
    );

    let mut grads = vec![T::ZERO; net.num_params()];
    net.backward_seq(&mut cache, &c1, &c2, &c3, &mut grads);
    let want_grads = named(&g.v["grads"]);
    for ti in net.tensors() {
        assert_close(
            &format!("grad {}", ti.name),
            &grads[ti.range()],
            &want_grads[&ti.name],
            tol,
        );
    }

    let adam = &g.v["adam"];
    let mut opt = Adam::<T>::new(net.num_params(), adam["lr"].as_f64().unwrap());
    for _ in 0..adam["steps"].as_u64().unwrap() {
        grads.fill(T::ZERO);
        net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
        net.backward_seq(&mut cache, &c1, &c2, &c3, &mut grads);
        opt.step(net.params_mut(), &grads);
    }
    let want_params = named(&adam["params"]);
    for ti in net.tensors().to_vec() {
        assert_close(
            &format!("adam {}", ti.name),
            &net.params()[ti.range()],
            &want_params[&ti.name],
            tol,
        );
    }
}

#[test]
fn torch_golden_matches_in_f64() {
    for (name, text) in GOLDENS {
        check::<f64>(name, text, 1e-10);
    }
}

#[test]
fn torch_golden_matches_in_f32() {
    for (name, text) in GOLDENS {
        check::<f32>(name, text, 2e-5);
    }
}

/// Listing a body in `bench/pytorch/golden.py` is part of adding it: every built-in
/// kind has a golden file.
#[test]
fn every_built_in_body_has_a_torch_golden() {
    for e in reppo_nn::body::builtin_entries() {
        assert!(
            GOLDENS
                .iter()
                .any(|(_, t)| golden(t).config.body.kind == e.kind),
            "no PyTorch golden for body `{}`",
            e.kind
        );
    }
}
