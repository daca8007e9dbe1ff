"""Paths: track a sequence of targets with smooth joints (adaptive tunneling)."""
