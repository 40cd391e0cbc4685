"""Ctrl-C is the user's interrupt wherever it lands: exit 130, "interrupted", no traceback.

Two places where Python cannot raise it as it does elsewhere, each forced here for real (a
SIGINT this process sends itself), in a fresh interpreter whose main thread has Python's own
SIGINT handler, as `brakelab` run from a terminal:

- inside a callback from C (numba's LLVM calls back into Python; here libc's ``qsort`` through
  ctypes): the KeyboardInterrupt cannot leave the callback, Python prints "Exception ignored
  ..." with a traceback and the C code goes on;
- inside C++ that turns it into another exception (matplotlib's Agg: "Invalid bounding box").
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

APP = textwrap.dedent('''
    import ctypes, ctypes.util, os, signal, sys, time
    import typer
    from brakelab.cli.common import handle_errors

    app = typer.Typer()

    def interrupt_me():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)  # Python runs its handler at the next instruction, here

    @app.command()
    @handle_errors
    def main(where: str) -> None:
        if where == "callback":
            libc = ctypes.CDLL(ctypes.util.find_library("c"))
            CMP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int))
            calls = []

            def cmp(a, b):
                if not calls:
                    interrupt_me()
                calls.append(1)
                return a[0] - b[0]

            data = (ctypes.c_int * 8)(5, 3, 8, 1, 9, 2, 7, 4)
            libc.qsort(data, len(data), ctypes.sizeof(ctypes.c_int), CMP(cmp))
            print("sorted", list(data)[:3])
        elif where == "other":
            try:
                interrupt_me()
            except KeyboardInterrupt:
                raise ValueError("Invalid bounding box") from None
        elif where == "none":
            raise ValueError("a real bug")

    app()
''')


def _run(where: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", APP, where], capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to itself")
def test_ctrl_c_inside_a_callback_from_c_exits_130_without_a_traceback():
    proc = _run("callback")
    assert proc.returncode == 130, proc.stderr
    assert "interrupted" in proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr, proc.stderr
    assert "sorted" in proc.stdout  # the C code went on to the end of its work
    assert proc.stderr.count("interrupted") == 1


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to itself")
def test_ctrl_c_that_c_code_turns_into_another_exception_exits_130():
    proc = _run("other")
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.count("interrupted") == 1 and "Traceback" not in proc.stderr, proc.stderr


def test_an_exception_without_ctrl_c_is_still_a_bug_with_its_traceback():
    proc = _run("none")
    assert proc.returncode == 1
    assert "a real bug" in proc.stderr and "Traceback" in proc.stderr
