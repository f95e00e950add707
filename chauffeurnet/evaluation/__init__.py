"""Closed-loop evaluation: rollouts, outcome rules, per-episode metrics, tables and videos."""
