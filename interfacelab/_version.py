"""Package version, kept in one place (read by pyproject.toml)."""

__version__ = "0.2.0"
