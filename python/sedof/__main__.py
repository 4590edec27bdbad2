"""The ``sedof`` command line from the Python package.

``pip install ./python`` installs the console command ``sedof`` (``[project.scripts]`` in
``pyproject.toml``), which calls :func:`main`; ``python -m sedof ...`` does the same. Both
run the command line's own main function (the one the ``sedof`` binary runs), so every
subcommand, flag, message and exit code is the binary's.
"""

import sys


def main() -> int:
    """Runs ``sedof`` with this process's arguments and returns its exit code.

    Returns
    -------
    int
        0 done, 1 runtime error, 2 invalid input, 3 solver failure, 130 interrupted.

    Examples
    --------
    From a shell::

        sedof run quick-release --no-output --json
    """
    from ._sedof import _main

    return _main(["sedof", *sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
