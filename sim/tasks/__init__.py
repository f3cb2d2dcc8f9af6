"""Built-in task files (package data)."""
