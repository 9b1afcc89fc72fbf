"""The search's own process: `python -m leaper.planning.worker`, driven by `plan_scene`.

Why a process per search: OMPL seeds its planners and samplers from a global seed that
`RNG.setSeed` may set only before the first sampler exists (later calls are ignored), so a
deterministic search per seed needs a fresh interpreter. A plain subprocess (not
multiprocessing's spawn) also never re-imports the caller's `__main__`, so `plan_scene` works
from unguarded scripts, notebooks and threads alike, and the caller's threads are not copied.

Protocol: the parent writes one pickle (env config, planner config, seed, report, tree_max) to
stdin; the worker writes pickled ("progress", dict) messages and one final ("result",
SearchResult) or ("error", traceback text) to its original stdout. Anything else that writes to
stdout (OMPL, prints) is redirected to stderr so it cannot corrupt the messages.
"""

from __future__ import annotations

import os
import pickle
import sys


def main() -> int:
    channel = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    code = 0
    try:
        import traceback

        from leaper.planning.search import search
        from leaper.scene import Scene

        env_config, cfg, seed, report, tree_max = pickle.load(sys.stdin.buffer)

        def send(message) -> None:
            pickle.dump(message, channel, protocol=pickle.HIGHEST_PROTOCOL)
            channel.flush()

        try:
            scene = Scene.from_config(env_config)
            progress = (lambda d: send(("progress", d))) if report else None
            send(("result", search(scene, cfg, seed, progress=progress, tree_max=tree_max)))
        except BaseException:  # everything goes to the parent, which raises it
            send(("error", traceback.format_exc()))
            code = 1
    finally:
        channel.close()
        sys.stderr.flush()
        # Skip interpreter teardown: nanobind would print "leaked N instances" warnings for
        # OMPL objects (harmless: nanobind reports objects still alive at exit) onto the user's stderr.
        os._exit(code)


if __name__ == "__main__":
    main()
