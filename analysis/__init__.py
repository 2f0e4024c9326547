"""Analyses of locomotor systems: connections, gaits, displacement, cost, optimal gaits, output."""

__all__: list[str] = []
