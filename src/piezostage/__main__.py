"""``python -m piezostage`` runs the command-line interface."""

from .cli import main

main()
