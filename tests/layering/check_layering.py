#!/usr/bin/python3
"""Checks that the code's folders include only the layers beneath them.

    check_layering.py ROOT [ALLOW_LIST]

Rules, over every C++ source and header (.cpp .hpp .h .cc .in):
  1. nothing under actor/ learner/ evaluator/ monitor/ core/ storage/ synthesis/ plot/ idl/
     includes a cli/ header: cli/ is the dispatcher, the only layer above the roles;
  2. a role folder (actor, learner, evaluator, monitor) includes no other role's header:
     roles meet on the bus, not in the code;
  3. core/ includes no idl/, storage/, synthesis/, plot/ or role header: the domain code
     knows no DDS, no SQLite, no corpus files and no process.
ALLOW_LIST names known violations, one a line: `FILE INCLUDE: why it is allowed for now`
(# starts a comment). A violation not on the list is printed as FILE:LINE: what is wrong and
makes the exit code 1; an entry that no longer matches a violation is printed as a warning so
that the list can shrink.
"""
import os
import re
import sys

ROLES = ("actor", "learner", "evaluator", "monitor")
CHECKED = ROLES + ("core", "storage", "synthesis", "plot", "idl")
BELOW_CORE = ("idl", "storage", "synthesis", "plot")  # what core/ may not include
SOURCES = (".cpp", ".hpp", ".h", ".cc", ".in")
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')


def rule_broken(folder, header):
    """The rule `header` breaks when included from top-level `folder`, or None."""
    top = header.split("/", 1)[0]
    if "/" not in header:
        return None
    if top == "cli":
        return f"{folder}/ includes a cli/ header (only cli/ may)"
    if folder in ROLES and top in ROLES and top != folder:
        return f"role {folder}/ includes role {top}/'s header"
    if folder == "core" and top in BELOW_CORE + ROLES:
        return f"core/ includes a header of {top}/"
    return None


def violations(root):
    found = []
    for folder in CHECKED:
        for base, dirs, files in os.walk(os.path.join(root, folder)):
            dirs.sort()
            for name in sorted(files):
                if not name.endswith(SOURCES):
                    continue
                path = os.path.join(base, name)
                shown = os.path.relpath(path, root)
                with open(path, encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, start=1):
                        match = INCLUDE.match(line)
                        why = match and rule_broken(folder, match.group(1))
                        if why:
                            found.append((shown, match.group(1), number, why))
    return found


def read_allow_list(path):
    """{(file, include)} from the allow-list; a line without a reason is an error."""
    allowed, errors = set(), []
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, start=1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            entry, _, reason = line.partition(":")
            parts = entry.split()
            if len(parts) != 2 or not reason.strip():
                errors.append(f"{path}:{number}: expected 'FILE INCLUDE: reason'")
                continue
            allowed.add((parts[0], parts[1]))
    return allowed, errors


def main(argv):
    if len(argv) not in (2, 3) or not os.path.isdir(argv[1]):
        print("usage: check_layering.py ROOT [ALLOW_LIST]", file=sys.stderr)
        return 2
    root = os.path.abspath(argv[1])
    allowed, errors = read_allow_list(argv[2]) if len(argv) == 3 else (set(), [])
    for line in errors:
        print(line)
    found = violations(root)
    new = [v for v in found if (v[0], v[1]) not in allowed]
    for shown, header, number, why in new:
        print(f"{shown}:{number}: includes \"{header}\": {why}")
    for shown, header in sorted(allowed - {(v[0], v[1]) for v in found}):
        print(f"warning: allow-list entry '{shown} {header}' is no longer a violation: remove it")
    print(f"check_layering: {len(new)} new violation(s), {len(found) - len(new)} allowed")
    return 1 if new or errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
