"""Subcommands of ``mrm``; each module has ``register(app)``."""
