"""Rule-based shift policies: no search, no learning (and the random floor).

``paper`` (the seed paper's sequence), ``rpm-threshold``, ``shift-map``, ``tractive-optimal``,
``tractive-envelope`` and ``random``; each module holds one policy.
"""
