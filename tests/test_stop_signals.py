"""SIGINT/SIGTERM held while numba compiles (tether_base.node_runtime.stop_signals_held).

A signal raised inside llvmlite's ctypes callbacks is printed as "Exception ignored" and lost:
CI once saw that traceback from a sim stopped during its warm-up compile.
"""
import subprocess
import sys
import textwrap

import pytest

_CHILD = textwrap.dedent("""
    import os, signal, sys
    from tether_base.node_runtime import install_sigterm_exit, stop_signals_held
    install_sigterm_exit()
    reached = []
    try:
        with stop_signals_held():
            os.kill(os.getpid(), signal.{name})
            for _ in range(1000):  # bytecode runs here: an unheld handler would raise in it
                pass
            reached.append("end of block")
    except {exc} as exc:
        print("raised after", reached, getattr(exc, "code", None))
        sys.exit(0)
    print("not raised")
    sys.exit(3)
""")


@pytest.mark.parametrize("name, exc, code", [("SIGINT", "KeyboardInterrupt", None),
                                             ("SIGTERM", "SystemExit", 143)])
def test_a_stop_signal_inside_the_block_is_raised_when_it_ends(name, exc, code):
    out = subprocess.run([sys.executable, "-c", _CHILD.format(name=name, exc=exc)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip() == f"raised after ['end of block'] {code}", out.stdout


def test_without_the_block_sigint_raises_at_once():
    child = textwrap.dedent("""
        import os, signal
        from tether_base.node_runtime import install_sigterm_exit
        install_sigterm_exit()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10**7):
                pass
            print("not raised")
        except KeyboardInterrupt:
            print("raised")
    """)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "raised", out.stdout + out.stderr


def test_sigint_ignored_by_the_parent_still_stops_a_node():
    """`tethersim run S &` in a script starts the nodes with SIGINT ignored; a node must still
    stop on the runner's SIGINT (issue 9, defect 5)."""
    child = textwrap.dedent("""
        import os, signal, time
        from tether_base.node_runtime import install_sigterm_exit
        install_sigterm_exit()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
            print("not raised")
        except KeyboardInterrupt:
            print("raised")
    """)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60,
                         preexec_fn=lambda: __import__("signal").signal(2, __import__("signal").SIG_IGN))
    assert out.stdout.strip() == "raised", out.stdout + out.stderr
