"""ONNX oracle for tests/it/imitation.rs (numpy, onnx, onnxruntime in the test's own venv).

make-const MODEL S TRAJ.npy LOSSES.npy   write a model of the imitation contract (inputs image
                                         1 x 4 x S x S, waypoints 1 x 10 x 9) whose outputs are
                                         the given 1 x K x W trajectories and 1 x K losses
                                         (plus 0 times the inputs' means, so both are used)
run MODEL IMAGE.npy WAYPOINTS.npy        print the model's outputs (onnxruntime), trajectories
                                         then losses, one value per line
"""
import sys

import numpy as np


def make_const(path, s, traj, losses):
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    t = np.load(traj).astype(np.float32)
    l = np.load(losses).astype(np.float32)
    inits = [numpy_helper.from_array(t, "t"), numpy_helper.from_array(l, "l"),
             numpy_helper.from_array(np.zeros((), np.float32), "zero")]
    nodes = [
        helper.make_node("ReduceMean", ["image"], ["mi"], keepdims=0),
        helper.make_node("ReduceMean", ["waypoints"], ["mw"], keepdims=0),
        helper.make_node("Add", ["mi", "mw"], ["m"]),
        helper.make_node("Mul", ["m", "zero"], ["z"]),
        helper.make_node("Add", ["t", "z"], ["trajectories"]),
        helper.make_node("Add", ["l", "z"], ["losses"]),
    ]
    graph = helper.make_graph(
        nodes, "mpao_test_imitation",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 4, s, s]),
         helper.make_tensor_value_info("waypoints", TensorProto.FLOAT, [1, 10, 9])],
        [helper.make_tensor_value_info("trajectories", TensorProto.FLOAT, list(t.shape)),
         helper.make_tensor_value_info("losses", TensorProto.FLOAT, list(l.shape))],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


def run(path, image, waypoints):
    import onnxruntime as ort

    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    feeds = {"image": np.load(image).astype(np.float32), "waypoints": np.load(waypoints).astype(np.float32)}
    for y in sess.run(["trajectories", "losses"], feeds):
        for v in y.reshape(-1):
            print(repr(float(v)))


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "make-const":
        make_const(sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5])
    elif cmd == "run":
        run(sys.argv[2], sys.argv[3], sys.argv[4])
    else:
        sys.exit(f"unknown command {cmd}")
