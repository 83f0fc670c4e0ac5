#!/usr/bin/env python3
"""Lengths of the functions defined at namespace scope in C++ sources (issue 22: none over ~80 lines).

A function starts at a line in column 0 that is not a comment, preprocessor line, namespace, class or struct,
and whose text up to the first '{' has a parameter list; it ends at the '}' in column 0 that closes it. Its
length counts the lines from the signature's first line to the closing brace. Functions defined inside class
bodies are not seen (they are indented); none of ours is long.

Usage: scripts/function_lengths.py [--over N] PATH...   (folders are searched for .cpp and .h files)
"""
import os
import re
import sys

SKIP = re.compile(r"^(#|//|/\*|\*|namespace\b|class\b|struct\b|enum\b|union\b|using\b|template\s*<[^>]*>\s*$|"
                  r"extern\b|typedef\b|static_assert\b|\}|$)")


def functions(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line or line[0].isspace() or SKIP.match(line):
            i += 1
            continue
        # The signature runs until a line ends with '{' (a definition) or ';' (a declaration).
        j = i
        while j < len(lines) and not lines[j].rstrip().endswith(("{", ";")) and j - i < 12:
            j += 1
        if j >= len(lines) or not lines[j].rstrip().endswith("{") or "(" not in " ".join(lines[i:j + 1]):
            i = j + 1
            continue
        if re.search(r"=\s*\{$", lines[j].rstrip()):  # an initialiser, not a body
            i = j + 1
            continue
        k = j + 1
        while k < len(lines) and not lines[k].startswith("}"):
            k += 1
        name = re.search(r"([A-Za-z_][A-Za-z_0-9:~]*(?:operator\S*)?)\s*\(", " ".join(lines[i:j + 1]))
        yield (name.group(1) if name else "?"), i + 1, k - i + 1
        i = k + 1


def main(argv):
    over = 0
    if len(argv) > 1 and argv[0] == "--over":
        over, argv = int(argv[1]), argv[2:]
    files = []
    for root in argv:
        if os.path.isfile(root):
            files.append(root)
            continue
        for folder, _, names in os.walk(root):
            files += [os.path.join(folder, n) for n in names if n.endswith((".cpp", ".h"))]
    found = []
    for path in sorted(files):
        for name, line, length in functions(path):
            if length > over:
                found.append((length, f"{path}:{line}", name))
    for length, where, name in sorted(found, reverse=True):
        print(f"{length:5d}  {name}  {where}")
    print(f"{len(found)} functions over {over} lines", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
