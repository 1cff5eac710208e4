"""ONNX oracle for tests/it/learned.rs (numpy, onnx, onnxruntime in the test's own venv).

make MODEL S [--bad-input] [--no-bias]
                             write a small random scorer: 1 x 4 x S x S -> 1 x 40 x 11 x 16
                             (Conv, Relu, MaxPool, Conv, Relu, Flatten, Gemm, Reshape; opset 13);
                             --no-bias: the last layer without its bias, so that the ranking
                             follows the image rather than a fixed order
run MODEL INPUT.npy          print the model's 7040 outputs (onnxruntime), one per line
"""
import sys

import numpy as np


def make(path, s, bad_input=False, no_bias=False):
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    rng = np.random.default_rng(7)
    c_in = 3 if bad_input else 4
    w1 = rng.normal(0, 0.3, (8, c_in, 5, 5)).astype(np.float32)
    b1 = rng.normal(0, 0.1, 8).astype(np.float32)
    w2 = rng.normal(0, 0.3, (8, 8, 3, 3)).astype(np.float32)
    b2 = rng.normal(0, 0.1, 8).astype(np.float32)
    side = s // 4 // 2 // 2  # conv stride 4, maxpool 2, conv stride 2
    feat = 8 * side * side
    wf = rng.normal(0, 0.2, (7040, feat)).astype(np.float32)
    bf = rng.normal(0, 0.1, 7040).astype(np.float32)
    if no_bias:
        bf[:] = 0.0
    shape = np.array([1, 40, 11, 16], dtype=np.int64)
    inits = [numpy_helper.from_array(a, n) for a, n in
             [(w1, "w1"), (b1, "b1"), (w2, "w2"), (b2, "b2"), (wf, "wf"), (bf, "bf"), (shape, "shape")]]
    nodes = [
        helper.make_node("Conv", ["x", "w1", "b1"], ["c1"], kernel_shape=[5, 5], strides=[4, 4], pads=[2, 2, 2, 2]),
        helper.make_node("Relu", ["c1"], ["r1"]),
        helper.make_node("MaxPool", ["r1"], ["p1"], kernel_shape=[2, 2], strides=[2, 2]),
        helper.make_node("Conv", ["p1", "w2", "b2"], ["c2"], kernel_shape=[3, 3], strides=[2, 2], pads=[1, 1, 1, 1]),
        helper.make_node("Relu", ["c2"], ["r2"]),
        helper.make_node("Flatten", ["r2"], ["f"], axis=1),
        helper.make_node("Gemm", ["f", "wf", "bf"], ["g"], transB=1),
        helper.make_node("Reshape", ["g", "shape"], ["y"]),
    ]
    graph = helper.make_graph(
        nodes, "mpao_test_scorer",
        [helper.make_tensor_value_info("x", TensorProto.FLOAT, [1, c_in, s, s])],
        [helper.make_tensor_value_info("y", TensorProto.FLOAT, [1, 40, 11, 16])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


def run(path, inp):
    import onnxruntime as ort

    x = np.load(inp).astype(np.float32)
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    (y,) = sess.run(None, {sess.get_inputs()[0].name: x})
    for v in y.reshape(-1):
        print(repr(float(v)))


if __name__ == "__main__":
    if sys.argv[1] == "make":
        make(sys.argv[2], int(sys.argv[3]), "--bad-input" in sys.argv, "--no-bias" in sys.argv)
    else:
        run(sys.argv[2], sys.argv[3])
