//! Trained policies as ONNX models, for game engines, robots and flight stacks without
//! Python: the actor of any method, built from a checkpoint.
//!
//! # The model
//! Opset 17, IR version 8, one graph named `reppo_actor`:
//!
//! | name | shape | |
//! |---|---|---|
//! | input `obs` | `[N, obs_dim]` float | the observation in the method's mode (`obs_mode` in the metadata) |
//! | input `h` | `[N, hidden]` float | memory methods only: the actor's GRU state (zeros at an episode's start; a network with `separate_critic` carries its critic's state after the actor's, which the export leaves out) |
//! | output `mean` | `[N, action_dim]` float | the action mean (what `reppo eval` flies) |
//! | output `log_std` | `[action_dim]` float | the Gaussian's log standard deviation (sample with it) |
//! | output `h_out` | `[N, hidden]` float | memory methods only: the next GRU state |
//!
//! `N` is a free axis (`dim_param = "N"`). The metadata (`metadata_props`) holds
//! `method`, `obs_mode`, `net_config` (JSON), `train_config` (TOML), `reppo_version`.
//!
//! Each linear layer is a `Gemm` (`transB = 1`, PyTorch's weight layout), activations are
//! `Relu` / `Tanh`, the OMI body `Slice`s the observation and `Concat`s its two feature
//! vectors, attention fusion is `Gemm`/`Tanh`/`Softmax`/`Mul`, and the GRU is ONNX's `GRU`
//! op with `linear_before_reset = 1` (PyTorch's convention), its gate blocks reordered
//! from PyTorch's `r, z, n` to ONNX's `z, r, h`. The Python tests run it in onnxruntime
//! against the Rust policy; `tests/onnx_model.rs` checks its structure, runs it in a small
//! interpreter of these ops against the Rust policy (no Python needed) and pins the
//! bytes' hashes.

pub mod proto;

use prost::Message;
use proto::*;
use reppo_nn::ActorCritic;
use reppo_ppo::checkpoint::Checkpoint;
use std::path::Path;

/// Opset of the exported models.
pub const OPSET: i64 = 17;

/// Why a policy could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A body kind without an ONNX form.
    #[error("the `{0}` body has no ONNX export (supported: omi, mlp)")]
    UnsupportedBody(String),
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] reppo_ppo::io::WriteError),
}

struct Builder<'a> {
    model: &'a ActorCritic<f32>,
    nodes: Vec<NodeProto>,
    inits: Vec<TensorProto>,
    count: usize,
}

fn attr_int(name: &str, v: i64) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        i: v,
        r#type: attr_type::INT,
        ..Default::default()
    }
}

fn value_info(name: &str, dims: &[Option<i64>], doc: &str) -> ValueInfoProto {
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TypeTensor {
                elem_type: data_type::FLOAT,
                shape: Some(TensorShapeProto {
                    dim: dims
                        .iter()
                        .map(|d| Dimension {
                            value: Some(match d {
                                Some(v) => dimension::Value::DimValue(*v),
                                None => dimension::Value::DimParam("N".into()),
                            }),
                        })
                        .collect(),
                }),
            }),
        }),
        doc_string: doc.into(),
    }
}

impl<'a> Builder<'a> {
    fn fresh(&mut self, base: &str) -> String {
        self.count += 1;
        format!("{base}_{}", self.count)
    }

    fn node(&mut self, op: &str, inputs: &[&str], attrs: Vec<AttributeProto>) -> String {
        let out = self.fresh(&op.to_lowercase());
        self.node_to(op, inputs, attrs, &out);
        out
    }

    fn node_to(&mut self, op: &str, inputs: &[&str], attrs: Vec<AttributeProto>, out: &str) {
        self.nodes.push(NodeProto {
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![out.to_string()],
            name: format!("{op}_{}", self.nodes.len()),
            op_type: op.into(),
            attribute: attrs,
            domain: String::new(),
        });
    }

    fn floats(&mut self, name: &str, dims: &[i64], v: &[f32]) -> String {
        self.inits.push(TensorProto {
            dims: dims.to_vec(),
            data_type: data_type::FLOAT,
            name: name.into(),
            raw_data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        });
        name.to_string()
    }

    fn ints(&mut self, base: &str, v: &[i64]) -> String {
        let name = self.fresh(base);
        self.inits.push(TensorProto {
            dims: vec![v.len() as i64],
            data_type: data_type::INT64,
            name: name.clone(),
            raw_data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        });
        name
    }

    /// A network tensor as an initializer under its PyTorch name.
    fn tensor(&mut self, name: &str) -> String {
        let t = self
            .model
            .tensor(name)
            .expect("a tensor of the network")
            .clone();
        let dims: Vec<i64> = t.shape.iter().map(|&d| d as i64).collect();
        let v = self.model.params()[t.range()].to_vec();
        self.floats(name, &dims, &v)
    }

    fn has(&self, name: &str) -> bool {
        self.model.tensor(name).is_some()
    }

    /// `Sequential(Linear, act, Linear, act, ...)` named `prefix.{0,2,..}`; `last_act`
    /// says whether the last layer has the activation.
    fn mlp(&mut self, prefix: &str, x: &str, act: &str, last_act: bool) -> String {
        let mut x = x.to_string();
        let mut i = 0;
        while self.has(&format!("{prefix}.{i}.weight")) {
            let w = self.tensor(&format!("{prefix}.{i}.weight"));
            let b = self.tensor(&format!("{prefix}.{i}.bias"));
            x = self.node("Gemm", &[&x, &w, &b], vec![attr_int("transB", 1)]);
            i += 2;
            if last_act || self.has(&format!("{prefix}.{i}.weight")) {
                x = self.node(act, &[&x], vec![]);
            }
        }
        x
    }

    fn slice(&mut self, x: &str, lo: i64, hi: i64) -> String {
        let (s, e, a) = (
            self.ints("starts", &[lo]),
            self.ints("ends", &[hi]),
            self.ints("axes", &[1]),
        );
        self.node("Slice", &[x, &s, &e, &a], vec![])
    }

    /// The attention fusion of two tokens (`reppo_nn::attention`).
    fn attention(&mut self, p: &str, s: &str) -> String {
        let w = self.tensor("fusion.proj.weight");
        let b = self.tensor("fusion.proj.bias");
        let v = self.tensor("fusion.score.weight");
        let mut scores = Vec::new();
        for tok in [p, s] {
            let z = self.node("Gemm", &[tok, &w, &b], vec![attr_int("transB", 1)]);
            let u = self.node("Tanh", &[&z], vec![]);
            scores.push(self.node("Gemm", &[&u, &v], vec![attr_int("transB", 1)]));
        }
        let logits = self.node(
            "Concat",
            &[&scores[0], &scores[1]],
            vec![attr_int("axis", 1)],
        );
        let a = self.node("Softmax", &[&logits], vec![attr_int("axis", 1)]);
        let ap = self.slice(&a, 0, 1);
        let as_ = self.slice(&a, 1, 2);
        let yp = self.node("Mul", &[&ap, p], vec![]);
        let ys = self.node("Mul", &[&as_, s], vec![]);
        self.node("Concat", &[&yp, &ys], vec![attr_int("axis", 1)])
    }

    /// ONNX's GRU on one step: `feat [N, in]`, `h [N, H]` -> the new state `[N, H]`.
    fn gru(&mut self, feat: &str, h: &str) -> String {
        let t = |n: &str| self.model.tensor(n).expect("gru tensor").clone();
        let (wi, wh, bi, bh) = (
            t("gru.weight_ih_l0"),
            t("gru.weight_hh_l0"),
            t("gru.bias_ih_l0"),
            t("gru.bias_hh_l0"),
        );
        let hs = wh.shape[1];
        let p = self.model.params();
        // PyTorch stacks r, z, n; ONNX z, r, h.
        let zrh = |v: &[f32], block: usize| -> Vec<f32> {
            [1usize, 0, 2]
                .iter()
                .flat_map(|&g| v[g * block..(g + 1) * block].to_vec())
                .collect()
        };
        let inp = wi.shape[1];
        let w = zrh(&p[wi.range()], hs * inp);
        let r = zrh(&p[wh.range()], hs * hs);
        let mut b = zrh(&p[bi.range()], hs);
        b.extend(zrh(&p[bh.range()], hs));
        let (hs_i, inp_i) = (hs as i64, inp as i64);
        let w = self.floats("gru.W", &[1, 3 * hs_i, inp_i], &w);
        let r = self.floats("gru.R", &[1, 3 * hs_i, hs_i], &r);
        let b = self.floats("gru.B", &[1, 6 * hs_i], &b);
        let zero = self.ints("axes", &[0]);
        let x = self.node("Unsqueeze", &[feat, &zero], vec![]);
        let h0 = self.node("Unsqueeze", &[h, &zero], vec![]);
        let (y, yh) = (self.fresh("gru_y"), self.fresh("gru_yh"));
        self.nodes.push(NodeProto {
            input: vec![x, w, r, b, String::new(), h0],
            output: vec![y, yh.clone()],
            name: "GRU".into(),
            op_type: "GRU".into(),
            attribute: vec![
                attr_int("hidden_size", hs_i),
                attr_int("linear_before_reset", 1),
            ],
            domain: String::new(),
        });
        self.node("Squeeze", &[&yh, &zero], vec![])
    }
}

/// The ONNX model of a checkpoint's actor (see the crate docs).
pub fn to_onnx(ck: &Checkpoint) -> Result<Vec<u8>, ExportError> {
    let model = &ck.model;
    let net = model.config();
    let kind = net.body.kind.as_str();
    if kind != "omi" && kind != "mlp" {
        return Err(ExportError::UnsupportedBody(kind.into()));
    }
    let (od, hs, a) = (
        model.obs_dim() as i64,
        model.actor_hidden_size() as i64,
        model.action_dim() as i64,
    );
    let mut b = Builder {
        model,
        nodes: Vec::new(),
        inits: Vec::new(),
        count: 0,
    };
    let feat = if kind == "mlp" {
        b.mlp("mlp", "obs", "Relu", true)
    } else {
        let rd = net.ray_dim as i64;
        let rays = b.slice("obs", 0, rd);
        let fused = if b.has("map.0.weight") {
            // OMI's `map` option: the window (the observation's tail) through its own MLP.
            let sd = od - net.map_dim as i64;
            let state = b.slice("obs", rd, sd);
            let window = b.slice("obs", sd, od);
            let p = b.mlp("perception", &rays, "Relu", true);
            let s = b.mlp("state", &state, "Relu", true);
            let m = b.mlp("map", &window, "Relu", true);
            b.node("Concat", &[&p, &s, &m], vec![attr_int("axis", 1)])
        } else {
            // (This order of nodes is the pinned exports'.)
            let state = b.slice("obs", rd, od);
            let p = b.mlp("perception", &rays, "Relu", true);
            let s = b.mlp("state", &state, "Relu", true);
            if b.has("fusion.proj.weight") {
                b.attention(&p, &s)
            } else {
                b.node("Concat", &[&p, &s], vec![attr_int("axis", 1)])
            }
        };
        let next = b.gru(&fused, "h");
        b.node_to("Identity", &[&next], vec![], "h_out");
        next
    };
    let mean = b.mlp("actor", &feat, "Tanh", false);
    b.node_to("Identity", &[&mean], vec![], "mean");
    // The parameter under another name: `log_std` is the output's.
    let t = model.tensor("log_std").expect("log_std").clone();
    let ls = b.floats(
        "log_std.param",
        &[t.len() as i64],
        &model.params()[t.range()],
    );
    b.node_to("Identity", &[&ls], vec![], "log_std");
    let mut inputs = vec![value_info(
        "obs",
        &[None, Some(od)],
        "the observation in the method's mode, [N, obs_dim]",
    )];
    let mut outputs = vec![
        value_info("mean", &[None, Some(a)], "the action mean, [N, action_dim]"),
        value_info(
            "log_std",
            &[Some(a)],
            "the Gaussian's log standard deviation, [action_dim]",
        ),
    ];
    if hs > 0 {
        inputs.push(value_info(
            "h",
            &[None, Some(hs)],
            "the GRU state, [N, hidden]; zeros at an episode's start",
        ));
        outputs.push(value_info(
            "h_out",
            &[None, Some(hs)],
            "the next GRU state, [N, hidden]",
        ));
    }
    let cfg = &ck.config;
    let meta = [
        ("method", cfg.method.name().to_string()),
        ("obs_mode", cfg.net_spec().obs_mode.name().to_string()),
        (
            "net_config",
            serde_json::to_string(net).expect("serialises"),
        ),
        ("train_config", cfg.to_toml()),
        ("reppo_version", env!("CARGO_PKG_VERSION").to_string()),
    ];
    let m = ModelProto {
        ir_version: 8,
        producer_name: "reppo".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        domain: "reppo".into(),
        model_version: 1,
        doc_string: "The actor of a reppo policy: see crates/export docs (inputs obs [, h], outputs mean, log_std [, h_out]).".into(),
        graph: Some(GraphProto {
            node: b.nodes,
            name: "reppo_actor".into(),
            initializer: b.inits,
            doc_string: String::new(),
            input: inputs,
            output: outputs,
        }),
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        metadata_props: meta
            .into_iter()
            .map(|(k, v)| StringStringEntryProto {
                key: k.into(),
                value: v,
            })
            .collect(),
    };
    Ok(m.encode_to_vec())
}

/// Writes the ONNX model of `ck` to `out` (atomically).
pub fn export_onnx(ck: &Checkpoint, out: &Path) -> Result<(), ExportError> {
    reppo_ppo::io::write_atomic(out, &to_onnx(ck)?)?;
    Ok(())
}
