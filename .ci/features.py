"""Checks that `pip install ./python` can reuse the workspace build's dependencies.

maturin builds the Python extension (python/, package sedof-python) on its own, and cargo
then enables in each shared dependency only the features that package needs. Where the
workspace build (`cargo test --workspace`, every member and its dev-dependencies)
enables more, the two builds differ and pip compiles most of the dependency tree a second
time (minutes of CI time). python/Cargo.toml lists the missing features; this check
fails, naming the crate and the features to add there, when a change makes the two
disagree again.

Compared are the units compiled for the target (normal and dev dependencies); proc
macros and build scripts, compiled for the host, are left out, as cargo resolves their
features apart.
"""
import collections
import re
import subprocess
import sys


def features(args):
    """Features per package over the target units of `cargo tree ARGS`."""
    out = subprocess.run(
        ["cargo", "tree", "--locked", "--prefix", "depth", "-f", "{p}|{f}"] + args,
        capture_output=True, text=True, check=True,
    ).stdout
    found = collections.defaultdict(set)
    host_depth = None
    for line in out.splitlines():
        m = re.match(r"(\d+)(.*)", line)
        if not m:
            continue
        depth, rest = int(m.group(1)), m.group(2)
        if host_depth is not None and depth > host_depth:
            continue  # below a proc macro: a host unit
        host_depth = None
        package, _, feats = rest.partition("|")
        if "(proc-macro)" in package:
            host_depth = depth
            continue
        name = re.sub(r" \(/[^)]*\)", "", package).replace(" (*)", "").strip()
        found[name] |= {f for f in feats.replace(" (*)", "").strip().split(",") if f}
    return found


def main():
    python = features(["-p", "sedof-python", "-e", "normal"])
    workspace = features(["--workspace", "-e", "normal,dev"])
    bad = [(n, sorted(workspace.get(n, set()) - f), sorted(f - workspace.get(n, set())))
           for n, f in sorted(python.items()) if f != workspace.get(n, set())]
    for name, missing, extra in bad:
        print(f"{name}: the workspace build enables {missing} that sedof-python alone does not"
              + (f" (and sedof-python alone enables {extra})" if extra else "")
              + "; add them to python/Cargo.toml (feature-unification section)", file=sys.stderr)
    if bad:
        sys.exit(1)
    print(f"sedof-python resolves the same features as the workspace build ({len(python)} crates)")


if __name__ == "__main__":
    main()
