
import json, sys
import numpy as np
import onnx
from onnx import helper, TensorProto
import onnxruntime as ort

def patch(model):
    g = model.graph
    ceil = [n for n in g.node if n.op_type == "Ceil"]
    if len(ceil) != 1 or ceil[0].output[0] != "/Ceil_output_0":
        raise SystemExit("not a Piper VITS graph: it has no single /Ceil_output_0")
    g.output.append(helper.make_tensor_value_info("/Ceil_output_0", TensorProto.FLOAT, None))
    inferred = onnx.shape_inference.infer_shapes(model).graph
    dims = {v.name: [d.dim_value for d in v.type.tensor_type.shape.dim] for v in inferred.value_info}
    noises = []
    for k, node in enumerate([n for n in g.node if n.op_type == "RandomNormalLike"]):
        attrs = {a.name: a for a in node.attribute}
        if ("mean" in attrs and attrs["mean"].f != 0.0) or ("scale" in attrs and attrs["scale"].f != 1.0):
            raise SystemExit(node.name + ": noise that is not standard normal")
        shape = dims.get(node.output[0], [])
        channels = shape[1] if len(shape) == 3 and shape[1] > 0 else 16
        name = "xsheet_noise_%d" % k
        g.input.append(helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, channels, None]))
        g.initializer.append(helper.make_tensor(name + "_starts", TensorProto.INT64, [3], [0, 0, 0]))
        at = list(g.node).index(node)
        like, out = node.input[0], node.output[0]
        g.node.remove(node)
        g.node.insert(at, helper.make_node("Shape", [like], [name + "_shape"], name=name + "_Shape"))
        g.node.insert(at + 1, helper.make_node("Slice", [name, name + "_starts", name + "_shape"], [out], name=name + "_Slice"))
        noises.append((name, channels))
    if len(noises) != 2:
        raise SystemExit("not a Piper VITS graph: %d random-normal nodes, not 2" % len(noises))
    return noises

model = onnx.load(sys.argv[1])
noises = patch(model)
opts = ort.SessionOptions()
opts.intra_op_num_threads = int(sys.argv[2])
opts.inter_op_num_threads = 1
session = ort.InferenceSession(model.SerializeToString(), opts, providers=["CPUExecutionProvider"])
out = sys.stdout.buffer
out.write((json.dumps({"ready": True, "onnxruntime": ort.__version__}) + "\n").encode())
out.flush()
for line in sys.stdin.buffer:
    try:
        req = json.loads(line)
        ids = np.array([req["ids"]], dtype=np.int64)
        n = ids.shape[1]
        rng = np.random.default_rng(int(req["seed"]))
        feed = {"input": ids, "input_lengths": np.array([n], dtype=np.int64),
                "scales": np.array(req["scales"], dtype=np.float32)}
        # The duration noise has a column per id, the flow's a column per frame: at most 64
        # frames (0.74 s) per id.
        for k, (name, channels) in enumerate(noises):
            feed[name] = rng.standard_normal((1, channels, n if k == 0 else 64 * n), dtype=np.float32)
        audio, frames = session.run(["output", "/Ceil_output_0"], feed)
        audio = np.ascontiguousarray(audio.reshape(-1), dtype="<f4")
        answer = {"ok": True, "samples": int(audio.size), "frames": [int(f) for f in frames.reshape(-1)]}
        out.write((json.dumps(answer) + "\n").encode())
        out.write(audio.tobytes())
        out.flush()
    except Exception as e:
        out.write((json.dumps({"ok": False, "error": "%s: %s" % (type(e).__name__, e)}) + "\n").encode())
        out.flush()
