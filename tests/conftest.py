import sys

import matplotlib

matplotlib.use("Agg")


# A ``glass`` command line in which a signal lands inside compiled code: once at least
# GLASS_TEST_INTERRUPT_COUNT files match the glob GLASS_TEST_INTERRUPT_WHEN and
# GLASS_TEST_INTERRUPT_SKIP (default 0) more such calls have passed, the next call that
# Numba-compiled code makes back into Python (``_numba_unpickle``, made while it boxes each
# array it returns) sends the process GLASS_TEST_INTERRUPT_SIGNAL (default SIGINT) and runs
# Python code, so the signal is handled inside that callback, in the main thread. The hook is
# installed before Numba first calls it (Numba keeps the function it finds then).
INTERRUPT_HOOK = """
import glob, os, signal, threading
import numba.core.serialize as serialize
unpickle = serialize._numba_unpickle
when = os.environ["GLASS_TEST_INTERRUPT_WHEN"]
count = int(os.environ.get("GLASS_TEST_INTERRUPT_COUNT", "1"))
skip = [int(os.environ.get("GLASS_TEST_INTERRUPT_SKIP", "0"))]
signum = getattr(signal, os.environ.get("GLASS_TEST_INTERRUPT_SIGNAL", "SIGINT"))
sent = []
def handled_here():
    pass
def interrupted_unpickle(address, bytedata, hashed):
    if (not sent and threading.current_thread() is threading.main_thread()
            and len(glob.glob(when)) >= count):
        skip[0] -= 1
    if not sent and skip[0] < 0:
        sent.append(True)
        os.kill(os.getpid(), signum)
        handled_here()
    return unpickle(address, bytedata, hashed)
serialize._numba_unpickle = interrupted_unpickle
"""
GLASS_INTERRUPTED_IN_COMPILED_CODE = [sys.executable, "-c", INTERRUPT_HOOK + """
from glass_guidance.cli import main
main()
"""]
