"""Scale-out on a Ray cluster: the benchmark's policies and scenario chunks as Ray tasks, training runs as Tune trials.

Needs the ``ray`` extra (``pip install -e '.[ray]'``). Nothing here is imported by the local paths.
"""
