"""``run_node``: the one ``main()`` of every node executable (the Jazzy pattern).

It checks the ``--params-file`` s before rcl reads them, initialises rclpy, builds the node,
spins it on a SingleThreadedExecutor and shuts down cleanly on Ctrl-C or an external shutdown.
Bad input ends the process with ONE line on stderr naming the node, the file and the parameter,
and exit code 2, never a traceback:

- a missing, unreadable or malformed parameter file (``--params-file``);
- an unknown parameter name (the close known names suggested), a wrong type or an
  out-of-range value (:class:`~qcbrl_ros.params.ParamError` from :meth:`Schema.declare`);
- any of the node's own ``start_errors`` (a corrupt case-base file...).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from qcbrl_ros.params import ParamError, ParamsFileError, params_files, read_params_file

EXIT_BAD_INPUT = 2


def _say(node_name: str, message: str) -> int:
    print(f"{node_name}: {message}", file=sys.stderr, flush=True)
    return EXIT_BAD_INPUT


def param_source(args: Sequence[str]) -> str:
    """Where parameter values came from, for error messages: the files, or the command line."""
    files = params_files(args)
    if files:
        return "params file " + ", ".join(files)
    return "command line" if "-p" in args or "--param" in args else "defaults"


def spin_quietly(executor: Any) -> None:
    """Spin ``executor`` (on a helper thread of a tool, not a node's ``main``) until its
    context shuts down, which ends the spin with an error."""
    try:
        executor.spin()
    except Exception:  # noqa: BLE001  (shutdown of the context ends the spin)
        pass


def run_node(
    make_node: Callable[[], Any],
    node_name: str,
    args: Sequence[str] | None = None,
    start_errors: tuple[type[BaseException], ...] = (),
) -> int:
    """Run the node ``make_node()`` builds until Ctrl-C or shutdown; return the exit code.

    Args:
        make_node: builds the node on the default context (after ``rclpy.init``).
        node_name: the node's name, for messages.
        args: the process arguments (default ``sys.argv``).
        start_errors: exceptions of the node's constructor that are bad input (one line, 2).

    Returns:
        0 after a clean shutdown, 2 for bad input.
    """
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    argv = list(sys.argv if args is None else args)
    try:
        for path in params_files(argv):
            read_params_file(path)
    except ParamsFileError as exc:
        return _say(node_name, str(exc))
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # noqa: BLE001 - rcl's argument/parameter-file parser (RCLError)
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return _say(node_name, f"bad ROS arguments ({param_source(argv)}): {first}")
    node = None
    try:
        # The executor first: a node says it is ready in its constructor, and a Ctrl-C right
        # after that line must not land inside Executor.__init__ (a half-built executor's
        # __del__ then prints a traceback at exit).
        executor = SingleThreadedExecutor()
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except ParamError as exc:
        return _say(node_name, f"{param_source(argv)}: {exc}")
    except start_errors as exc:
        return _say(node_name, str(exc))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # Ctrl-C's handler shuts the context down; when that lands while the executor builds
        # its wait set, rcl says "the given context is not valid" instead of the executor
        # raising ExternalShutdownException: the same clean shutdown. Any other rcl error
        # (context still valid) is a real one.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
