"""The README's Python examples, found by their first line, so tests can run them as written."""

from pathlib import Path

README = Path(__file__).parent.parent / "README.md"


def readme_example(title: str):
    """The README's one ```python block whose first line is ``# README example: <title>``."""
    blocks = [b.split("```", 1)[0] for b in README.read_text().split("```python\n")[1:]]
    found = [b for b in blocks if b.startswith(f"# README example: {title}")]
    assert len(found) == 1, f"expected one README example {title!r}, found {len(found)}"
    return compile(found[0], "README.md", "exec")
