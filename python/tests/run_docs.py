"""Runs every ```python block of the README and of docs/python.md as a reader would:
in order, in one interpreter, started in an empty folder, with the measured records'
folder in the environment variable D, the package's `bin` (its `sedof` command) on
PATH and matplotlib's non-interactive backend. A block may import the standard library,
sedof, numpy, pandas, matplotlib and dask (distributed) only.

A line `print(...)  # TEXT` is a printed value the doc promises: what the call prints
must equal TEXT (where TEXT holds `...`, those parts match anything). A block fails the
run with its file and line.

    D=$(realpath ../shared/data/guenther2007) python python/tests/run_docs.py

Arguments: the Markdown files (default: README.md docs/python.md of this checkout).
Exit status: 0 when every block ran and every printed value matched, 1 otherwise, 2 when
D is not set.
"""

from __future__ import annotations

import ast
import builtins
import io
import os
import pathlib
import re
import sys
import tempfile
import tokenize

REPO = pathlib.Path(__file__).resolve().parents[2]
ALLOWED = {"sedof", "numpy", "pandas", "matplotlib", "dask", "distributed"}
FENCE = re.compile(r"^```python[ \t]*$")


def blocks(path: pathlib.Path):
    """(first line number, code) of each ```python block of a Markdown file."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        if FENCE.match(lines[i]):
            start, body = i + 2, []
            i += 1
            while i < len(lines) and lines[i].rstrip() != "```":
                body.append(lines[i])
                i += 1
            out.append((start, "\n".join(body) + "\n"))
        i += 1
    return out


def promised(code: str) -> dict[int, str]:
    """{line: TEXT} of the `print(...)  # TEXT` lines of a block (1-based in the block)."""
    found = {}
    for tok in tokenize.generate_tokens(io.StringIO(code).readline):
        if tok.type == tokenize.COMMENT:
            line = tok.line.lstrip()
            if line.startswith("print("):
                found[tok.start[0]] = tok.string[1:].strip()
    return found


def check_imports(tree: ast.AST, where: str) -> None:
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        for n in names:
            top = n.split(".")[0]
            if top not in ALLOWED and top not in sys.stdlib_module_names:
                raise SystemExit(f"{where}: imports {n}, which the docs may not use")


def matches(expected: str, got: str) -> bool:
    pattern = ".*".join(re.escape(part) for part in expected.split("..."))
    return re.fullmatch(pattern, got, re.S) is not None


def main(argv: list[str]) -> int:
    files = [pathlib.Path(a).resolve() for a in argv] or [REPO / "README.md", REPO / "docs" / "python.md"]
    if not os.environ.get("D"):
        print("run_docs: set D to the measured records' folder (export D=$(realpath ../shared/data/guenther2007))",
              file=sys.stderr)
        return 2
    os.environ["PATH"] = str(pathlib.Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", "")
    os.environ["MPLBACKEND"] = "Agg"
    scratch = tempfile.mkdtemp(prefix="sedof-docs-")
    os.chdir(scratch)
    namespace: dict = {"__name__": "__main__", "__builtins__": builtins}
    printed: list[tuple[str, int, str]] = []
    real_print = builtins.print

    def recording_print(*args, **kwargs):
        if "file" not in kwargs:
            frame = sys._getframe(1)
            buf = io.StringIO()
            real_print(*args, **{**kwargs, "file": buf})
            printed.append((frame.f_code.co_filename, frame.f_lineno, buf.getvalue().rstrip("\n")))
        real_print(*args, **kwargs)

    failures, ran, checked = [], 0, 0
    for path in files:
        shown = os.path.relpath(path, REPO)
        for start, code in blocks(path):
            where = f"{shown}:{start}"
            # Line numbers of the block as in the Markdown file, for tracebacks.
            source = "\n" * (start - 1) + code
            tree = ast.parse(source, filename=shown)
            check_imports(tree, where)
            printed.clear()
            builtins.print = recording_print
            try:
                exec(compile(tree, shown, "exec"), namespace)
            except BaseException as e:  # noqa: BLE001 - report which block failed
                import traceback

                failures.append(f"{where}: the block raised {type(e).__name__}: {e}\n{traceback.format_exc()}")
                continue
            finally:
                builtins.print = real_print
            ran += 1
            for line, expected in promised(code).items():
                at = start - 1 + line
                got = [text for f, ln, text in printed if f == shown and ln == at]
                checked += 1
                if not got:
                    failures.append(f"{shown}:{at}: printed nothing; the doc says {expected!r}")
                elif not matches(expected, got[0]):
                    failures.append(f"{shown}:{at}: printed {got[0]!r}; the doc says {expected!r}")
    for f in failures:
        real_print(f, file=sys.stderr)
    real_print(f"run_docs: {ran} blocks ran, {checked} printed values checked, {len(failures)} failures "
               f"(in {scratch})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
