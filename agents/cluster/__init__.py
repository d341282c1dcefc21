"""Scale-out on a Ray cluster: the benchmark's policies and scenario chunks as Ray tasks, training runs as Tune trials.

Needs the ``ray`` extra (``pip install -e '.[ray]'``). Nothing here is imported by the local paths.
"""

#: scenarios per task for batch-invariant policies (``tcenv bench --ray-chunk``): a task costs Ray under a
#: millisecond to schedule, a scenario of a rule-based policy about 0.1 s and one of the oracle's searches
#: about 10 core-seconds; docs/cluster.md has the measurements
DEFAULT_CHUNK = 4
