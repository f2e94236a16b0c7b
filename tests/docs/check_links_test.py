#!/usr/bin/python3
"""Self-test of check_links.py: a small tree with known dead and live links."""
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_links  # noqa: E402


def write(root, path, text):
    full = os.path.join(root, path)
    os.makedirs(os.path.dirname(full), exist_ok=True)
    with open(full, "w", encoding="utf-8") as f:
        f.write(text)


def main():
    with tempfile.TemporaryDirectory() as root:
        write(root, "a.md", "# Top\n\n## Two words, here!\n\n"
              "[live](sub/x.md#top-thing) [dead](missing.md) `[span](nope.md)`\n"
              "[self](#two-words-here) [bad anchor](#nowhere) [web](https://example.org/x)\n"
              "```\n[fenced](fence.md)\n```\n![picture](pic.png) [folder](sub/)\n")
        write(root, "sub/x.md", "# Top thing\n\n## Run `tool --x`\n\n[up](../a.md#top) [up bad](../a.md#top-2) [code](#run-tool---x)\n")
        write(root, "build/ignored.md", "[dead but in a build folder](nothing.md)\n")
        got = sorted(check_links.check(root))
    want = sorted([
        "a.md:5: dead link 'missing.md': no such file",
        "a.md:6: dead link '#nowhere': no heading #nowhere",
        "a.md:10: dead link 'pic.png': no such file",
        "sub/x.md:5: dead link '../a.md#top-2': no heading #top-2",
    ])
    if got != want:
        print("check_links found:\n  " + "\n  ".join(got) + "\nexpected:\n  " + "\n  ".join(want))
        return 1
    print("check_links_test: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
