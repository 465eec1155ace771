"""Inputs that used to hang or slip through: tube sets the rejection sampler never finishes, tube
files that are not files, command stamps from the future, use_sim_time without /clock, and the
nodes' localhost-only discovery default."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

from ctr_sim.core import kinematics
from ctr_sim.driver.command_validation import command_stamp_problem
from ctr_sim.ros_common.dds_defaults import PROFILE_FILE, apply_dds_defaults, apply_fastdds_profile_default, apply_local_discovery_default
from ctr_sim.testing import installed_executable, run_bounded, spin_until
from ctr_sim.core.tubes import MAX_TUBE_FILE_BYTES, MAX_TUBES, Tube, TubeSet, TubeSetError, load_tubes_yaml

pytestmark = pytest.mark.timeout(60)


def tube_yaml(lengths_m, curvature_per_m=5.0) -> str:
    return "tubes:\n" + "".join(f"  - {{length_m: {length}, curvature_per_m: {curvature_per_m}}}\n" for length in lengths_m)


@pytest.mark.parametrize("lengths", [
    (0.1, 0.1),  # equal lengths: the polytope has zero volume in the box, rejection never accepts
    (0.1, 0.1, 0.05),
    tuple(0.2 - 0.02 * i for i in range(8)),  # 8 tubes: acceptance about 2e-6
    tuple([0.1] * MAX_TUBES),
])
def test_sampling_tube_sets_that_hung_the_rejection_sampler_is_bounded(lengths):
    tubes = TubeSet(tuple(Tube(length, 3.0) for length in lengths))
    alpha, beta = run_bounded(lambda: kinematics.sample_joints(tubes, np.random.default_rng(0), 2000))
    assert beta.shape == (2000, len(lengths))
    assert kinematics.extensions_feasible(tubes, beta).all()
    assert np.isfinite(kinematics.tip_positions(tubes, alpha, beta)).all()


def test_the_direct_sampler_is_uniform_like_the_rejection_sampler(monkeypatch):
    tubes = kinematics.paper_tubes(4)
    _, rejection = kinematics.sample_joints(tubes, np.random.default_rng(1), 40_000)
    monkeypatch.setattr(kinematics, "MIN_REJECTION_ACCEPTANCE", 1.0)  # force the direct sampler
    _, direct = kinematics.sample_joints(tubes, np.random.default_rng(2), 40_000)
    assert kinematics.extensions_feasible(tubes, direct).all()
    # Same distribution: means and quartiles per joint agree to sampling noise (~0.5 mm).
    np.testing.assert_allclose(direct.mean(0), rejection.mean(0), atol=6e-4)
    np.testing.assert_allclose(np.percentile(direct, [25, 50, 75], axis=0), np.percentile(rejection, [25, 50, 75], axis=0), atol=1e-3)


def test_the_table1_sets_keep_their_seeded_draws():
    tubes = kinematics.paper_tubes(3)
    assert kinematics.rejection_acceptance(tubes) > kinematics.MIN_REJECTION_ACCEPTANCE
    rng = np.random.default_rng(3)
    _, beta = kinematics.sample_joints(tubes, rng, 4)
    lengths = np.asarray(tubes.lengths_m)
    rng = np.random.default_rng(3)
    first = -rng.random((64, 3)) * lengths
    first = first[kinematics.extensions_feasible(tubes, first, atol_m=0.0)]
    np.testing.assert_array_equal(beta, first[:4])  # still the rejection sampler's stream


def test_too_many_tubes_are_refused_naming_the_field(tmp_path):
    path = tmp_path / "many.yaml"
    path.write_text(tube_yaml([0.1] * 1000))  # about 45 kB: under the file size limit
    with pytest.raises(TubeSetError, match=f"tubes: 1000 tubes is more than the limit of {MAX_TUBES}"):
        run_bounded(lambda: load_tubes_yaml(path), 30.0)
    with pytest.raises(TubeSetError, match="tubes: 100000 tubes is more than the limit"):
        TubeSet(tuple(Tube(0.1, 1.0) for _ in range(100_000)))
    path.write_text(tube_yaml([0.1] * 100_000))
    with pytest.raises(TubeSetError, match="larger than the limit"):
        load_tubes_yaml(path)


def test_tube_files_that_are_not_regular_or_too_large_are_refused(tmp_path):
    with pytest.raises(TubeSetError, match="/dev/zero'. not a regular file"):
        run_bounded(lambda: load_tubes_yaml("/dev/zero"))
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(TubeSetError, match="not a regular file"):
        run_bounded(lambda: load_tubes_yaml(fifo))  # opening it must not wait for a writer
    big = tmp_path / "big.yaml"
    big.write_text(tube_yaml([0.1]) + "#" * MAX_TUBE_FILE_BYTES)
    with pytest.raises(TubeSetError, match="larger than the limit"):
        load_tubes_yaml(big)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00tubes")
    with pytest.raises(TubeSetError, match="not UTF-8"):
        load_tubes_yaml(binary)


def test_command_stamps_from_the_future_or_negative_are_dropped():
    now = 1000.0
    assert command_stamp_problem(0, 0, now, 0.5) is None  # unstamped
    assert command_stamp_problem(999, 800_000_000, now, 0.5) is None  # 0.2 s old
    assert "stale" in command_stamp_problem(998, 0, now, 0.5)
    assert "in the future" in command_stamp_problem(1002, 0, now, 0.5)
    assert "in the future" in command_stamp_problem(2**31 - 1, 0, now, 0.5)
    assert "negative" in command_stamp_problem(-5, 0, now, 0.5)
    assert command_stamp_problem(1002, 0, now, 0.0) is None  # check turned off


def test_local_discovery_is_the_default_unless_the_user_chose():
    env = {}
    assert apply_local_discovery_default(env).startswith("LOCALHOST (default")
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    apply_local_discovery_default(env)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    env = {"ROS_LOCALHOST_ONLY": "0"}
    apply_local_discovery_default(env)
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE" not in env


def test_the_fastdds_profile_is_the_default_unless_the_user_has_one(tmp_path):
    """The shipped profile (intra-process delivery off, docs/faults.md section 4) unless the RMW is another
    DDS or the user names or keeps a profile file of their own."""
    env = {}
    assert "intra-process delivery off" in apply_fastdds_profile_default(env, working_dir=tmp_path)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(PROFILE_FILE) and PROFILE_FILE.is_file()
    assert "<intraprocess_delivery>OFF</intraprocess_delivery>" in PROFILE_FILE.read_text()
    env = {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}
    apply_fastdds_profile_default(env, working_dir=tmp_path)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(PROFILE_FILE)
    for env in ({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, {"FASTRTPS_DEFAULT_PROFILES_FILE": "/mine.xml"},
                {"FASTDDS_DEFAULT_PROFILES_FILE": "/mine.xml"}):
        before = dict(env)
        apply_fastdds_profile_default(env, working_dir=tmp_path)
        assert env == before
    (tmp_path / "DEFAULT_FASTRTPS_PROFILES.xml").write_text("<dds/>")
    env = {}
    assert "working directory" in apply_fastdds_profile_default(env, working_dir=tmp_path) and env == {}
    env = {}
    assert apply_dds_defaults(env).startswith("discovery range LOCALHOST") and "ROS_AUTOMATIC_DISCOVERY_RANGE" in env


# --- in-process sim_node ------------------------------------------------------------------------

rclpy = pytest.importorskip("rclpy")
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from ctr_sim.driver.sim_node import SimNode  # noqa: E402


@pytest.mark.parametrize("lengths", [(0.1, 0.1), tuple(0.2 - 0.02 * i for i in range(8))])
def test_sim_node_serves_a_tube_set_that_used_to_hang_it(ros_context, tmp_path, lengths):
    from ctr_interfaces.srv import ResetRobot, SampleGoal

    path = tmp_path / "tubes.yaml"
    path.write_text(tube_yaml(lengths))
    sim = run_bounded(lambda: SimNode(context=ros_context, parameter_overrides=[Parameter("tubes", value=str(path))]))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sim)
    try:
        for srv_type, name in ((SampleGoal, "sample_goal"), (ResetRobot, "reset_robot")):
            client = sim.create_client(srv_type, name)
            assert spin_until(executor, client.service_is_ready)
            request = srv_type.Request()
            if srv_type is ResetRobot:
                request.randomize = True
            future = client.call_async(request)
            assert spin_until(executor, future.done, 10.0), f"{name} did not answer"
            assert future.result().success
        assert kinematics.extensions_feasible(sim.tubes, sim.extension_m)
    finally:
        executor.shutdown()
        sim.destroy_node()


def test_sim_node_refuses_a_future_stamped_command(ros_context):
    from ctr_interfaces.msg import JointDelta

    sim = SimNode(context=ros_context)
    node = rclpy.create_node("sender", context=ros_context)
    pub = node.create_publisher(JointDelta, "joint_delta", 10)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sim)
    executor.add_node(node)
    try:
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
        before = sim.rotation_rad.copy()
        future = node.get_clock().now() + rclpy.duration.Duration(seconds=3600.0)
        pub.publish(JointDelta(header=_header(future.to_msg()), rotation_delta_rad=[0.01, 0.0, 0.0]))
        assert spin_until(executor, lambda: sim.commands_stale == 1)
        assert "in the future" in sim.last_problem and sim.commands_applied == 0
        np.testing.assert_array_equal(sim.rotation_rad, before)
        negative = JointDelta(header=_header(None), rotation_delta_rad=[0.01, 0.0, 0.0])
        negative.header.stamp.sec = -100
        pub.publish(negative)
        assert spin_until(executor, lambda: sim.commands_stale == 2)
        assert "negative" in sim.last_problem
        pub.publish(JointDelta(header=_header(node.get_clock().now().to_msg()), rotation_delta_rad=[0.01, 0.0, 0.0]))
        assert spin_until(executor, lambda: sim.commands_applied == 1)  # still serving
    finally:
        executor.shutdown()
        sim.destroy_node()
        node.destroy_node()


def _header(stamp):
    from std_msgs.msg import Header

    header = Header()
    if stamp is not None:
        header.stamp = stamp
    return header


def test_use_sim_time_without_clock_is_reported(ros_context):
    sim = SimNode(context=ros_context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    sim.CLOCK_CHECK_S = 0.2
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sim)
    try:
        assert spin_until(executor, lambda: sim.clock_stalled, 10.0)
    finally:
        executor.shutdown()
        sim.destroy_node()


def test_installed_nodes_log_localhost_discovery_by_default(domain_id):
    exe = installed_executable("ctr_sim", "sim_node")
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOCALHOST_ONLY")}
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["PYTHONUNBUFFERED"] = "1"
    proc = subprocess.Popen([str(exe)], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        for line in proc.stdout:
            if "DDS discovery range" in line:
                assert "LOCALHOST (default" in line, line
                break
        else:
            pytest.fail("sim_node exited without logging its discovery range")
    finally:
        os.killpg(proc.pid, 2)
        proc.wait(timeout=20)


def test_booleans_are_not_numbers_for_sim_node_parameters():
    """Found by test_fuzz_parameters: backbone_rate_hz=False was accepted as 0 Hz."""
    from ctr_sim.driver.command_validation import parameter_problem

    for name in ("backbone_rate_hz", "command_timeout_s", "rate_hz", "seed"):
        for value in (False, True):
            assert name in (parameter_problem(name, value) or ""), (name, value)
    assert parameter_problem("backbone_rate_hz", 0.0) is None and parameter_problem("seed", 3) is None
