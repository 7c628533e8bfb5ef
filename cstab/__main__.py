"""`python -m cstab` runs the command line."""

from .cli import main

main()
