"""Random faults for ``benchmarks/soak.py --faults`` (issue #34): the injector thread and the per-fault summary.

Not a script: soak.py imports it. While soak.py's goal stream runs, :class:`FaultInjector` waits an
exponential time (mean ``--fault-every-s``, RNG seeded by ``--fault-seed``), injects one fault drawn
uniformly from :data:`KINDS`, records it, waits again, and so on. A fault starts only after the
previous one has ended (its own calls answered or timed out). The kinds:

``freeze_sim`` / ``freeze_policy``
    SIGSTOP of the node's process group, SIGCONT after a random 0.5-5 s.
``kill_sim``
    SIGKILL of sim_node and a restart with the same parameters (same log file).
``duplicate_sim``
    a second sim_node of the same name and parameters, kept running for 3-6 s after it logged that
    it is up, then stopped (SIGINT).
``service_burst``
    100-300 ``sample_goal`` and 50-150 ``reset_robot`` requests written at once; each must be
    answered within :data:`CALL_TIMEOUT_S`.
``bad_goals``
    a ``follow_path`` of 10 001 poses (the limit is 10 000), a ``reach_goal`` with a NaN coordinate
    and one in an unknown frame, a ``follow_path`` with a NaN waypoint and one in an unknown frame:
    each must be refused (rejected, or accepted and aborted with a message), never succeed nor go unanswered.
``param_storm``
    50-150 ``set_parameters`` requests to policy_node and sim_node at once, a random mix of invalid
    values (out of range, NaN, wrong type, read-only: must be refused) and each parameter's current
    default (must be accepted, and changes nothing).

Each fault's own calls run from a client node of their own (:class:`GraphClient`, its own rclpy
context and thread), every call with a time limit; one that runs out counts as "no answer".
:func:`summarize` joins the fault records with soak.py's goal log: the stream goals around each
fault, whether every one got an answer, and the recovery time (from the injection to the end of the
first stream goal started after it that succeeded; ``recovery_after_end_s`` counts from the fault's
end: the SIGCONT, the duplicate's stop, the last answer of its calls).
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time

import numpy as np

KINDS = ("freeze_sim", "freeze_policy", "kill_sim", "duplicate_sim", "service_burst", "bad_goals", "param_storm")
CALL_TIMEOUT_S = 60.0  # every request of a fault gets this long for its answer
POSE_LIMIT = 10_000  # policy_validation: at most 10 000 poses a path (docs/faults.md, section 5)

# set_parameters values: (node, name, value, must be accepted). The accepted ones are the nodes'
# defaults as soak.py starts them, so the storm changes nothing the stream depends on.
STORM_VALUES = (
    ("policy_node", "goal_tolerance_m", -1.0, False),  # below the range
    ("policy_node", "goal_timeout_s", math.nan, False),
    ("policy_node", "catch_up_periods", 1.5, False),  # an integer parameter
    ("policy_node", "tubes", "paper2", False),  # read-only
    ("policy_node", "goal_tolerance_m", 0.001, True),
    ("policy_node", "goal_timeout_s", 30.0, True),
    ("sim_node", "command_timeout_s", 1e9, False),  # above 3600 s
    ("sim_node", "seed", 1.5, False),
    ("sim_node", "over_limit_policy", "bogus", False),
    ("sim_node", "state_qos", "sensor_data", False),  # read-only
    ("sim_node", "command_timeout_s", 0.5, True),
    ("sim_node", "over_limit_policy", "clip", True),
)


class FaultInjector(threading.Thread):
    """Injects random faults into ``nodes`` (name -> NodeProcess, replaced in place on a restart)."""

    def __init__(self, nodes: dict, start_node, domain_id: int, seed: int, every_s: float, t0: float,
                 kinds=KINDS, first_after_s: float = 5.0):
        super().__init__(name="fault_injector", daemon=True)
        self.nodes, self.start_node, self.domain_id = nodes, start_node, domain_id
        self.rng = np.random.default_rng([seed, 0])  # the times and each fault's own draws
        self.kind_rng = np.random.default_rng([seed, 1])  # the kinds: their order depends on the seed alone
        self.every_s, self.t0, self.kinds, self.first_after_s = every_s, t0, tuple(kinds), first_after_s
        self.records: list[dict] = []
        self.errors: list[str] = []
        self.restarts = 0
        self._halt = threading.Event()
        self._client = None
        self._clients: dict = {}

    # --------------------------------------------------------------------------- loop
    def stop(self, timeout_s: float = 120.0) -> None:
        self._halt.set()
        self.join(timeout_s)

    def run(self) -> None:
        from ctr_policy.nodes.graph_client import GraphClient

        self._client = GraphClient("soak_fault_client", domain_id=self.domain_id)
        try:
            wait = self.first_after_s + float(self.rng.exponential(self.every_s))
            while not self._halt.wait(wait):
                kind = str(self.kind_rng.choice(self.kinds))
                record = {"kind": kind, "t_s": round(time.monotonic() - self.t0, 3)}
                try:
                    record.update(getattr(self, "_" + kind)())
                except Exception as exc:  # noqa: BLE001 - a fault that could not be injected is recorded, the soak goes on
                    record["error"] = f"{type(exc).__name__}: {exc}"
                    self.errors.append(f"{kind}: {record['error']}")
                record["t_end_s"] = round(time.monotonic() - self.t0, 3)
                self.records.append(record)
                wait = float(self.rng.exponential(self.every_s))
        finally:
            for client in self._clients.values():
                self._client.node.destroy_client(client)
            self._client.close()

    # --------------------------------------------------------------------------- faults
    def _freeze(self, name: str) -> dict:
        seconds = float(self.rng.uniform(0.5, 5.0))
        pid = self.nodes[name].pid
        os.killpg(pid, signal.SIGSTOP)
        try:
            time.sleep(seconds)  # the freeze itself
        finally:
            os.killpg(pid, signal.SIGCONT)
        return {"node": name, "frozen_s": round(seconds, 3)}

    def _freeze_sim(self) -> dict:
        return self._freeze("sim_node")

    def _freeze_policy(self) -> dict:
        return self._freeze("policy_node")

    def _kill_sim(self) -> dict:
        old = self.nodes["sim_node"]
        old.kill9()
        old.stop()  # closes its log; the process group is gone already
        self.nodes["sim_node"] = self.start_node("sim_node")
        self.restarts += 1
        return {"node": "sim_node", "old_pid": old.pid, "new_pid": self.nodes["sim_node"].pid}

    def _duplicate_sim(self) -> dict:
        dup = self.start_node("sim_node", duplicate=True)
        try:
            t0 = time.monotonic()
            while "tubes (" not in dup.log_text() and dup.running() and time.monotonic() - t0 < 60.0:
                time.sleep(0.1)
            up_s = time.monotonic() - t0
            seconds = float(self.rng.uniform(3.0, 6.0))
            time.sleep(seconds)
            return {"up_after_s": round(up_s, 3), "kept_s": round(seconds, 3), "duplicate_came_up": "tubes (" in dup.log_text()}
        finally:
            dup.stop()

    def _service(self, srv_type, name: str):
        if name not in self._clients:
            from rclpy.qos import QoSProfile

            self._clients[name] = self._client.node.create_client(srv_type, name, qos_profile=QoSProfile(depth=1000))
        return self._clients[name]

    def _await_all(self, calls: list) -> tuple[int, float]:
        """Spin until every future in ``calls`` is done or CALL_TIMEOUT_S passed; (answered, seconds)."""
        t0 = time.monotonic()
        self._client.spin_until(lambda: all(f.done() for _, f in calls), CALL_TIMEOUT_S)
        for client, future in calls:
            if not future.done():
                client.remove_pending_request(future)
        return sum(f.done() for _, f in calls), time.monotonic() - t0

    def _service_burst(self) -> dict:
        from ctr_interfaces.srv import ResetRobot, SampleGoal

        n_sample, n_reset = int(self.rng.integers(100, 301)), int(self.rng.integers(50, 151))
        sample, reset = self._service(SampleGoal, "sample_goal"), self._service(ResetRobot, "reset_robot")
        if not self._client.spin_until(lambda: sample.service_is_ready() and reset.service_is_ready(), 30.0):
            raise TimeoutError("sim_node's services not available")
        calls = [(sample, sample.call_async(SampleGoal.Request())) for _ in range(n_sample)]
        calls += [(reset, reset.call_async(ResetRobot.Request(randomize=False))) for _ in range(n_reset)]
        answered, seconds = self._await_all(calls)
        return {"sent": len(calls), "answered": answered, "last_answer_s": round(seconds, 3)}

    def _bad_goals(self) -> dict:
        ring = np.array([[0.02 * math.cos(a), 0.02 * math.sin(a), 0.125] for a in np.linspace(0, 2 * math.pi, 50)])
        cases = {
            "follow_path_over_pose_limit": lambda: self._client.follow(np.resize(ring, (POSE_LIMIT + 1, 3)), timeout_s=5.0, wait_s=5.0),
            "reach_nan": lambda: self._client.reach((math.nan, 0.0, 0.12), timeout_s=5.0),
            "reach_unknown_frame": lambda: self._client.reach((0.0, 0.0, 0.12), frame_id="no_such_frame", timeout_s=5.0),
            "follow_path_nan": lambda: self._client.follow(np.vstack([ring[:3], [[0.0, math.nan, 0.12]]]), timeout_s=5.0, wait_s=5.0),
            "follow_path_unknown_frame": lambda: self._client.follow(ring[:3], frame_id="no_such_frame", timeout_s=5.0, wait_s=5.0),
        }
        goals = {}
        for name, send in cases.items():
            try:
                status, result = send()
                message = "" if result is None else result.message
            except TimeoutError as exc:
                status, message = "no answer", str(exc)
            goals[name] = {"status": status, "message": message[:160],
                           "refused": status == "rejected" or (status == "aborted" and bool(message))}
        return {"sent": len(goals), "answered": sum(g["status"] != "no answer" for g in goals.values()),
                "checked": len(goals), "as_expected": sum(g["refused"] for g in goals.values()), "goals": goals}

    def _param_storm(self) -> dict:
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        n = int(self.rng.integers(50, 151))
        picks = [STORM_VALUES[i] for i in self.rng.integers(0, len(STORM_VALUES), n)]
        clients = {node: self._service(SetParameters, f"/{node}/set_parameters") for node in ("policy_node", "sim_node")}
        if not self._client.spin_until(lambda: all(c.service_is_ready() for c in clients.values()), 30.0):
            raise TimeoutError("a node's set_parameters service is not available")
        calls = []
        for node, name, value, _ in picks:
            request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
            calls.append((clients[node], clients[node].call_async(request)))
        answered, seconds = self._await_all(calls)
        as_expected, wrong = 0, {}
        for (node, name, value, accept), (_, future) in zip(picks, calls):
            if not future.done():
                continue
            ok = bool(future.result().results[0].successful)
            if ok == accept:
                as_expected += 1
            else:
                key = f"{node}.{name}={value!r}: {'accepted' if ok else 'refused: ' + future.result().results[0].reason[:100]}"
                wrong[key] = wrong.get(key, 0) + 1
        return {"sent": n, "answered": answered, "last_answer_s": round(seconds, 3),
                "must_refuse": sum(not p[3] for p in picks), "checked": n, "as_expected": as_expected, "not_as_expected": wrong}


# --------------------------------------------------------------------------- summary
def _around(record: dict, goals: list[dict]) -> dict:
    """The stream goals active during the fault and the first one after it; the recovery time."""
    t, t_end = record["t_s"], record["t_end_s"]
    during = [g for g in goals if g["t1"] >= t and g["t0"] <= t_end]
    after = next((g for g in goals if g["t0"] > t_end), None)
    window = during + ([after] if after is not None else [])
    outcomes: dict[str, int] = {}
    reasons: dict[str, int] = {}
    for g in window:
        outcomes[g["status"]] = outcomes.get(g["status"], 0) + 1
        if g["status"] != "succeeded" and g.get("message"):
            reasons[g["message"][:90]] = reasons.get(g["message"][:90], 0) + 1
    recovered = next((g for g in goals if g["t0"] >= t and g["status"] == "succeeded"), None)
    return {"stream_goal_after": after is not None,
            "recovery_after_end_s": None if recovered is None else round(max(recovered["t1"] - t_end, 0.0), 3), "stream_goals": len(window), "stream_outcomes": outcomes, "stream_reasons": reasons,
            "stream_no_answer": sum(g["status"].startswith("no answer") for g in window),
            "recovery_s": None if recovered is None else round(recovered["t1"] - t, 3)}


def summarize(records: list[dict], goals: list[dict]) -> dict:
    """Per-fault records with their stream goals, and a table per kind."""
    faults = []
    for record in records:
        r = {**record, **_around(record, goals)}
        own_ok = r.get("answered", 0) == r.get("sent", 0)
        r["all_answered"] = own_ok and r["stream_no_answer"] == 0 and "error" not in r
        faults.append(r)
    table = {}
    for kind in KINDS:
        rows = [f for f in faults if f["kind"] == kind]
        if not rows:
            continue
        recovery = [f["recovery_s"] for f in rows if f["recovery_s"] is not None]
        table[kind] = {
            "count": len(rows), "all_answered": sum(f["all_answered"] for f in rows),
            "own_calls_sent": sum(f.get("sent", 0) for f in rows), "own_calls_answered": sum(f.get("answered", 0) for f in rows),
            "checked": sum(f.get("checked", 0) for f in rows), "as_expected": sum(f.get("as_expected", 0) for f in rows),
            "stream_no_answer": sum(f["stream_no_answer"] for f in rows),
            "recovery_median_s": float(np.median(recovery)) if recovery else None,
            "recovery_max_s": max(recovery) if recovery else None,
            "recovery_after_end_median_s": float(np.median([f["recovery_after_end_s"] for f in rows if f["recovery_s"] is not None])) if recovery else None,
            "not_recovered": sum(f["recovery_s"] is None and f["stream_goal_after"] for f in rows),
            "no_stream_goal_after": sum(not f["stream_goal_after"] for f in rows),
            "errors": sum("error" in f for f in rows),
        }
    return {"count": len(faults), "by_kind": table, "faults": faults}
