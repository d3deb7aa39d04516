"""The console every command of the three tools writes its errors and progress to (stderr)."""

from __future__ import annotations

from rich.console import Console

console = Console(stderr=True)
