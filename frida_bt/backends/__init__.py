"""Backends: the Protocols in ``base`` and their implementations (sim, fake, later ros2)."""
