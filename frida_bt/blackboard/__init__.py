"""Typed, namespaced blackboard keys and the access behaviours get from their ports."""
