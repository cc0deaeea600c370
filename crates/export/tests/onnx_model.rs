//! The ONNX writer without Python (issue 24): the structure of every method's model
//! (inputs, outputs, opset, metadata, every node's inputs defined before use), its
//! numbers (a small interpreter of the ops the export uses, run against the Rust policy:
//! the mean and the next GRU state), and golden hashes of the bytes for the checkpoints
//! the Python tests check in onnxruntime (`reppo.write_init_checkpoint`).

use prost::Message;
use reppo_export::proto::{dimension, AttributeProto, ModelProto, NodeProto, TensorProto};
use reppo_nn::{ActorCritic, StepWorkspace};
use reppo_ppo::{checkpoint, Method, TrainConfig};
use reppo_sim::{ScenarioKind, SimConfig};
use std::collections::HashMap;

/// A checkpoint as `reppo.write_init_checkpoint(method, seed, "b", separate_critic)`
/// writes it: a fresh network with every parameter nudged.
fn init_checkpoint(method: Method, seed: u64, separate: bool) -> checkpoint::Checkpoint {
    init_checkpoint_in(
        method,
        seed,
        separate,
        SimConfig::for_scenario(ScenarioKind::B),
    )
}

/// [`init_checkpoint`] for a network of world `sim`.
fn init_checkpoint_in(
    method: Method,
    seed: u64,
    separate: bool,
    sim: SimConfig,
) -> checkpoint::Checkpoint {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("init.safetensors");
    reppo_ppo::checkpoint::write_perturbed_init(&path, method, seed, sim, separate).unwrap();
    checkpoint::load(&path).unwrap()
}

/// RE-PPO in [`b_with_map`] with OMI's `map` option: the window through its own MLP.
fn map_body_checkpoint(seed: u64) -> checkpoint::Checkpoint {
    let mut cfg = TrainConfig {
        method: Method::RE_PPO,
        seed,
        sim: b_with_map(),
        ..TrainConfig::default()
    };
    let mut net = cfg.net_spec();
    net.body
        .options
        .insert("map".into(), serde_json::json!([16, 8]));
    cfg.net = Some(net);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("init.safetensors");
    reppo_ppo::checkpoint::write_perturbed_init_of(&path, &cfg).unwrap();
    checkpoint::load(&path).unwrap()
}

/// Scenario B with the map observation (`[map]`): the window is read with the state.
fn b_with_map() -> SimConfig {
    let mut sim = SimConfig::for_scenario(ScenarioKind::B);
    sim.map = Some(reppo_sim::map::MapObsConfig::default());
    sim
}

#[derive(Clone, Debug)]
struct T {
    shape: Vec<usize>,
    v: Vec<f32>,
}

fn attr<'a>(n: &'a NodeProto, name: &str) -> Option<&'a AttributeProto> {
    n.attribute.iter().find(|a| a.name == name)
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Runs the graph on `inputs`; every node's inputs must already be defined.
fn run(m: &ModelProto, inputs: &[(&str, T)]) -> HashMap<String, T> {
    let g = m.graph.as_ref().unwrap();
    let mut f: HashMap<String, T> = inputs
        .iter()
        .map(|(k, t)| (k.to_string(), t.clone()))
        .collect();
    let mut ints: HashMap<String, Vec<i64>> = HashMap::new();
    let le32 = |t: &TensorProto| -> Vec<f32> {
        t.raw_data
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    for t in &g.initializer {
        if t.data_type == 7 {
            let v = t
                .raw_data
                .chunks(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            ints.insert(t.name.clone(), v);
        } else {
            assert_eq!(t.data_type, 1, "{}: float initializers only", t.name);
            let shape: Vec<usize> = t.dims.iter().map(|&d| d as usize).collect();
            let v = le32(t);
            assert_eq!(v.len(), shape.iter().product::<usize>(), "{}", t.name);
            f.insert(t.name.clone(), T { shape, v });
        }
    }
    for n in &g.node {
        let get = |i: usize| -> &T {
            f.get(&n.input[i])
                .unwrap_or_else(|| panic!("{} reads {} before it is defined", n.name, n.input[i]))
        };
        let ints_of = |i: usize| -> &Vec<i64> {
            ints.get(&n.input[i])
                .unwrap_or_else(|| panic!("{} reads {}", n.name, n.input[i]))
        };
        let out = match n.op_type.as_str() {
            "Gemm" => {
                assert_eq!(attr(n, "transB").map(|a| a.i), Some(1));
                let (a, b) = (get(0), get(1));
                let (rows, k, cols) = (a.shape[0], a.shape[1], b.shape[0]);
                assert_eq!(b.shape[1], k, "{}", n.name);
                let c = n.input.get(2).map(|_| get(2));
                let mut v = vec![0.0f32; rows * cols];
                for r in 0..rows {
                    for j in 0..cols {
                        let mut s = c.map_or(0.0, |c| c.v[j]);
                        for q in 0..k {
                            s += a.v[r * k + q] * b.v[j * k + q];
                        }
                        v[r * cols + j] = s;
                    }
                }
                T {
                    shape: vec![rows, cols],
                    v,
                }
            }
            "Relu" | "Tanh" => {
                let x = get(0).clone();
                let op = if n.op_type == "Relu" {
                    |z: f32| z.max(0.0)
                } else {
                    f32::tanh
                };
                T {
                    shape: x.shape,
                    v: x.v.into_iter().map(op).collect(),
                }
            }
            "Identity" => get(0).clone(),
            "Slice" => {
                let x = get(0);
                let (lo, hi) = (ints_of(1)[0] as usize, ints_of(2)[0] as usize);
                assert_eq!(ints_of(3), &vec![1]);
                let (rows, cols) = (x.shape[0], x.shape[1]);
                let v = (0..rows)
                    .flat_map(|r| x.v[r * cols + lo..r * cols + hi].to_vec())
                    .collect();
                T {
                    shape: vec![rows, hi - lo],
                    v,
                }
            }
            "Concat" => {
                assert_eq!(attr(n, "axis").map(|a| a.i), Some(1));
                let parts: Vec<&T> = (0..n.input.len()).map(get).collect();
                let rows = parts[0].shape[0];
                let v = (0..rows)
                    .flat_map(|r| {
                        parts
                            .iter()
                            .flat_map(|p| p.v[r * p.shape[1]..(r + 1) * p.shape[1]].to_vec())
                            .collect::<Vec<f32>>()
                    })
                    .collect();
                T {
                    shape: vec![rows, parts.iter().map(|p| p.shape[1]).sum()],
                    v,
                }
            }
            "Softmax" => {
                let x = get(0);
                let cols = x.shape[1];
                let mut v = x.v.clone();
                for row in v.chunks_mut(cols) {
                    let m = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                    let s: f32 = row.iter().map(|z| (z - m).exp()).sum();
                    row.iter_mut().for_each(|z| *z = (*z - m).exp() / s);
                }
                T {
                    shape: x.shape.clone(),
                    v,
                }
            }
            "Mul" => {
                // [N, 1] * [N, F]: the attention weight of each row.
                let (a, b) = (get(0), get(1));
                assert_eq!(a.shape[1], 1);
                let cols = b.shape[1];
                let v = (0..b.v.len()).map(|i| a.v[i / cols] * b.v[i]).collect();
                T {
                    shape: b.shape.clone(),
                    v,
                }
            }
            "Unsqueeze" => {
                assert_eq!(ints_of(1), &vec![0]);
                let x = get(0);
                let mut shape = vec![1];
                shape.extend(&x.shape);
                T {
                    shape,
                    v: x.v.clone(),
                }
            }
            "Squeeze" => {
                assert_eq!(ints_of(1), &vec![0]);
                let x = get(0);
                assert_eq!(x.shape[0], 1);
                T {
                    shape: x.shape[1..].to_vec(),
                    v: x.v.clone(),
                }
            }
            "GRU" => {
                assert_eq!(attr(n, "linear_before_reset").map(|a| a.i), Some(1));
                let (x, w, r, b) = (get(0), get(1), get(2), get(3));
                assert!(n.input[4].is_empty(), "no sequence lengths");
                let h0 = get(5);
                let hs = attr(n, "hidden_size").unwrap().i as usize;
                let (rows, inp) = (x.shape[1], x.shape[2]);
                let mut h1 = vec![0.0f32; rows * hs];
                for row in 0..rows {
                    let xr = &x.v[row * inp..(row + 1) * inp];
                    let hr = &h0.v[row * hs..(row + 1) * hs];
                    // Gate g (0 z, 1 r, 2 h), unit u: input and recurrent parts with biases.
                    let wx = |g: usize, u: usize| -> f32 {
                        let k = g * hs + u;
                        b.v[k] + (0..inp).map(|q| w.v[k * inp + q] * xr[q]).sum::<f32>()
                    };
                    let rh = |g: usize, u: usize| -> f32 {
                        let k = g * hs + u;
                        b.v[3 * hs + k] + (0..hs).map(|q| r.v[k * hs + q] * hr[q]).sum::<f32>()
                    };
                    for u in 0..hs {
                        let z = sigmoid(wx(0, u) + rh(0, u));
                        let rr = sigmoid(wx(1, u) + rh(1, u));
                        let c = (wx(2, u) + rr * rh(2, u)).tanh();
                        h1[row * hs + u] = (1.0 - z) * c + z * hr[u];
                    }
                }
                f.insert(
                    n.output[0].clone(),
                    T {
                        shape: vec![1, 1, rows, hs],
                        v: h1.clone(),
                    },
                );
                T {
                    shape: vec![1, rows, hs],
                    v: h1,
                }
            }
            other => panic!("op {other} has no interpreter here: add it to this test"),
        };
        let name = n.output.last().unwrap().clone();
        f.insert(name, out);
    }
    f
}

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The model's bytes with the version fields blanked, so the golden holds across
/// releases.
fn versionless(mut m: ModelProto) -> Vec<u8> {
    m.producer_version.clear();
    for p in &mut m.metadata_props {
        if p.key == "reppo_version" {
            p.value.clear();
        }
    }
    m.encode_to_vec()
}

fn cases() -> Vec<(Method, bool)> {
    let mut v: Vec<(Method, bool)> = Method::every().map(|m| (m, false)).collect();
    v.push((Method::RE_PPO, true));
    v
}

#[test]
fn every_methods_model_is_well_formed_and_computes_the_rust_policy() {
    let mut all: Vec<_> = cases().into_iter().map(|(m, s)| (m, s, false)).collect();
    // A map-reading pilot exports like every other: its observation is wider.
    all.extend([(Method::RE_PPO, false, true), (Method::PPO, false, true)]);
    // And one whose OMI reads the window through its own MLP (the `map` option).
    let map_body = all.len();
    all.push((Method::RE_PPO, false, true));
    for (case, (method, separate, map)) in all.into_iter().enumerate() {
        let ck = if case == map_body {
            let ck = map_body_checkpoint(7);
            assert!(ck.model.tensor("map.0.weight").is_some());
            ck
        } else if map {
            init_checkpoint_in(method, 7, separate, b_with_map())
        } else {
            init_checkpoint(method, 7, separate)
        };
        if map {
            assert_eq!(ck.model.obs_dim(), 60 + 4 + 324, "{method}");
        }
        let bytes = reppo_export::to_onnx(&ck).unwrap();
        let m = ModelProto::decode(bytes.as_slice()).unwrap();
        assert_eq!(m.opset_import[0].version, reppo_export::OPSET);
        assert_eq!(m.ir_version, 8);
        let g = m.graph.as_ref().unwrap();
        let names = |v: &[reppo_export::proto::ValueInfoProto]| -> Vec<String> {
            v.iter().map(|x| x.name.clone()).collect()
        };
        let model: &ActorCritic<f32> = &ck.model;
        let ahs = model.actor_hidden_size();
        let memory = ahs > 0;
        assert_eq!(
            names(&g.input),
            if memory {
                vec!["obs", "h"]
            } else {
                vec!["obs"]
            },
            "{method}"
        );
        assert_eq!(
            names(&g.output),
            if memory {
                vec!["mean", "log_std", "h_out"]
            } else {
                vec!["mean", "log_std"]
            },
            "{method}"
        );
        let dims = |i: usize| -> Vec<Option<i64>> {
            let t = g.input[i]
                .r#type
                .as_ref()
                .unwrap()
                .tensor_type
                .as_ref()
                .unwrap();
            t.shape
                .as_ref()
                .unwrap()
                .dim
                .iter()
                .map(|d| match d.value.as_ref().unwrap() {
                    dimension::Value::DimValue(v) => Some(*v),
                    dimension::Value::DimParam(p) => {
                        assert_eq!(p, "N");
                        None
                    }
                })
                .collect()
        };
        assert_eq!(dims(0), vec![None, Some(model.obs_dim() as i64)]);
        if memory {
            assert_eq!(dims(1), vec![None, Some(ahs as i64)]);
        }
        let meta: HashMap<&str, &str> = m
            .metadata_props
            .iter()
            .map(|p| (p.key.as_str(), p.value.as_str()))
            .collect();
        assert_eq!(meta["method"], method.name());
        assert_eq!(meta["obs_mode"], ck.config.net_spec().obs_mode.name());
        assert!(TrainConfig::from_toml(meta["train_config"]).is_ok());

        // The numbers: three rows of observations and states against the Rust policy.
        let n = 3;
        let (od, hs, a) = (model.obs_dim(), model.hidden_size(), model.action_dim());
        let obs: Vec<f32> = (0..n * od)
            .map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0)
            .collect();
        let h: Vec<f32> = (0..n * hs)
            .map(|i| ((i * 13 % 29) as f32 / 29.0) - 0.5)
            .collect();
        let mut inputs = vec![(
            "obs",
            T {
                shape: vec![n, od],
                v: obs.clone(),
            },
        )];
        if memory {
            let actor_h: Vec<f32> = (0..n)
                .flat_map(|i| h[i * hs..i * hs + ahs].to_vec())
                .collect();
            inputs.push((
                "h",
                T {
                    shape: vec![n, ahs],
                    v: actor_h,
                },
            ));
        }
        let got = run(&m, &inputs);
        let mut h_next = h.clone();
        let (mut mean, mut value) = (vec![0.0f32; n * a], vec![0.0f32; n]);
        model.step(
            &obs,
            &mut h_next,
            n,
            &mut mean,
            &mut value,
            &mut StepWorkspace::default(),
        );
        let close = |x: &[f32], y: &[f32], what: &str| {
            assert_eq!(x.len(), y.len(), "{method} {what}");
            for (p, q) in x.iter().zip(y) {
                assert!(
                    (p - q).abs() <= 1e-4 * (1.0 + q.abs()),
                    "{method} {what}: {p} vs {q}"
                );
            }
        };
        close(&got["mean"].v, &mean, "mean");
        close(&got["log_std"].v, model.log_std(), "log_std");
        if memory {
            let want: Vec<f32> = (0..n)
                .flat_map(|i| h_next[i * hs..i * hs + ahs].to_vec())
                .collect();
            close(&got["h_out"].v, &want, "h_out");
        }
    }
}

/// Golden hashes of the exported bytes (version fields blanked) of checkpoints made as
/// `crates/python/tests/test_onnx.py` makes the ones it checks in onnxruntime
/// (`write_perturbed_init`, seed 3 here): a change of the export shows here without
/// Python. Update them only with those tests passing.
#[test]
fn exported_bytes_match_their_pinned_hashes() {
    let mut got = Vec::new();
    for (method, separate) in cases() {
        let ck = init_checkpoint(method, 3, separate);
        let m = ModelProto::decode(reppo_export::to_onnx(&ck).unwrap().as_slice()).unwrap();
        got.push((
            format!("{method}{}", if separate { "+separate" } else { "" }),
            fnv(&versionless(m)),
        ));
    }
    let want: Vec<(String, u64)> = [
        ("re-ppo", 2464074775008964181),
        ("omi-ppo", 4305323207053224903),
        ("drpar-ppo", 7834948827132731357),
        ("ppo", 13249346699635605684),
        ("re-ppo-attn", 14574994570911889299),
        ("re-ppo+separate", 12046759591549463620),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    assert_eq!(got, want, "the exported bytes changed");
}

/// Issue 23: checkpoints written by commit 0ac7876 (the run crate's fixtures) still
/// export, to a model whose observation input is the width of the world they trained in,
/// and to pinned bytes.
#[test]
fn checkpoints_of_0ac7876_still_export() {
    let mut got = Vec::new();
    for name in ["ppo", "re-ppo"] {
        let path = format!(
            "{}/../run/tests/fixtures/runs-0ac7876/{name}/checkpoints/latest.safetensors",
            env!("CARGO_MANIFEST_DIR")
        );
        let ck = checkpoint::load(std::path::Path::new(&path)).unwrap();
        let bytes = reppo_export::to_onnx(&ck).unwrap();
        let m = ModelProto::decode(bytes.as_slice()).unwrap();
        let obs_dim = ck.config.sim.spec(ck.config.net_spec().obs_mode).obs_dim() as i64;
        let g = m.graph.as_ref().unwrap();
        let t = g.input[0]
            .r#type
            .as_ref()
            .unwrap()
            .tensor_type
            .as_ref()
            .unwrap();
        let dims: Vec<Option<i64>> = t
            .shape
            .as_ref()
            .unwrap()
            .dim
            .iter()
            .map(|d| match d.value.as_ref().unwrap() {
                dimension::Value::DimValue(v) => Some(*v),
                dimension::Value::DimParam(_) => None,
            })
            .collect();
        assert_eq!(dims, vec![None, Some(obs_dim)], "{name}");
        got.push((name, fnv(&versionless(m))));
    }
    // Pinned when this test was written (3ab605e); a change to the exporter that moves
    // these must say why.
    assert_eq!(
        got,
        [
            ("ppo", 1255496781240207060),
            ("re-ppo", 4980269601199210041)
        ]
    );
}
