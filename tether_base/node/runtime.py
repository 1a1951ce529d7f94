"""What the TetherSim nodes share: exit codes, parameter declaration, signals, a fast wait loop.

Exit codes (the runner and the tests rely on them):
    0 run complete / clean stop, 2 the node could not start (a bad parameter or scenario,
    said in one line naming the parameter, as `tethersim` says bad input; or its peers did not
    appear: start-up timeout), 3 run aborted (fallback policy, lost or silent controller),
    4 simulation or internal error, 130 SIGINT, 143 SIGTERM.

The fast wait loop (`HotLoop`, a private wait set of the hot subscriptions) and the one place
where rclpy internals are used live in tether_base/node/hot_loop.py.
"""

from __future__ import annotations

import importlib
import os
import contextlib
import signal
import sys
from typing import Callable

from tether_base.node.clock_guard import guard_clock
from tether_base.node.hot_loop import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION,
                                       ContextShutdown, HotLoop, hot_qos)
from tether_base.node.parameters import NodeParameterError, declare
from tether_base.node.run_peer import RunPeer
from tether_base.run_identity import RUN_OVER_SAID

__all__ = [
    "EXIT_OK", "EXIT_BAD_PARAMETER", "EXIT_STARTUP_TIMEOUT", "EXIT_ABORTED", "EXIT_ERROR",
    "EXIT_SIGINT", "EXIT_SIGTERM", "NodeParameterError", "StartupTimeout", "declare",
    "HotLoop", "node_session", "run_controller_node", "message_class", "install_sigterm_exit",
    "stop_signals_held", "run_main", "hot_qos", "PeerNode",
    "DEFAULT_HISTORY_DEPTH", "HISTORY_DEPTH_DESCRIPTION",
]

EXIT_OK = 0
EXIT_BAD_PARAMETER = 2  # like `tethersim`'s bad input (it was 1 before issue 19)
EXIT_STARTUP_TIMEOUT = 2
EXIT_ABORTED = 3
EXIT_ERROR = 4
EXIT_SIGINT = 130
EXIT_SIGTERM = 143


class StartupTimeout(RuntimeError):
    """Something a node waits for before its first step did not appear in time."""


def message_class(type_name: str):
    """The generated class of 'pkg/msg/Name' (or 'pkg/Name')."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"message type {type_name!r} must be 'pkg/msg/Name'")
    module = importlib.import_module(f"{parts[0]}.{parts[1]}")
    try:
        return getattr(module, parts[2])
    except AttributeError:
        raise ValueError(
            f"message type {type_name!r}: no {parts[2]} in {parts[0]}.{parts[1]}") from None


_held_signals: list[int] | None = None  # stop signals held by `stop_signals_held` (else None)


def _raise_for_stop_signal(signum: int) -> None:
    if signum == signal.SIGTERM:
        raise SystemExit(EXIT_SIGTERM)
    raise KeyboardInterrupt


def _on_stop_signal(signum, frame) -> None:
    if _held_signals is not None:
        _held_signals.append(signum)
        return
    _raise_for_stop_signal(signum)


def install_sigterm_exit() -> None:
    """SIGTERM raises SystemExit(143) so `finally` blocks run (rclpy alone only shuts down);
    SIGINT raises KeyboardInterrupt; both can be held by `stop_signals_held`.

    Call before rclpy.init(): rclpy's handler then wakes the wait sets and chains to these.
    """
    signal.signal(signal.SIGTERM, _on_stop_signal)
    signal.signal(signal.SIGINT, _on_stop_signal)


@contextlib.contextmanager
def stop_signals_held():
    """Hold SIGINT/SIGTERM's Python exception while native code calls back into Python.

    numba's compiler (llvmlite) runs Python callbacks under ctypes; an exception raised there
    is printed as "Exception ignored ... KeyboardInterrupt" and lost. Inside this block the
    signal is noted and raised when the block ends (rclpy has shut the context down already).
    """
    global _held_signals
    _held_signals = []
    try:
        yield
    finally:
        held, _held_signals = _held_signals, None
        if held:
            _raise_for_stop_signal(held[0])


@contextlib.contextmanager
def node_session(name: str, *, rclpy_signal_handlers: bool = True):
    """rclpy initialised, one node and a single-threaded executor; both torn down on exit.

    rclpy_signal_handlers=False leaves SIGINT/SIGTERM to the caller (the recorder closes its
    log in its own handler); otherwise SIGTERM raises SystemExit(143) so `finally` blocks run.
    Yields (node, executor).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    if rclpy_signal_handlers:
        install_sigterm_exit()
        options = {}
    else:
        # the caller's handlers chain to these; a SIGINT ignored by the parent (`cmd &` in a
        # script) must still stop a node: the runner stops its nodes with SIGINT
        if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        options = {"signal_handler_options": SignalHandlerOptions.NO}
    try:
        rclpy.init(args=sys.argv, **options)
    except RuntimeError as exc:  # rclpy's RCLError: a missing or malformed --params-file, ...
        raise _ros_args_error(name, sys.argv, exc) from None

    node = None
    try:
        node = rclpy.create_node(name)
        guard_clock(node)  # use_sim_time's /clock: a negative time from anyone is dropped
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        yield node, executor
    except Exception as exc:
        # a signal during start-up shuts the context down under whatever rclpy call runs then
        # ("rcl node's context is invalid"): that is the stop, not a node error
        if not isinstance(exc, ContextShutdown) and not rclpy.ok():
            raise ContextShutdown(
                f"stopped during start-up ({type(exc).__name__}: {exc})") from None
        raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def _linger_for_acks(ctl, limit_s: float) -> None:
    """Wait (bounded) until the recorder acknowledged the node's last commands (or estimates): a
    sample the transport dropped is re-sent only while its writer exists."""
    from rclpy.duration import Duration

    pub = ctl.output_publisher
    if pub is not None:
        pub.wait_for_all_acked(Duration(nanoseconds=int(limit_s * 1e9)))


def _ros_args_error(name: str, argv: list[str], exc: Exception) -> NodeParameterError:
    """One line for arguments rclpy refused, naming the params file when there is one."""
    why = " ".join(str(exc).split()).split(", at /")[0]  # rcl's source locations left out
    given = " ".join(argv[1:])
    for i, arg in enumerate(argv[:-1]):
        if arg == "--params-file":
            path = argv[i + 1]
            what = ("a directory" if os.path.isdir(path) else "missing" if not
                    os.path.exists(path) else "not a ROS 2 params file")
            return NodeParameterError(name, "--params-file", path,
                                      f"a readable ROS 2 params file (this one is {what}: {why})")
    return NodeParameterError(name, "--ros-args", given,
                              f"arguments rclpy accepts ({why})")


class PeerNode:
    """What run_controller_node reads of the object its `node_class` makes: the publisher whose
    readers must match before peer_ready (None: none), the node whose states it takes ('' =
    the sim), and its hot loop; `run` is set by run_controller_node."""

    output_publisher = None
    output_readers: int = 0  # the readers the run's wiring gives output_publisher's topic
    state_source: str = ""
    loop: HotLoop
    run: RunPeer

    def after_messages(self) -> None:
        """Called after each wait of the loop, once the messages it took are handled (a node
        that answers only the newest of several queued states answers here)."""


def run_controller_node(name: str, node_class) -> None:
    """`main` of a controller node: it only reacts to states, so it waits on its wait set until
    stopped (SIGINT/SIGTERM are a normal stop, exit 0) or its run is over (RunPeer: the sim's
    end event of the served run, or the sim gone from the graph; exit 0).

    The node object gets `run` (tether_base.node.run_peer.RunPeer: the run it serves, which it
    checks on every message) once its subscriptions exist, before any message is taken."""
    def body() -> int:
        with node_session(name) as (node, executor):
            ctl = node_class(node, executor)
            # peer_ready once the commands (or estimates) reach their consumers' readers
            out = ctl.output_publisher
            watch = ctl.run = RunPeer(node, state_source=ctl.state_source,
                                      outputs=[out] if out is not None else [],
                                      executor=executor, expected_readers=[ctl.output_readers])
            try:
                while not watch.done():
                    ctl.loop.wait(0.05)
                    ctl.after_messages()
                _linger_for_acks(ctl, 5.0)
                sys.stderr.write(f"{name}: {RUN_OVER_SAID}{watch.reason}), stopping\n")
                # twice in full-suite runs a controller hung after this line, in rclpy's
                # destroy_node (the native node teardown, holding the GIL: deaf to SIGINT and
                # SIGTERM) until the runner's SIGKILL; the runner reads the line above and
                # reports that as a hang after the run. Should the teardown take 3 s, every
                # thread's stack goes to the log
                import faulthandler

                faulthandler.dump_traceback_later(3.0, exit=False)
                return EXIT_OK
            finally:
                ctl.loop.destroy()
                watch.destroy()

    run_main(name, body, signal_is_normal_stop=True, hard_exit=True)


def _stop_in_chain(exc: BaseException) -> BaseException | None:
    """The SystemExit or KeyboardInterrupt a stop signal raised, if `exc` wraps one.

    A signal handler runs between Python bytecodes, also inside Python code that native code
    called back (rclpy's message conversion, through pybind11); pybind11 turns the handler's
    exception into a TypeError ("Unable to convert function return value") whose cause is it.
    Seen once in a fresh-clone CI run: the recorder stopped by SIGTERM exited 1, not 0."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, (SystemExit, KeyboardInterrupt)):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def run_main(name: str, body: Callable[[], int], *, signal_is_normal_stop: bool = False,
             hard_exit: bool = False) -> None:
    """Run a node body, map errors to exit codes, print errors as one line naming the node.

    signal_is_normal_stop: SIGINT/SIGTERM end the node with 0 (a controller or recorder is
    stopped that way); otherwise with 130/143 (a sim stopped mid-run did not complete).
    hard_exit: leave with os._exit once the body is done (no atexit handlers, no finalisation:
    only for nodes that hold no file a handler still has to close).
    """
    import faulthandler

    from tether_base.errors import ParameterError, ScenarioError

    try:  # what an executor raises when SIGINT shut the context down outside the hot loop
        from rclpy.executors import ExternalShutdownException
    except ImportError:
        ExternalShutdownException = ContextShutdown

    faulthandler.enable()  # a crash in native code leaves the Python stack in the node's log
    try:
        code = body()
    except (KeyboardInterrupt, ContextShutdown, ExternalShutdownException):  # the signal (rclpy)
        code = EXIT_OK if signal_is_normal_stop else EXIT_SIGINT
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else EXIT_ERROR
        if signal_is_normal_stop and code in (EXIT_SIGINT, EXIT_SIGTERM):
            code = EXIT_OK
    except (NodeParameterError, ParameterError, ScenarioError) as exc:
        sys.stderr.write(f"{name}: error: {exc}\n")
        code = EXIT_BAD_PARAMETER
    except StartupTimeout as exc:
        sys.stderr.write(f"{name}: error: {exc}\n")
        code = EXIT_STARTUP_TIMEOUT
    except Exception as exc:  # anything else: one line, then the traceback for the log
        stop = _stop_in_chain(exc)
        if isinstance(stop, SystemExit):  # a stop signal raised inside a native call (below)
            code = stop.code if isinstance(stop.code, int) else EXIT_ERROR
            if signal_is_normal_stop and code in (EXIT_SIGINT, EXIT_SIGTERM):
                code = EXIT_OK
        elif stop is not None:
            code = EXIT_OK if signal_is_normal_stop else EXIT_SIGINT
        else:
            import traceback

            sys.stderr.write(f"{name}: error: {type(exc).__name__}: {exc}\n")
            traceback.print_exc()
            code = EXIT_ERROR
    sys.stdout.flush()
    sys.stderr.flush()
    if hard_exit:
        # the node, its context and the log are closed by now; what is left is the interpreter's
        # finalisation of native rclpy / Fast DDS objects, which crashed a controller with
        # SIGSEGV about once in thirty stops after a run (never reproduced on demand), so skip it
        os._exit(code)
    sys.exit(code)
