"""Run ``mdrflash sweep`` serially and park it once N chunks are checkpointed.

Used by tests/test_sweep.py to interrupt a sweep (SIGKILL, SIGINT, SIGTERM) at an exact
stage, whatever the machine's load: the first N tasks run normally (and are checkpointed by
the serial executor before the next task starts); the next task writes ``blocked`` on
stdout and waits for a signal instead of solving. The numbers of the finished chunks are
those of a normal run.

    python blocking_sweep.py CONFIG.toml OUT.nc N [extra mdrflash sweep arguments]
"""

import signal
import sys


def main():
    config, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    import mdrflash.cli
    import mdrflash.sweep.task
    solve = mdrflash.sweep.task.solve_chunk
    calls = []

    def blocking(params, r0, r1):
        if len(calls) == n:
            print("blocked", flush=True)
            while True:          # until a signal ends the process (or raises an interrupt)
                signal.pause()
        calls.append((r0, r1))
        return solve(params, r0, r1)

    mdrflash.sweep.task.solve_chunk = blocking
    return mdrflash.cli.main(["sweep", config, "--out", out, "--workers", "1", "--no-progress",
                              *sys.argv[4:]])


if __name__ == "__main__":
    sys.exit(main())
