"""The test suite mirrors the packages (``finsler/``, ``systems/``, ``analysis/``, ``papers/``).

This file's folder is put on ``sys.path`` by pytest, so the shared independent references
(``independent_kinematics``, ``readme_examples``, ``rerun_files``, ``locations``) import from
any depth.
"""
