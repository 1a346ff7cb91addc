import sys

import matplotlib

matplotlib.use("Agg")


# A ``glass`` command line in which a signal lands inside compiled code: once at least
# GLASS_TEST_INTERRUPT_COUNT files match the glob GLASS_TEST_INTERRUPT_WHEN and
# GLASS_TEST_INTERRUPT_SKIP (default 0) more such calls have passed, the next call that
# Numba-compiled code makes back into Python (Numba's own ``_numba_unpickle``, run while it
# boxes each array it returns; the hook sits in the memo that function reads) sends the
# process GLASS_TEST_INTERRUPT_SIGNAL (default SIGINT) and runs Python code, so the signal is
# handled inside that callback, in the main thread.
INTERRUPT_HOOK = """
import glob, os, signal, threading
import numba.core.serialize as serialize
when = os.environ["GLASS_TEST_INTERRUPT_WHEN"]
count = int(os.environ.get("GLASS_TEST_INTERRUPT_COUNT", "1"))
skip = [int(os.environ.get("GLASS_TEST_INTERRUPT_SKIP", "0"))]
signum = getattr(signal, os.environ.get("GLASS_TEST_INTERRUPT_SIGNAL", "SIGINT"))
sent = []
def handled_here():
    pass
class InterruptingMemo(dict):
    def __getitem__(self, key):
        if (not sent and threading.current_thread() is threading.main_thread()
                and len(glob.glob(when)) >= count):
            skip[0] -= 1
            if skip[0] < 0:
                sent.append(True)
                os.kill(os.getpid(), signum)
                handled_here()
        return dict.__getitem__(self, key)
serialize._unpickled_memo = InterruptingMemo(serialize._unpickled_memo)
"""
GLASS_INTERRUPTED_IN_COMPILED_CODE = [sys.executable, "-c", INTERRUPT_HOOK + """
from glass_guidance.cli import main
main()
"""]
