"""``--help`` for the node executables (``sim_node --help``, ``policy_node -h``, ...).

rclpy ignores arguments it does not know, so without this ``sim_node --help`` would start the node
and spin forever. :func:`exit_if_help` looks at the non-ROS arguments (what follows
``--ros-args`` is ROS's), and on ``-h`` / ``--help`` prints the node's docstring and its
parameters with defaults, then exits 0, before ``rclpy.init``.
"""

from __future__ import annotations

import sys
from typing import Iterable


def help_text(executable: str, doc: str, parameters: Iterable[tuple[str, object, str]]) -> str:
    """The help of ``executable``: its docstring, then one line per ``(name, default, description)``."""
    lines = [f"usage: {executable} [--ros-args -p NAME:=VALUE ... | --params-file FILE]", "", (doc or "").strip(), "",
             "parameters (name, default: description):"]
    for name, default, text in parameters:
        lines.append(f"  {name} ({default!r}): {text}")
    return "\n".join(lines) + "\n"


def exit_if_help(executable: str, doc: str, parameters: Iterable[tuple[str, object, str]], argv=None) -> None:
    """Print :func:`help_text` and exit 0 when ``-h``/``--help`` is among the non-ROS arguments."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    if "-h" in argv or "--help" in argv:
        sys.stdout.write(help_text(executable, doc, parameters))
        sys.stdout.flush()
        raise SystemExit(0)


def run_node(executable: str, make_node, args=None, spin=None) -> None:
    """The ``main`` of a node executable: the DDS defaults (local discovery, Fast DDS profile), ``rclpy.init``, build, spin, shut down.

    ``make_node()`` builds the node; a ``ValueError`` from it (a bad parameter, policy or tube file) or
    rclpy's ``ParameterException`` (a value outside a declared range)
    prints ``<executable>: invalid configuration: ...`` and exits 2. ``spin(node)`` defaults to
    ``rclpy.spin``. Ctrl-C and an external shutdown end it quietly.
    """
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    from ctr_sim.ros_common.dds_defaults import apply_dds_defaults

    dds = apply_dds_defaults()
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        node.get_logger().info(f"DDS {dds}")
        (spin or rclpy.spin)(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:  # ours, or rclpy's range check of a declared parameter
        print(f"{executable}: invalid configuration: {exc}", flush=True)
        raise SystemExit(2)
    except Exception:  # noqa: BLE001 - rclpy may raise RCLError from the wait set after a SIGINT shutdown
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
