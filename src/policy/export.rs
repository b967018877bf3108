//! Export of an [`ActorCritic`] to a self-contained ONNX model (opset 17): weights as
//! initializers, `Sub`/`Div`/`Clip` for the observation Z-score, `Gemm` + `Tanh` for the
//! layers (the mean head `Tanh`, or `Clip` to [-1, 1] for the linear one), a dynamic batch dimension, and the contract metadata in `metadata_props`.
//! Also the inverse inspection used by the loader: reading metadata and checking the
//! graph's inputs and outputs against the contract.

use std::collections::BTreeMap;

use prost::Message;

use super::contract::{ContractError, PolicyMeta, INPUT_OBS, OUTPUT_ACTION, OUTPUT_VALUE};
use super::network::{ActorCritic, Dense, MeanHead};
use super::onnx_proto as pb;

const FLOAT: i32 = pb::tensor_proto::DataType::Float as i32;
const OPSET: i64 = 17;
const IR_VERSION: i64 = 8;

fn tensor(name: &str, dims: &[i64], data: &[f32]) -> pb::TensorProto {
    pb::TensorProto {
        name: Some(name.to_string()),
        dims: dims.to_vec(),
        data_type: Some(FLOAT),
        float_data: data.to_vec(),
        ..Default::default()
    }
}

fn value_info(name: &str, width: usize) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{dimension::Value, Dimension};
    let dim = |v| Dimension {
        value: Some(v),
        denotation: None,
    };
    pb::ValueInfoProto {
        name: Some(name.to_string()),
        r#type: Some(pb::TypeProto {
            denotation: None,
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: Some(FLOAT),
                shape: Some(pb::TensorShapeProto {
                    dim: vec![
                        dim(Value::DimParam("batch".into())),
                        dim(Value::DimValue(width as i64)),
                    ],
                }),
            })),
        }),
        ..Default::default()
    }
}

fn node(op: &str, name: &str, inputs: &[&str], output: &str) -> pb::NodeProto {
    pb::NodeProto {
        op_type: Some(op.to_string()),
        name: Some(name.to_string()),
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.to_string()],
        ..Default::default()
    }
}

/// Builds the graph as nodes + initializers.
struct GraphBuilder {
    nodes: Vec<pb::NodeProto>,
    inits: Vec<pb::TensorProto>,
}

impl GraphBuilder {
    fn gemm(&mut self, prefix: &str, x: &str, d: &Dense, scale: f32, offset: f32, out: &str) {
        let w: Vec<f32> = d.w.iter().map(|w| w * scale).collect();
        let b: Vec<f32> = d.b.iter().map(|b| b * scale + offset).collect();
        let (wn, bn) = (format!("{prefix}.weight"), format!("{prefix}.bias"));
        self.inits
            .push(tensor(&wn, &[d.n_out as i64, d.n_in as i64], &w));
        self.inits.push(tensor(&bn, &[d.n_out as i64], &b));
        let mut n = node("Gemm", prefix, &[x, &wn, &bn], out);
        n.attribute.push(pb::AttributeProto {
            name: Some("transB".into()),
            i: Some(1),
            r#type: Some(pb::attribute_proto::AttributeType::Int as i32),
            ..Default::default()
        });
        self.nodes.push(n);
    }

    fn tanh(&mut self, name: &str, x: &str, out: &str) {
        self.nodes.push(node("Tanh", name, &[x], out));
    }

    /// Tanh layers; returns the name of the last activation.
    fn trunk(&mut self, prefix: &str, input: &str, layers: &[Dense]) -> String {
        let mut x = input.to_string();
        for (i, l) in layers.iter().enumerate() {
            let pre = format!("{prefix}.{i}.pre");
            let act = format!("{prefix}.{i}.act");
            self.gemm(&format!("{prefix}.{i}"), &x, l, 1.0, 0.0, &pre);
            self.tanh(&format!("{prefix}.{i}.tanh"), &pre, &act);
            x = act;
        }
        x
    }
}

/// Serialises `net` with `meta` into ONNX bytes.
///
/// Long on purpose: it reads as the graph it writes, node by node in data-flow order
/// (normalise, trunk, heads), which splitting would scatter.
pub fn to_onnx(net: &ActorCritic, meta: &PolicyMeta) -> Vec<u8> {
    let mut g = GraphBuilder {
        nodes: Vec::new(),
        inits: Vec::new(),
    };
    g.inits
        .push(tensor("obs_mean", &[net.obs_dim as i64], &net.obs_mean));
    g.inits
        .push(tensor("obs_std", &[net.obs_dim as i64], &net.obs_std));
    g.inits.push(tensor("obs_clip_lo", &[], &[-net.obs_clip]));
    g.inits.push(tensor("obs_clip_hi", &[], &[net.obs_clip]));
    g.nodes.push(node(
        "Sub",
        "obs_norm.sub",
        &[INPUT_OBS, "obs_mean"],
        "obs_centred",
    ));
    g.nodes.push(node(
        "Div",
        "obs_norm.div",
        &["obs_centred", "obs_std"],
        "obs_z",
    ));
    g.nodes.push(node(
        "Clip",
        "obs_norm.clip",
        &["obs_z", "obs_clip_lo", "obs_clip_hi"],
        "obs_n",
    ));
    let ha = g.trunk("actor", "obs_n", &net.actor);
    g.gemm("mu_head", &ha, &net.mu_head, 1.0, 0.0, "mu_pre");
    match net.mean_head {
        MeanHead::Tanh => g.tanh("mu_head.tanh", "mu_pre", OUTPUT_ACTION),
        MeanHead::Linear => {
            g.inits.push(tensor("action_lo", &[], &[-1.0]));
            g.inits.push(tensor("action_hi", &[], &[1.0]));
            g.nodes.push(node(
                "Clip",
                "mu_head.clip",
                &["mu_pre", "action_lo", "action_hi"],
                OUTPUT_ACTION,
            ));
        }
    }
    let hc = match &net.critic {
        Some(c) => g.trunk("critic", "obs_n", c),
        None => ha,
    };
    // Value de-normalisation folded into the head's weights.
    g.gemm(
        "v_head",
        &hc,
        &net.v_head,
        net.value_scale,
        net.value_offset,
        OUTPUT_VALUE,
    );

    let graph = pb::GraphProto {
        name: Some(format!("{}-actor-critic", meta.scenario)),
        node: g.nodes,
        initializer: g.inits,
        input: vec![value_info(INPUT_OBS, net.obs_dim)],
        output: vec![
            value_info(OUTPUT_ACTION, net.act_dim),
            value_info(OUTPUT_VALUE, 1),
        ],
        doc_string: Some(
            "SEAD policy: raw observation in, deterministic action in [-1, 1] and value out".into(),
        ),
        ..Default::default()
    };
    let model = pb::ModelProto {
        ir_version: Some(IR_VERSION),
        opset_import: vec![pb::OperatorSetIdProto {
            domain: Some(String::new()),
            version: Some(OPSET),
        }],
        producer_name: Some("sead-planner".into()),
        producer_version: Some(env!("CARGO_PKG_VERSION").into()),
        model_version: meta.model_version.parse().ok(),
        doc_string: Some(format!(
            "{} policy for scenario {} ({})",
            meta.algorithm, meta.scenario, meta.model_name
        )),
        graph: Some(graph),
        metadata_props: meta
            .to_props()
            .into_iter()
            .map(|(k, v)| pb::StringStringEntryProto {
                key: Some(k),
                value: Some(v),
            })
            .collect(),
        ..Default::default()
    };
    model.encode_to_vec()
}

/// A decoded model's metadata and graph signature.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    /// All `metadata_props`.
    pub props: BTreeMap<String, String>,
    /// Graph inputs: name and shape (`None` for a symbolic dimension).
    pub inputs: Vec<(String, Vec<Option<i64>>)>,
    /// Graph outputs: name and shape.
    pub outputs: Vec<(String, Vec<Option<i64>>)>,
}

/// Decodes the parts of an ONNX file the contract cares about.
pub fn inspect(bytes: &[u8]) -> Result<ModelInfo, prost::DecodeError> {
    let model = pb::ModelProto::decode(bytes)?;
    let props = model
        .metadata_props
        .iter()
        .filter_map(|e| Some((e.key.clone()?, e.value.clone().unwrap_or_default())))
        .collect();
    let sig = |vs: &[pb::ValueInfoProto]| -> Vec<(String, Vec<Option<i64>>)> {
        vs.iter()
            .map(|v| {
                let dims = match v.r#type.as_ref().and_then(|t| t.value.as_ref()) {
                    Some(pb::type_proto::Value::TensorType(t)) => t
                        .shape
                        .as_ref()
                        .map(|s| {
                            s.dim
                                .iter()
                                .map(|d| match d.value {
                                    Some(pb::tensor_shape_proto::dimension::Value::DimValue(x)) => {
                                        Some(x)
                                    }
                                    _ => None,
                                })
                                .collect()
                        })
                        .unwrap_or_default(),
                    _ => Vec::new(),
                };
                (v.name.clone().unwrap_or_default(), dims)
            })
            .collect()
    };
    let graph = model.graph.unwrap_or_default();
    Ok(ModelInfo {
        props,
        inputs: sig(&graph.input),
        outputs: sig(&graph.output),
    })
}

/// Checks the graph signature: `obs [N, obs_dim]` in, `action [N, act_dim]` and
/// `value [N, 1]` out.
pub fn check_signature(info: &ModelInfo, meta: &PolicyMeta) -> Result<(), ContractError> {
    let find = |list: &[(String, Vec<Option<i64>>)],
                name: &str,
                width: usize,
                what: &str|
     -> Result<(), ContractError> {
        let Some((_, dims)) = list.iter().find(|(n, _)| n == name) else {
            let names: Vec<&str> = list.iter().map(|(n, _)| n.as_str()).collect();
            return Err(ContractError::Graph(format!(
                "no {what} named `{name}` (found: {})",
                names.join(", ")
            )));
        };
        if dims.len() != 2 || dims[0].is_some() || dims[1] != Some(width as i64) {
            return Err(ContractError::Graph(format!(
                "{what} `{name}` has shape {dims:?}, the contract needs [batch, {width}] with a dynamic batch"
            )));
        }
        Ok(())
    };
    find(&info.inputs, INPUT_OBS, meta.obs_dim, "input")?;
    find(&info.outputs, OUTPUT_ACTION, meta.act_dim, "output")?;
    find(&info.outputs, OUTPUT_VALUE, 1, "output")?;
    Ok(())
}
