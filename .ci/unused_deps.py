#!/usr/bin/env python3
"""Unused-dependency check for every Cargo package in the repository.

The same rule as cargo-machete (which CI used to build from source on every
run, ~1m45s of the CI budget): a dependency is used when one of its package's
Rust files names it as a path (`name::`), in `use name`, or in
`extern crate name`. Dependencies listed in
`[package.metadata.cargo-machete] ignored = [...]` are skipped, as machete
does. Exits 1 and names each unused dependency with its manifest.

Usage: python3 .ci/unused_deps.py [ROOT]   (default: the repository root)
"""

import pathlib
import re
import sys
import tomllib

SKIP_DIRS = {"target", ".git", ".venv", "venv", "node_modules"}


def manifests(root):
    """Every Cargo.toml with a [package] under root, outside skipped dirs."""
    for path in sorted(root.rglob("Cargo.toml")):
        if any(part in SKIP_DIRS or part.startswith(".") for part in path.relative_to(root).parts[:-1]):
            continue
        data = tomllib.loads(path.read_text())
        if "package" in data:
            yield path, data


def dependency_tables(data):
    """(table name, {dep: spec}) for normal, dev and build dependencies,
    target-specific ones included."""
    kinds = ("dependencies", "dev-dependencies", "build-dependencies")
    for kind in kinds:
        if kind in data:
            yield kind, data[kind]
    for target, tables in data.get("target", {}).items():
        for kind in kinds:
            if kind in tables:
                yield f"target.{target}.{kind}", tables[kind]


def sources(pkg_dir, other_pkg_dirs):
    """The package's Rust files, not those of packages nested inside it."""
    for path in pkg_dir.rglob("*.rs"):
        rel = path.relative_to(pkg_dir).parts
        if any(part in SKIP_DIRS for part in rel):
            continue
        if any(d != pkg_dir and d in path.parents for d in other_pkg_dirs):
            continue
        yield path


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1])
    found = list(manifests(root))
    pkg_dirs = [p.parent for p, _ in found]
    unused = []
    for manifest, data in found:
        text = "\n".join(p.read_text(errors="replace") for p in sources(manifest.parent, pkg_dirs))
        ignored = set(
            data.get("package", {}).get("metadata", {}).get("cargo-machete", {}).get("ignored", [])
        )
        for table, deps in dependency_tables(data):
            for name in deps:
                if name in ignored:
                    continue
                ident = re.escape(name.replace("-", "_"))
                pattern = rf"(\b{ident}\s*::|\buse\s+{ident}\b|\bextern\s+crate\s+{ident}\b)"
                if not re.search(pattern, text):
                    unused.append(f"{manifest.relative_to(root)}: [{table}] {name}")
    for line in unused:
        print(f"unused dependency: {line}")
    print(f"checked {len(found)} packages: {len(unused)} unused dependencies")
    return 1 if unused else 0


if __name__ == "__main__":
    sys.exit(main())
