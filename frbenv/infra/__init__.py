"""Infrastructure without physics: the evaluation store (SQLite), executors (processes, Dask) and
campaigns. Any layer may use it; it imports none of them."""
