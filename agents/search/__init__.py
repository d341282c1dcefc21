"""Policies that simulate their scenario to choose a schedule: ``envelope-search`` and the ``oracle``."""
