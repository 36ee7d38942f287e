"""Engine files as a lab has them: the shipped one with some of its tables left out."""

from __future__ import annotations


def without_tables(engine_text: str, *tables: str) -> str:
    """The engine file's text without the named [tables] (each up to the next table header)."""
    out, skip = [], False
    for line in engine_text.splitlines():
        if line.startswith("["):
            skip = line.split("]")[0].strip("[") in tables
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"
