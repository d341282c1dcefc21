"""Shift policies for tcenv (rule-based baselines and trained policies)."""
