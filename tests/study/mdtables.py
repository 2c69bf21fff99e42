"""The rows of a Markdown table in a generated page, for the study's tests."""


def table_rows(text: str, first_header: str) -> list[list[str]]:
    """The body rows (cells stripped) of the table whose header starts with first_header."""
    lines = text.splitlines()
    start = next(i for i, s in enumerate(lines) if s.startswith(f"| {first_header} |"))
    rows = []
    for s in lines[start + 2:]:
        if not s.startswith("|"):
            break
        rows.append([c.strip() for c in s.strip().strip("|").split("|")])
    return rows
