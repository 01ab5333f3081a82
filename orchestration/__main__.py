"""python -m auvdock."""
from .cli import console

console()
