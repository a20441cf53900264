"""A campaign run as a real subprocess, for the kill-resume test in test_store.py.

python campaign_job.py STORE LOG N_ITEMS DELAY_S WORKERS
Evaluates value² for value in range(N_ITEMS), each task appending its value to LOG and
sleeping DELAY_S, through frbenv.infra.campaign.run_campaign with WORKERS processes (0: in-process).
"""
import os
import sys

from frbenv.infra.campaign import run_campaign

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from parallel_tasks import logged_square  # noqa: E402


def key(item):
    value, _delay_s = item
    return {"value": value}, "test", {"model": "square"}


def main():
    store, log, n_items, delay_s, workers = sys.argv[1:6]
    os.environ["FRBENV_TEST_LOG"] = log            # inherited by the worker processes
    items = [(value, float(delay_s)) for value in range(int(n_items))]
    results = run_campaign("squares", items, logged_square, store, key_fn=key,
                           workers=int(workers) or None, method="grid",
                           settings={"n_items": int(n_items)}, progress=False)
    assert results == [{"square": value * value} for value, _ in items], results
    print("done", len(results))


if __name__ == "__main__":
    main()
