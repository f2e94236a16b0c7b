#!/usr/bin/python3
"""Self-test of check_layering.py: a small tree that breaks each rule once."""
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_layering  # noqa: E402


def write(root, path, text):
    full = os.path.join(root, path)
    os.makedirs(os.path.dirname(full), exist_ok=True)
    with open(full, "w", encoding="utf-8") as f:
        f.write(text)


def main():
    with tempfile.TemporaryDirectory() as root:
        write(root, "actor/a.cpp", '#include "actor/b.hpp"\n#include "core/x.hpp"\n'
              '#include "learner/l.hpp"\n')
        write(root, "core/m/x.hpp", '#include <vector>\n#include "storage/s.hpp"\n'
              '  #  include <idl/bus/bus.hpp>\n#include "core/y.hpp"\n#include "synthesis/c.hpp"\n')
        write(root, "storage/s.cpp", '#include "cli/command.hpp"\n#include "idl/z.hpp"\n')
        write(root, "synthesis/g.cpp", '#include "cli/command.hpp"\n#include "storage/s.hpp"\n')
        write(root, "learner/l.cpp", '#include "monitor/m.hpp"\n#include "storage/s.hpp"\n')
        write(root, "cli/c.cpp", '#include "learner/l.hpp"\n#include "actor/a.hpp"\n')
        write(root, "core/notes.txt", '#include "cli/ignored.hpp"\n')
        got = sorted((v[0], v[2], v[3]) for v in check_layering.violations(root))
        write(root, "allowed.txt", "# comment\nstorage/s.cpp cli/command.hpp: known\n"
              "core/m/x.hpp storage/gone.hpp: stale\n")
        allowed, errors = check_layering.read_allow_list(os.path.join(root, "allowed.txt"))
    want = sorted([
        ("actor/a.cpp", 3, "role actor/ includes role learner/'s header"),
        ("core/m/x.hpp", 2, "core/ includes a header of storage/"),
        ("core/m/x.hpp", 3, "core/ includes a header of idl/"),
        ("core/m/x.hpp", 5, "core/ includes a header of synthesis/"),
        ("learner/l.cpp", 1, "role learner/ includes role monitor/'s header"),
        ("storage/s.cpp", 1, "storage/ includes a cli/ header (only cli/ may)"),
        ("synthesis/g.cpp", 1, "synthesis/ includes a cli/ header (only cli/ may)"),
    ])
    ok = got == want and not errors and allowed == {("storage/s.cpp", "cli/command.hpp"),
                                                    ("core/m/x.hpp", "storage/gone.hpp")}
    if not ok:
        print(f"check_layering found {got}\nexpected {want}\nallow-list {allowed} {errors}")
        return 1
    print("check_layering_test: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
