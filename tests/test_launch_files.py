"""The launch files of ctr_bringup name executables, parameter files and parameters that exist.

The ``launch`` package is not among the wheels here, so the launch files are read as Python ASTs:
every ``Node(package=..., executable=..., parameters=[<share>/config/<file>, ...])`` is checked
against the installed packages, and each node is started for real from its installed executable
with ``--ros-args --params-file <installed file>`` (what launch does), and asked over its
list_parameters / get_parameters services that it declares every name of the file and took its
value. Where ``launch`` imports (a full ROS 2 install), the descriptions are also generated.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")
from ament_index_python.packages import get_package_share_directory  # noqa: E402

from ctr_policy.nodes.graph_client import GraphClient  # noqa: E402
from ctr_policy.testing.processes import NodeProcess  # noqa: E402
from ctr_sim.testing import allocate_domain_id, installed_executable  # noqa: E402

SHARE = Path(get_package_share_directory("ctr_bringup"))
LAUNCH_FILES = sorted((SHARE / "launch").glob("*.launch.py"))


def _literal_strings(node) -> list[str]:
    return [n.value for n in ast.walk(node) if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def launch_nodes(path: Path) -> list[dict]:
    """``package``, ``executable``, ``name``, parameter files and whether a condition guards it, per Node(...)."""
    nodes = []
    for call in ast.walk(ast.parse(path.read_text())):
        if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "Node":
            kw = {k.arg: k.value for k in call.keywords}
            files = [s for s in _literal_strings(kw["parameters"]) if s.endswith(".yaml")] if "parameters" in kw else []
            nodes.append({"package": kw["package"].value, "executable": kw["executable"].value, "name": kw["name"].value,
                          "param_files": files, "optional": "condition" in kw})
    return nodes


def test_the_launch_files_are_installed():
    assert {p.name for p in LAUNCH_FILES} == {"sim_policy.launch.py", "sim_trainer.launch.py"}


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_files_name_installed_executables_and_files(path):
    nodes = launch_nodes(path)
    assert len([n for n in nodes if not n["optional"]]) == 2
    for node in nodes:
        if node["optional"]:  # rviz2: only with rviz:=true, from a full ROS install
            continue
        exe = installed_executable(node["package"], node["executable"])  # FileNotFoundError naming it if not
        assert exe.is_file() and os.access(exe, os.X_OK), exe
        for name in node["param_files"]:
            file = SHARE / "config" / name
            assert file.is_file(), file
            # '/**' (any node name, any namespace): a '<node name>:' key is silently ignored under a namespace
            assert list(yaml.safe_load(file.read_text())) == ["/**"], f"{name}: top-level key must be '/**'"


def _declared_arguments(path: Path) -> set[str]:
    return {call.args[0].value for call in ast.walk(ast.parse(path.read_text()))
            if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "DeclareLaunchArgument"}


def test_launch_files_take_a_namespace_frame_prefix_and_the_policy_choices():
    assert _declared_arguments(SHARE / "launch" / "sim_policy.launch.py") >= {
        "tubes", "namespace", "frame_prefix", "base_xyz_m", "policy_path", "controller", "rviz"}
    assert _declared_arguments(SHARE / "launch" / "sim_trainer.launch.py") >= {"tubes", "namespace", "frame_prefix"}
    for path in LAUNCH_FILES:
        for call in ast.walk(ast.parse(path.read_text())):
            if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "Node" and \
                    {k.arg for k in call.keywords} >= {"parameters"}:
                assert "namespace" in {k.arg for k in call.keywords}, f"{path.name}: a node without namespace"


def _node_parameters(client: GraphClient, node_name: str, timeout_s: float = 60.0) -> dict:
    from rcl_interfaces.srv import GetParameters, ListParameters
    from rclpy.parameter import parameter_value_to_python

    lister = client.node.create_client(ListParameters, f"/{node_name}/list_parameters")
    getter = client.node.create_client(GetParameters, f"/{node_name}/get_parameters")
    assert client.spin_until(lambda: lister.service_is_ready() and getter.service_is_ready(), timeout_s), f"{node_name} did not come up"
    future = lister.call_async(ListParameters.Request())
    assert client.spin_until(future.done, timeout_s)
    names = list(future.result().result.names)
    future = getter.call_async(GetParameters.Request(names=names))
    assert client.spin_until(future.done, timeout_s)
    return {n: parameter_value_to_python(v) for n, v in zip(names, future.result().values)}


@pytest.mark.timeout(240)
def test_each_node_starts_with_its_parameter_file_and_takes_every_value(tmp_path):
    targets = {}
    for path in LAUNCH_FILES:
        for node in launch_nodes(path):
            for name in node["param_files"]:
                targets[(node["package"], node["executable"], node["name"])] = SHARE / "config" / name
    # One node at a time, each on a domain of its own: trainer_node refuses to start beside a
    # policy_node that publishes on joint_delta (one controller at a time), as a launch of both would.
    for (pkg, exe, node_name), file in targets.items():
        with allocate_domain_id() as domain:
            _check_node_takes_its_file(tmp_path, pkg, exe, node_name, file, domain.value)


def _check_node_takes_its_file(tmp_path, pkg, exe, node_name, file, domain_id):
    # In a namespace, as a second robot would run: the '/**' key applies there too.
    process = NodeProcess(pkg, exe, {}, domain_id, tmp_path / f"{exe}.log",
                          ros_args=["-r", "__ns:=/robot1", "--params-file", str(file)], cwd=tmp_path)
    client = GraphClient("launch_check", domain_id=domain_id)
    try:
        expected = yaml.safe_load(file.read_text())["/**"]["ros__parameters"]
        actual = _node_parameters(client, f"robot1/{node_name}")
        missing = sorted(set(expected) - set(actual))
        assert not missing, f"{file.name}: not parameters of {node_name}: {missing}"
        for key, value in expected.items():
            if isinstance(value, (int, float, list)):
                assert actual[key] == pytest.approx(value), key
            else:
                assert actual[key] == value, key
    finally:
        client.close()
        process.stop()


def test_launch_descriptions_generate_where_launch_is_installed():
    pytest.importorskip("launch")
    pytest.importorskip("launch_ros")
    import importlib.util

    for path in LAUNCH_FILES:
        spec = importlib.util.spec_from_file_location(path.stem.replace(".", "_"), path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        assert module.generate_launch_description().entities
