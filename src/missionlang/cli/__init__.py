"""The command line: a thin typer shell, one module per command, no mission logic here."""
