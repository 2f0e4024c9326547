"""The application layer: the ``finsler`` command, its config files and the demo."""
