"""``python -m eventlog`` runs the command line."""

from eventlog.cli import command

command()
