"""The pinik command."""
