#!/usr/bin/env python3
"""Lists the declarations of the installed (public) headers that carry no comment.

A declaration at namespace or class scope (a type, a function, a field, an enumerator list) counts as
commented when a comment sits on its own line, or closes the paragraph above it: a comment line followed by
declarations with no blank line between covers them all (fields of one kind, overloads). Access sections
after `private:` and `protected:` are skipped, and so are the bodies of inline functions.

    scripts/api_comments.py [--list] [HEADER...]   (default: every installed header under src/)
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def internal_headers():
    text = (ROOT / "cmake" / "SieveInstall.cmake").read_text()
    block = re.search(r"set\(SIEVE_INTERNAL_HEADERS(.*?)\)", text, re.S).group(1)
    return set(block.split())


def installed_headers():
    internal = internal_headers()
    for path in sorted((ROOT / "src").rglob("*.h")):
        if str(path.relative_to(ROOT / "src")) not in internal:
            yield path


SKIP = re.compile(r"^\s*(#|//|namespace\b|}\s*(//.*)?$|};|public:|using namespace|template\s*<[^>]*>\s*$|$)")


def undocumented(path):
    found = []
    depth = 0            # brace depth
    scopes = []          # per open brace: 'ns', 'class', 'body', 'enum'
    private = []         # per class scope: inside a private/protected section
    covered = False      # the paragraph above has a comment
    pending = ""         # a declaration spanning several lines
    for number, line in enumerate(path.read_text().splitlines(), 1):
        stripped = line.strip()
        in_body = any(s in ("body", "enum") for s in scopes)
        in_private = bool(private) and private[-1] and scopes and scopes[-1] == "class"
        if not stripped:
            covered = False
        elif stripped.startswith("//"):
            covered = True
        elif not in_body and not pending and not in_private and not SKIP.match(line) \
                and not stripped.startswith(("private:", "protected:")):
            if "//" not in line and not covered:
                found.append((number, stripped))
        if stripped.startswith(("private:", "protected:")) and private:
            private[-1] = True
        elif stripped.startswith("public:") and private:
            private[-1] = False
        code = line.split("//")[0]
        pending = "" if code.rstrip().endswith((";", "{", "}", ":")) or not code.strip() else "x"
        for ch in code:
            if ch == "{":
                head = code.split("{")[0]
                if re.search(r"\bnamespace\b", head):
                    scopes.append("ns")
                elif re.search(r"\benum\b", head):
                    scopes.append("enum")
                elif re.search(r"\b(struct|class|union)\b", head) and ")" not in head:
                    scopes.append("class")
                    private.append(bool(re.search(r"\bclass\b", head)))
                else:
                    scopes.append("body")
            elif ch == "}":
                if scopes:
                    if scopes.pop() == "class":
                        private.pop()
    return found


def main(args):
    show = "--list" in args
    paths = [pathlib.Path(a) for a in args if a != "--list"] or list(installed_headers())
    total = 0
    for path in paths:
        missing = undocumented(path)
        total += len(missing)
        if missing:
            print(f"{len(missing):4d}  {path.relative_to(ROOT) if path.is_absolute() else path}")
            if show:
                for number, text in missing:
                    print(f"        {number}: {text}")
    print(f"{total} declarations without a comment in {len(paths)} headers")


if __name__ == "__main__":
    main(sys.argv[1:])
