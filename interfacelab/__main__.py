"""``python -m interfacelab`` runs the command-line interface."""

from interfacelab.cli.entry import run

if __name__ == "__main__":
    run()
