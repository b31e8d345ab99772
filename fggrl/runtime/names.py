"""The two reserved names of the machine format (docs/machines.md): the level separator of nested
state names, and the source that stands for every state."""

SEPARATOR = "."
ANY = "*"
