"""python -m auvdock."""
from .cli import main

raise SystemExit(main())
