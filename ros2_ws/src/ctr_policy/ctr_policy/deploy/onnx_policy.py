"""A policy as an ONNX graph run on onnxruntime (an alternative deployment path to :mod:`ctr_policy.deploy.numpy_policy`).

:func:`policy_to_onnx` writes the computation of :class:`ctr_policy.deploy.numpy_policy.NumpyPolicy`
(the feature normaliser with the goal-delta and fine-delta features, then the actor MLP; Eq. 6's
state, Eq. 2's joint layout) as ONNX operators built from the stored arrays with
``onnx.helper``, so it needs neither torch's exporter nor onnxscript. Inputs ``obs`` (N, 3n+3)
and ``goal`` (N, 3), float32 metres; output ``action`` (N, 2n). The graph computes in the
NumPy policy's dtype (float64 by default, after rounding the inputs to float32 as the torch
policy does), so its actions match the NumPy and the float64 torch evaluation to about 1e-12.

Networks with LayerNorm or extension-window inputs are not exported (no shipped policy uses
them); :func:`policy_to_onnx` raises ValueError naming the field.

``onnx`` and ``onnxruntime`` are imported only here (pinned in requirements/python.txt).
"""

from __future__ import annotations

import numpy as np

from ctr_policy.deploy.numpy_policy import NumpyPolicy

OPSET = 17


def policy_to_onnx(policy: NumpyPolicy):
    """An ``onnx.ModelProto`` computing ``policy.act``; see the module docstring."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    if policy._layer_norm:
        raise ValueError(f"policy {policy.source}: field 'layer_norm': LayerNorm actors are not exported to ONNX")
    if policy.extension_windows_m.size:
        raise ValueError(f"policy {policy.source}: field 'extension_windows_m': window features are not exported to ONNX")
    elem = TensorProto.DOUBLE if policy.dtype == np.float64 else TensorProto.FLOAT
    od, gd = policy.obs_dim, policy.goal_dim
    inits, nodes = [], []

    def const(name, array):
        inits.append(numpy_helper.from_array(np.asarray(array), name))
        return name

    def node(op, inputs, output, **attrs):
        nodes.append(helper.make_node(op, inputs, [output], **attrs))
        return output

    obs = node("Cast", ["obs"], "obs_c", to=elem)
    goal = node("Cast", ["goal"], "goal_c", to=elem)
    tip = node("Slice", [obs, const("tip_start", np.array([od - gd], np.int64)), const("tip_end", np.array([od], np.int64)),
                         const("tip_axis", np.array([1], np.int64))], "tip")
    delta = node("Sub", [goal, tip], "delta")
    raw = node("Concat", [obs, goal] + ([delta] if policy.goal_delta_input else []), "raw", axis=1)
    centred = node("Sub", [raw, const("mean", policy._mean)], "centred")
    scaled = node("Div", [centred, const("std", policy._std)], "scaled")
    upper = node("Min", [scaled, const("clip_high", policy._clip)], "clipped_high")
    x = node("Max", [upper, const("clip_low", -policy._clip)], "features_norm")
    if policy.fine_delta_scale_m > 0:
        fine = node("Mul", [delta, const("fine_scale", np.asarray(1.0 / policy.fine_delta_scale_m, policy.dtype))], "fine_scaled")
        fine = node("Tanh", [fine], "fine")
        x = node("Concat", [x, fine], "features", axis=1)
    index = 0
    for kind, params in policy._layers:
        if kind == "linear":
            weight, bias = params
            x = node("Gemm", [x, const(f"w{index}", weight), const(f"b{index}", bias)], f"linear{index}", transB=1)
            index += 1
        else:  # relu
            x = node("Relu", [x], f"relu{index}")
    node("Tanh", [x], "action")
    graph = helper.make_graph(
        nodes, "ctr_policy_actor",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", od]),
         helper.make_tensor_value_info("goal", TensorProto.FLOAT, ["batch", gd])],
        [helper.make_tensor_value_info("action", elem, ["batch", policy.action_dim])],
        initializer=inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="ctr_policy")
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


class OnnxPolicy:
    """``act(obs, goal)`` through an onnxruntime session of :func:`policy_to_onnx` (one intra-op thread)."""

    def __init__(self, policy: NumpyPolicy, threads: int = 1):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.source = policy.source
        self.obs_dim = policy.obs_dim
        self.model = policy_to_onnx(policy)
        self.session = ort.InferenceSession(self.model.SerializeToString(), options, providers=["CPUExecutionProvider"])

    def act(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Actions (N, 2n) for observations (N, 3n+3) and goals (N, 3), metres."""
        feeds = {"obs": np.asarray(obs, np.float32).reshape(-1, self.obs_dim), "goal": np.asarray(goal, np.float32).reshape(-1, 3)}
        return self.session.run(None, feeds)[0]
