"""``python -m vecmech`` runs the command-line interface."""

from .cli import entry

entry()
