//! ONNX export: the written bytes are decoded by a protobuf reader written here (independent of
//! the encoder), checked field by field against onnx.proto (ModelProto, GraphProto, NodeProto,
//! TensorProto, ValueInfoProto), initializers compared with the parameters bit for bit, and the
//! decoded graph run by a small f64 interpreter of its operators against hilo's own inference.

use hilo_learn::es::EsPolicy;
use hilo_learn::nn::{Activation, Mlp, MlpSpec};
use hilo_learn::onnx::{policy_to_onnx, ObsNormalizer, OnnxNet, PolicyExport, IR_VERSION, OPSET};
use hilo_learn::rng::Rng;
use hilo_learn::Error;
use std::collections::HashMap;

/// One decoded field value.
#[derive(Debug, Clone, Copy)]
enum V<'a> {
    Int(u64),
    F32(u32),
    Bytes(&'a [u8]),
}

/// A decoded message: (field number, value) in file order.
#[derive(Debug, Clone)]
struct Msg<'a>(Vec<(u32, V<'a>)>);

fn varint(b: &[u8], at: &mut usize) -> u64 {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = b[*at];
        *at += 1;
        v |= ((byte & 0x7f) as u64) << shift;
        if byte & 0x80 == 0 {
            return v;
        }
    }
    panic!("varint longer than ten bytes");
}

fn parse(b: &[u8]) -> Msg<'_> {
    let mut at = 0;
    let mut out = Vec::new();
    while at < b.len() {
        let key = varint(b, &mut at);
        let (field, wire) = ((key >> 3) as u32, key & 7);
        let v = match wire {
            0 => V::Int(varint(b, &mut at)),
            2 => {
                let n = varint(b, &mut at) as usize;
                at += n;
                V::Bytes(&b[at - n..at])
            }
            5 => {
                at += 4;
                V::F32(u32::from_le_bytes(b[at - 4..at].try_into().unwrap()))
            }
            w => panic!("wire type {w} of field {field} is not written by the exporter"),
        };
        out.push((field, v));
    }
    assert_eq!(at, b.len(), "a field runs past the end of its message");
    Msg(out)
}

impl<'a> Msg<'a> {
    fn all(&self, f: u32) -> Vec<V<'a>> {
        self.0.iter().filter(|(k, _)| *k == f).map(|(_, v)| *v).collect()
    }
    fn bytes_all(&self, f: u32) -> Vec<&'a [u8]> {
        self.all(f).into_iter().map(|v| if let V::Bytes(b) = v { b } else { panic!("field {f} is not length-delimited") }).collect()
    }
    fn msgs(&self, f: u32) -> Vec<Msg<'a>> {
        self.bytes_all(f).into_iter().map(parse).collect()
    }
    fn msg(&self, f: u32) -> Msg<'a> {
        let mut m = self.msgs(f);
        assert_eq!(m.len(), 1, "field {f} once");
        m.remove(0)
    }
    fn strs(&self, f: u32) -> Vec<&'a str> {
        self.bytes_all(f).into_iter().map(|b| std::str::from_utf8(b).unwrap()).collect()
    }
    fn str(&self, f: u32) -> &'a str {
        let s = self.strs(f);
        assert_eq!(s.len(), 1, "field {f} once");
        s[0]
    }
    fn ints(&self, f: u32) -> Vec<i64> {
        self.all(f).into_iter().map(|v| if let V::Int(i) = v { i as i64 } else { panic!("field {f} is not a varint") }).collect()
    }
    fn int(&self, f: u32) -> Option<i64> {
        let i = self.ints(f);
        assert!(i.len() <= 1, "field {f} at most once");
        i.first().copied()
    }
}

/// A decoded initializer.
#[derive(Debug, Clone)]
struct Init {
    dims: Vec<usize>,
    bits: Vec<u32>,
}

/// A decoded node.
#[derive(Debug, Clone)]
struct Node {
    op: String,
    inputs: Vec<String>,
    output: String,
    /// name → (type, float, int)
    attrs: HashMap<String, (i64, Option<f32>, Option<i64>)>,
}

/// The parts of a model the tests look at.
#[derive(Debug)]
struct Model {
    ir: i64,
    opsets: Vec<(String, i64)>,
    producer: String,
    metadata: Vec<(String, String)>,
    nodes: Vec<Node>,
    inits: HashMap<String, Init>,
    init_order: Vec<String>,
    /// (name, elem type, dims as `Ok(value)` or `Err(param)`)
    inputs: Vec<(String, i64, Vec<Result<i64, String>>)>,
    outputs: Vec<(String, i64, Vec<Result<i64, String>>)>,
}

fn value_infos(g: &Msg, f: u32) -> Vec<(String, i64, Vec<Result<i64, String>>)> {
    g.msgs(f)
        .iter()
        .map(|vi| {
            let tt = vi.msg(2).msg(1);
            let dims = tt.msg(2).msgs(1).iter().map(|d| d.int(1).ok_or_else(|| d.str(2).to_string())).collect();
            (vi.str(1).to_string(), tt.int(1).unwrap(), dims)
        })
        .collect()
}

fn decode(bytes: &[u8]) -> Model {
    let m = parse(bytes);
    let g = m.msg(7);
    let mut inits = HashMap::new();
    let mut init_order = Vec::new();
    for t in g.msgs(5) {
        assert_eq!(t.int(2), Some(1), "float32 data_type");
        let raw = t.bytes_all(9);
        assert_eq!(raw.len(), 1, "values in raw_data");
        let bits = raw[0].chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        let dims: Vec<usize> = t.ints(1).into_iter().map(|d| d as usize).collect();
        assert_eq!(bits.len(), dims.iter().product::<usize>(), "raw_data holds dims' product of floats");
        init_order.push(t.str(8).to_string());
        inits.insert(t.str(8).to_string(), Init { dims, bits });
    }
    let nodes = g
        .msgs(1)
        .iter()
        .map(|n| {
            let outs = n.strs(2);
            assert_eq!(outs.len(), 1, "one output per node");
            let attrs = n
                .msgs(5)
                .iter()
                .map(|a| {
                    let f = a.all(2).first().map(|v| if let V::F32(b) = v { f32::from_bits(*b) } else { panic!("attribute f is fixed32") });
                    (a.str(1).to_string(), (a.int(20).unwrap(), f, a.int(3)))
                })
                .collect();
            Node { op: n.str(4).to_string(), inputs: n.strs(1).iter().map(|s| s.to_string()).collect(), output: outs[0].to_string(), attrs }
        })
        .collect();
    Model {
        ir: m.int(1).unwrap(),
        opsets: m.msgs(8).iter().map(|o| (o.strs(1).first().copied().unwrap_or("").to_string(), o.int(2).unwrap())).collect(),
        producer: m.str(2).to_string(),
        metadata: m.msgs(14).iter().map(|kv| (kv.str(1).to_string(), kv.str(2).to_string())).collect(),
        nodes,
        inits,
        init_order,
        inputs: value_infos(&g, 11),
        outputs: value_infos(&g, 12),
    }
}

/// Runs the decoded graph on `obs` (`rows × width`) with ONNX semantics in f64.
fn run(m: &Model, obs: &[f32], rows: usize) -> Vec<f64> {
    // value name → (data, columns); a rank-0 or rank-1 initializer broadcasts over rows
    let mut vals: HashMap<String, (Vec<f64>, usize)> = HashMap::new();
    vals.insert("obs".into(), (obs.iter().map(|&x| x as f64).collect(), obs.len() / rows));
    let init = |name: &str| -> (Vec<f64>, Vec<usize>) {
        let t = &m.inits[name];
        (t.bits.iter().map(|&b| f32::from_bits(b) as f64).collect(), t.dims.clone())
    };
    for n in &m.nodes {
        let (x, cols) = vals[&n.inputs[0]].clone();
        let y: (Vec<f64>, usize) = match n.op.as_str() {
            "Sub" | "Mul" => {
                let (c, d) = init(&n.inputs[1]);
                assert_eq!(d, [cols]);
                let f: fn(f64, f64) -> f64 = if n.op == "Sub" { |a: f64, b: f64| a - b } else { |a: f64, b: f64| a * b };
                (x.iter().enumerate().map(|(i, &v)| f(v, c[i % cols])).collect(), cols)
            }
            "Clip" => {
                let ((lo, dl), (hi, dh)) = (init(&n.inputs[1]), init(&n.inputs[2]));
                assert!(dl.is_empty() && dh.is_empty(), "scalar bounds");
                (x.iter().map(|v| v.clamp(lo[0], hi[0])).collect(), cols)
            }
            "Gemm" => {
                let trans_b = n.attrs.get("transB").map_or(0, |a| a.2.unwrap());
                for k in ["alpha", "beta", "transA"] {
                    assert!(!n.attrs.contains_key(k), "{k} left at its default");
                }
                let ((w, dw), (b, db)) = (init(&n.inputs[1]), init(&n.inputs[2]));
                let (k_in, n_out) = if trans_b == 1 { (dw[1], dw[0]) } else { (dw[0], dw[1]) };
                assert_eq!((k_in, db.as_slice()), (cols, [n_out].as_slice()));
                let mut y = vec![0.0; rows * n_out];
                for r in 0..rows {
                    for j in 0..n_out {
                        y[r * n_out + j] = b[j] + (0..k_in).map(|k| x[r * k_in + k] * if trans_b == 1 { w[j * k_in + k] } else { w[k * n_out + j] }).sum::<f64>();
                    }
                }
                (y, n_out)
            }
            "Elu" => {
                let (ty, alpha, _) = n.attrs["alpha"];
                assert_eq!((ty, alpha), (1, Some(1.0)), "Elu alpha is a FLOAT attribute of 1");
                (x.iter().map(|&v| if v > 0.0 { v } else { v.exp_m1() }).collect(), cols)
            }
            "Tanh" => (x.iter().map(|v| v.tanh()).collect(), cols),
            "Relu" => (x.iter().map(|v| v.max(0.0)).collect(), cols),
            op => panic!("operator {op} not expected"),
        };
        vals.insert(n.output.clone(), y);
    }
    vals.remove("actions").expect("the graph computes `actions`").0
}

fn max_err(a: &[f64], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, &y)| (x - y as f64).abs()).fold(0.0, f64::max)
}

fn meta() -> Vec<(String, String)> {
    vec![("task".into(), "toy".into()), ("action_names".into(), "[\"a\",\"b\"]".into())]
}

#[test]
fn mlp_export_decodes_to_the_onnx_structure_with_the_exact_parameters() {
    let mut rng = Rng::new(3);
    let spec = MlpSpec { sizes: vec![5, 7, 4, 2], hidden: Activation::Elu, output: Activation::Identity };
    let mlp = Mlp::new(spec.clone(), &mut rng);
    let md = meta();
    let bytes = policy_to_onnx(&PolicyExport { net: OnnxNet::Mlp { spec: &spec, params: &mlp.params }, norm: None, metadata: &md, doc: "test" }).unwrap();
    let m = decode(&bytes);
    assert_eq!((m.ir, m.opsets.clone(), m.producer.as_str()), (IR_VERSION, vec![(String::new(), OPSET)], "hilo"));
    assert_eq!((IR_VERSION, OPSET), (8, 17));
    assert_eq!(m.metadata, md);
    assert_eq!(m.inputs, vec![("obs".to_string(), 1, vec![Err("batch".to_string()), Ok(5)])]);
    assert_eq!(m.outputs, vec![("actions".to_string(), 1, vec![Err("batch".to_string()), Ok(2)])]);
    let ops: Vec<&str> = m.nodes.iter().map(|n| n.op.as_str()).collect();
    assert_eq!(ops, ["Gemm", "Elu", "Gemm", "Elu", "Gemm"]);
    assert_eq!(m.nodes[0].inputs, ["obs", "layer0.weight", "layer0.bias"]);
    assert_eq!(m.nodes[2].inputs[0], m.nodes[1].output, "layers chain");
    assert_eq!(m.nodes[4].output, "actions");
    assert_eq!(m.init_order, ["layer0.weight", "layer0.bias", "layer1.weight", "layer1.bias", "layer2.weight", "layer2.bias"]);
    // concatenated in file order, the initializers are the flat parameter vector, bit for bit
    let bits: Vec<u32> = m.init_order.iter().flat_map(|n| m.inits[n].bits.clone()).collect();
    assert_eq!(bits, mlp.params.iter().map(|p| p.to_bits()).collect::<Vec<_>>());
    assert_eq!(m.inits["layer1.weight"].dims, [7, 4]);
    assert_eq!(m.inits["layer2.bias"].dims, [2]);
}

#[test]
fn exported_mlps_compute_what_hilo_computes() {
    let mut rng = Rng::new(11);
    for (hidden, output, ops) in [
        (Activation::Elu, Activation::Identity, vec!["Gemm", "Elu", "Gemm", "Elu", "Gemm"]),
        (Activation::Tanh, Activation::Tanh, vec!["Gemm", "Tanh", "Gemm", "Tanh", "Gemm", "Tanh"]),
        (Activation::Relu, Activation::Elu, vec!["Gemm", "Relu", "Gemm", "Relu", "Gemm", "Elu"]),
    ] {
        let spec = MlpSpec { sizes: vec![6, 16, 8, 3], hidden, output };
        let mut mlp = Mlp::new(spec.clone(), &mut rng);
        // larger weights than the default init so that every activation leaves its linear range
        mlp.params.iter_mut().for_each(|p| *p *= 3.0);
        let bytes = policy_to_onnx(&PolicyExport { net: OnnxNet::Mlp { spec: &spec, params: &mlp.params }, norm: None, metadata: &[], doc: "" }).unwrap();
        let m = decode(&bytes);
        assert_eq!(m.nodes.iter().map(|n| n.op.as_str()).collect::<Vec<_>>(), ops);
        let rows = 33;
        let mut obs = vec![0.0; rows * 6];
        rng.fill_normal_f32(&mut obs);
        let mut ws = mlp.workspace(rows);
        let hilo = mlp.forward(&obs, rows, &mut ws).to_vec();
        let onnx = run(&m, &obs, rows);
        assert!(hilo.iter().any(|a| a.abs() > 0.5), "outputs away from zero");
        let e = max_err(&onnx, &hilo);
        assert!(e < 1e-5, "{hidden:?}/{output:?}: max abs error {e}");
    }
}

#[test]
fn linear_es_policy_with_normaliser_folds_the_clamp_into_the_graph() {
    let (od, ad) = (4, 3);
    let shape = EsPolicy::Linear { obs_dim: od, act_dim: ad };
    let mut rng = Rng::new(5);
    let mut params = vec![0.0; shape.num_params()];
    rng.fill_normal_f32(&mut params);
    let mean = [0.5f32, -1.0, 2.0, 0.0];
    let inv = [2.0f32, 0.25, 1.0, 10.0];
    let norm = ObsNormalizer { mean: &mean, inv_std: &inv, clip: 10.0 };
    let bytes = policy_to_onnx(&PolicyExport { net: OnnxNet::from_es(&shape, &params), norm: Some(norm), metadata: &[], doc: "" }).unwrap();
    let m = decode(&bytes);
    assert_eq!(m.nodes.iter().map(|n| n.op.as_str()).collect::<Vec<_>>(), ["Sub", "Mul", "Clip", "Gemm"]);
    assert_eq!(m.nodes[3].attrs["transB"], (2, None, Some(1)), "transB is an INT attribute of 1");
    assert_eq!(m.inits["linear.weight"].dims, [ad, od]);
    assert_eq!(m.inits["obs_mean"].bits, mean.map(f32::to_bits));
    assert_eq!(m.inits["obs_inv_std"].bits, inv.map(f32::to_bits));
    assert_eq!((f32::from_bits(m.inits["obs_clip_min"].bits[0]), f32::from_bits(m.inits["obs_clip_max"].bits[0])), (-10.0, 10.0));
    // hilo's ES inference: normalise and clamp in f32, then a = W·x + b
    let rows = 8;
    let mut obs = vec![0.0; rows * od];
    rng.fill_normal_f32(&mut obs);
    obs[4..8].copy_from_slice(&[1e4, -1e4, 3.0, -7.0]); // beyond the clamp in entries 0, 1 and 3
    let mut hilo = vec![0.0; rows * ad];
    let mut scratch = shape.scratch();
    let mut clamped = 0;
    for r in 0..rows {
        let x: Vec<f32> = (0..od).map(|k| ((obs[r * od + k] - mean[k]) * inv[k]).clamp(-10.0, 10.0)).collect();
        clamped += x.iter().filter(|v| v.abs() == 10.0).count();
        shape.act(&params, &x, &mut hilo[r * ad..(r + 1) * ad], &mut scratch);
    }
    assert!(clamped >= 3, "the clamp is exercised");
    let e = max_err(&run(&m, &obs, rows), &hilo);
    assert!(e < 1e-5, "max abs error {e}");
}

#[test]
fn sizes_that_do_not_fit_are_errors_naming_the_part() {
    let spec = MlpSpec::new(3, &[4], 2, Activation::Tanh);
    let params = vec![0.0; spec.num_params() - 1];
    let e = policy_to_onnx(&PolicyExport { net: OnnxNet::Mlp { spec: &spec, params: &params }, norm: None, metadata: &[], doc: "" }).unwrap_err();
    assert!(matches!(&e, Error::Shape { expected: 26, got: 25, .. }), "{e}");
    assert!(e.to_string().contains("policy parameters"), "{e}");
    let params = vec![0.0; spec.num_params()];
    let net = OnnxNet::Mlp { spec: &spec, params: &params };
    let e = policy_to_onnx(&PolicyExport { net, norm: Some(ObsNormalizer { mean: &[0.0; 3], inv_std: &[1.0; 2], clip: 10.0 }), metadata: &[], doc: "" }).unwrap_err();
    assert!(matches!(&e, Error::Shape { expected: 3, got: 2, .. }) && e.to_string().contains("inv_std"), "{e}");
    let e = policy_to_onnx(&PolicyExport { net, norm: Some(ObsNormalizer { mean: &[0.0; 3], inv_std: &[1.0; 3], clip: f32::NAN }), metadata: &[], doc: "" }).unwrap_err();
    assert!(e.to_string().contains("clip") && e.to_string().contains("NaN"), "{e}");
    let e = policy_to_onnx(&PolicyExport { net: OnnxNet::Linear { obs_dim: 0, act_dim: 2, params: &[0.0; 2] }, norm: None, metadata: &[], doc: "" }).unwrap_err();
    assert!(e.to_string().contains("obs_dim 0"), "{e}");
}
