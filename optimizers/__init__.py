"""Optimisers that search for HumanoidCrawl-v0 controllers, and the harness that compares them.

The plugin API, the paper's oscillator-graph GA and the CMA-ES and PPO baselines land here
(issues 3-5).
"""
