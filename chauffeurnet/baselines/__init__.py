"""End-to-end behavioural-cloning baseline: frames -> one of 7 key combinations.

See ../shared/imitation-driving-baseline.md. The CarRacing half lives here; the network,
preprocessing, class mapping and trainer are dataset-agnostic so that the highway-env half can
reuse them with its own frames and labels.
"""
