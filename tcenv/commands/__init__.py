"""Implementations of the ``tcenv`` subcommands (faces for people)."""
