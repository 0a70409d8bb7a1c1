"""Policies that leave morphbench: the deterministic policy as NumPy arrays or an ONNX graph, with
an interface file (JSON) that says everything another program needs to drive the robot with it.

Both formats fold in the observation normaliser and give the action `evaluate` takes (the
tanh-normal's mean, or its mode); the ONNX graph also gives the joint targets the env sends to the
actuators. The interface file names the observation's parts in order with their scales, the
height scan's points, the joints in actuator order, the home pose, the action's scale and the
targets' limits, the control period and the body: with the run's MJCF (model/), that is enough to
rebuild the task's observation in any simulator (tests/test_learning.py does it in MuJoCo C).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.files import save_npz_atomically, write_atomically, write_text_atomically
from morphbench.rundir import check_policy_action
from morphbench.train.policy import GAUSS_HERMITE_NODES, HERMITE_NODES, HERMITE_WEIGHTS, load_run, squashed_mean
from morphbench.train.ppo import spread_constants

FORMATS = ("onnx", "numpy")
ONNX_OPSET = 17
INTERFACE_SUFFIX = ".json"


def policy_arrays(run: rundir.RunLike, which: str = "best") -> dict[str, np.ndarray]:
    """The policy's weights and observation normaliser as plain arrays (the NumPy export's content)."""
    state, record, config, network = load_run(run, which)
    layers = state.params.policy["params"]
    names = sorted((n for n in layers if n.startswith("hidden_")), key=lambda n: int(n.split("_")[-1]))
    min_std, var_scale = spread_constants(network.parametric_action_distribution)
    inputs = layers[names[0]]["kernel"].shape[0]  # the policy's part; an asymmetric critic read more
    arrays = {
        "obs_mean": np.asarray(state.normalizer_params.mean)[:inputs],
        "obs_std": np.asarray(state.normalizer_params.std)[:inputs],
        "normalize": np.asarray(config.normalize_observations),
        "activation": np.asarray(config.activation),
        "action_size": np.asarray(record["action_size"]),
        "min_std": np.asarray(min_std, np.float32),  # scale = (softplus(raw) + min_std) × var_scale
        "var_scale": np.asarray(var_scale, np.float32),
    }
    if "spread" in layers:  # action_std="parameter": the raw spread is a parameter, not an output
        arrays["spread"] = np.asarray(layers["spread"])
    for index, name in enumerate(names):
        arrays[f"kernel_{index}"] = np.asarray(layers[name]["kernel"])
        arrays[f"bias_{index}"] = np.asarray(layers[name]["bias"])
    return arrays


def export_numpy(run: rundir.RunLike, out_path: str | Path, which: str = "best") -> Path:
    """The policy and its observation normaliser as a plain .npz for `NumpyPolicy`."""
    arrays = policy_arrays(run, which)
    out_path = Path(out_path)
    save_npz_atomically(out_path, arrays)
    return out_path


class NumpyPolicy:
    """The deterministic policy with NumPy alone: normalise, MLP, then the tanh-normal's mean
    (`squashed_mean`) or, with action='mode', tanh of its pre-squash mean, as `load_policy`."""

    _ACTIVATIONS = {
        "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0))),
        "relu": lambda x: np.maximum(x, 0),
        "tanh": np.tanh,
        "swish": lambda x: x / (1 + np.exp(-x)),
    }

    def __init__(self, path: str | Path, action: str = "mean"):
        self.action = check_policy_action(action)
        with np.load(path, allow_pickle=False) as data:
            if action == "mean" and "min_std" not in data.files:
                raise MorphbenchError(f"{str(path)!r} was exported without the policy's spread (morphbench before "
                                      f"2026-12-16): export it again, or act by the mode (action='mode').")
            self.min_std, self.var_scale = float(data.get("min_std", 0)), float(data.get("var_scale", 1))
            self.spread = data["spread"] if "spread" in data.files else None
            self.mean, self.std = data["obs_mean"], data["obs_std"]
            self.normalize = bool(data["normalize"])
            self.activation = self._ACTIVATIONS[str(data["activation"])]
            self.action_size = int(data["action_size"])
            count = sum(1 for k in data.files if k.startswith("kernel_"))
            self.layers = [(data[f"kernel_{i}"], data[f"bias_{i}"]) for i in range(count)]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, np.float32)
        if self.normalize:
            x = (x - self.mean) / self.std
        for i, (kernel, bias) in enumerate(self.layers):
            x = x @ kernel + bias
            if i < len(self.layers) - 1:
                x = self.activation(x)
        loc = x[..., : self.action_size]
        if self.action == "mode":
            return np.tanh(loc)
        raw = np.broadcast_to(self.spread, loc.shape) if self.spread is not None else x[..., self.action_size:]
        scale = (np.logaddexp(raw, 0.0) + self.min_std) * self.var_scale  # softplus
        return squashed_mean(loc, scale.astype(np.float32))


def policy_interface(run: rundir.RunLike, which: str, action: str) -> dict:
    """What a program outside morphbench needs to build the observation and apply the action."""
    from morphbench.env.observation import observation_parts
    from morphbench.evaluate.protocol import evaluation_env, run_task
    from morphbench.robot_names import actuated_joint_names
    from morphbench.terrain.scan import ScanGrid

    run = rundir.read_run(run)
    record, morphology = run.record, run.body
    env = evaluation_env(morphology, "flat", 0, run_task(run))[0]
    config, layout = env.config, env.layout
    slices = env.observation_slices
    parts = [{"name": part.name, "start": slices[part.name].start, "size": part.size, "scale": part.scale}
             for part in observation_parts(layout.nu, config)]
    start = env.observation_size
    model_xml = sorted((run.directory / rundir.MODEL).glob("*.xml"))
    return {
        "run": run.name,
        "recipe_hash": record["recipe_hash"],
        "checkpoint": which,
        "action": action,
        "model_xml": f"{rundir.MODEL}/{model_xml[0].name}" if model_xml else None,
        "body": morphology.record(),
        "control_dt_s": config.control_dt_s,
        "physics_dt_s": layout.physics_dt_s,
        "observation": {
            "size": start,
            "parts": parts,
            "units": "each part's value times its scale; see docs/task.md for each value's frame and units",
            "height_scan": {
                "points_forward_left_m": ScanGrid().offsets_m().round(6).tolist(),
                "frame": "the base's yaw frame, centred on the base",
                "value": "clip(base z - ground z at the point - offset, -1, 1)",
                "offset_m": config.height_obs_offset_m,
            },
        },
        "joints": list(actuated_joint_names(morphology.has_slide)),
        "home_qpos": np.asarray(env.home_qpos).round(6).tolist(),
        "default_joint_pos": layout.default_joint_pos.round(6).tolist(),
        "action_scale": layout.action_scale.round(6).tolist(),
        "joint_target_low": layout.ctrl_low.round(6).tolist(),
        "joint_target_high": layout.ctrl_high.round(6).tolist(),
        "joint_target": "clip(default_joint_pos + action_scale * clip(action, -1, 1), low, high), "
                        "the position actuators' targets in joint order",
    }


def _onnx_graph(arrays: dict[str, np.ndarray], action: str, interface: dict):
    """observation [N, obs] → action [N, A] in [-1, 1] and joint_target [N, A]."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes, constants = [], []

    def constant(name: str, value) -> str:
        constants.append(numpy_helper.from_array(np.asarray(value, np.float32), name))
        return name

    def node(op: str, inputs: list[str], output: str, **attributes) -> str:
        nodes.append(helper.make_node(op, inputs, [output], **attributes))
        return output

    action_size = int(arrays["action_size"])
    x = "observation"
    if bool(arrays["normalize"]):
        x = node("Sub", [x, constant("obs_mean", arrays["obs_mean"])], "centred")
        x = node("Div", [x, constant("obs_std", arrays["obs_std"])], "normalised")
    count = sum(1 for key in arrays if key.startswith("kernel_"))
    activation = str(arrays["activation"])
    for i in range(count):
        x = node("MatMul", [x, constant(f"kernel_{i}", arrays[f"kernel_{i}"])], f"matmul_{i}")
        x = node("Add", [x, constant(f"bias_{i}", arrays[f"bias_{i}"])], f"layer_{i}")
        if i < count - 1:
            if activation == "elu":
                x = node("Elu", [x], f"act_{i}", alpha=1.0)
            elif activation == "relu":
                x = node("Relu", [x], f"act_{i}")
            elif activation == "tanh":
                x = node("Tanh", [x], f"act_{i}")
            else:  # swish: x · sigmoid(x)
                x = node("Mul", [x, node("Sigmoid", [x], f"sigmoid_{i}")], f"act_{i}")
    def index(name: str, value: int) -> str:
        if name not in {c.name for c in constants}:
            constants.append(numpy_helper.from_array(np.array([value], np.int64), name))
        return name

    loc = node("Slice", [x, index("loc_start", 0), index("loc_end", action_size), index("feature_axis", 1)], "loc")
    if action == "mode":
        squashed = node("Tanh", [loc], "squashed")
    else:
        if "spread" in arrays:  # one spread per action, the same in every state: folded to its scale
            raw = np.asarray(arrays["spread"], np.float64)
            scale = constant("scale", ((np.logaddexp(raw, 0.0) + float(arrays["min_std"])) * float(arrays["var_scale"])))
        else:
            raw = node("Slice", [x, index("loc_end", action_size), index("raw_end", 2 * action_size),
                              index("feature_axis", 1)], "raw_spread")
            softplus = node("Softplus", [raw], "softplus")
            shifted = node("Add", [softplus, constant("min_std", arrays["min_std"])], "shifted_spread")
            scale = node("Mul", [shifted, constant("var_scale", arrays["var_scale"])], "scale_out")
        # E[tanh(loc + scale · z)] over z ~ N(0, 1), by the Gauss–Hermite nodes `squashed_mean` uses.
        loc3 = node("Unsqueeze", [loc, index("last_axis", -1)], "loc_3d")
        scale3 = node("Unsqueeze", [scale, index("last_axis", -1)], "scale_3d")
        spread = node("Mul", [scale3, constant("hermite_nodes", HERMITE_NODES.reshape(1, GAUSS_HERMITE_NODES))], "spread")
        tanh = node("Tanh", [node("Add", [loc3, spread], "samples")], "tanh_samples")
        weighted = node("MatMul", [tanh, constant("hermite_weights", HERMITE_WEIGHTS.reshape(GAUSS_HERMITE_NODES, 1))],
                        "weighted")
        squashed = node("Squeeze", [weighted, index("last_axis", -1)], "squashed")
    # The env clips the action before it uses it; an exported policy's action is in [-1, 1] already.
    node("Identity", [squashed], "action")
    scaled = node("Mul", ["action", constant("action_scale", interface["action_scale"])], "scaled_action")
    offset = node("Add", [scaled, constant("default_joint_pos", interface["default_joint_pos"])], "unclipped_target")
    low = node("Max", [offset, constant("joint_target_low", interface["joint_target_low"])], "target_above_low")
    node("Min", [low, constant("joint_target_high", interface["joint_target_high"])], "joint_target")
    obs_size = int(arrays["obs_mean"].shape[-1])
    graph = helper.make_graph(
        nodes, "morphbench_policy",
        [helper.make_tensor_value_info("observation", TensorProto.FLOAT, ["batch", obs_size])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", action_size]),
         helper.make_tensor_value_info("joint_target", TensorProto.FLOAT, ["batch", action_size])],
        initializer=constants,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", ONNX_OPSET)],
                              producer_name="morphbench")
    model.ir_version = 8  # readable by onnxruntime 1.14 and later
    onnx.checker.check_model(model)
    return model


def export_policy(run: rundir.RunLike, out_path: str | Path, fmt: str = "onnx", which: str = "best",
                  action: str = "mean") -> tuple[Path, Path]:
    """Write the policy (`fmt`: 'onnx' or 'numpy') to out_path and its interface beside it
    (out_path with .json); returns both paths. Nothing is written unless both can be."""
    if fmt not in FORMATS:
        raise MorphbenchError(f"Unknown export format {fmt!r}; choose one of {', '.join(FORMATS)}.")
    check_policy_action(action)
    if fmt == "numpy" and action != "mean":
        raise MorphbenchError("The NumPy export carries both actions: choose one when loading it (NumpyPolicy).")
    out_path = Path(out_path)
    interface_path = out_path.with_suffix(INTERFACE_SUFFIX)
    if out_path.resolve() == interface_path.resolve():
        raise MorphbenchError(f"The policy file {str(out_path)!r} cannot end in {INTERFACE_SUFFIX}: "
                              f"its interface is written there.")
    if interface_path.is_dir() or interface_path.is_symlink():
        raise MorphbenchError(f"Cannot write {str(interface_path)!r} (the policy's interface): it is a folder or a link.")
    run = rundir.read_run(run)
    arrays = policy_arrays(run, which)
    interface = {**policy_interface(run, which, action), "format": fmt}
    if fmt == "numpy":
        interface["action"] = "chosen when loading: NumpyPolicy(path, 'mean' or 'mode')"
    if fmt == "onnx":
        try:
            model = _onnx_graph(arrays, action, interface)
        except ImportError:
            raise MorphbenchError("ONNX export needs the onnx package: pip install 'morphbench[export]'.") from None
        write_atomically(out_path, lambda tmp: tmp.write_bytes(model.SerializeToString()))
        interface["inputs"] = {"observation": ["batch", interface["observation"]["size"]]}
        interface["outputs"] = {"action": ["batch", int(arrays["action_size"])],
                                "joint_target": ["batch", int(arrays["action_size"])]}
    else:
        save_npz_atomically(out_path, arrays)
    write_text_atomically(interface_path, json.dumps(interface, indent=2))
    return out_path, interface_path
