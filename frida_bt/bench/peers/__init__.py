"""Peer planners the benches compare against, each run in its own environment."""
