"""The package version, in one place (the wheel, the CLI and the CSV sidecar read it)."""

__version__ = "0.1.0"
