#!/usr/bin/python3
"""Checks every relative link of every Markdown file in the repository.

    check_links.py ROOT

A link is [text](target) or an image ![alt](target) outside code spans and fenced
code blocks. A target with a scheme (https:, mailto:) is not checked. Every other target
must name a file or folder that exists, relative to the Markdown file (or to ROOT when it
starts with /); a #anchor on a Markdown file (or a bare #anchor, the same file) must be the
slug of one of its headings, made as GitHub makes it (lower case, punctuation dropped,
spaces to hyphens, -1, -2, ... for repeats). Prints FILE:LINE: what is wrong for each dead
link and exits 1 if there is one, 0 otherwise.
"""
import os
import re
import sys

SKIP_DIRS = {".git", "node_modules"}
LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^\s*(```|~~~)")
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1")
HEADING = re.compile(r"^\s{0,3}#{1,6}\s+(.*?)\s*#*\s*$")


def markdown_files(root):
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.startswith("build"))
        for name in sorted(files):
            if name.endswith(".md"):
                yield os.path.join(folder, name)


def prose_lines(path, blank_code_spans=True):
    """(line number, text) of the lines outside fenced code, code spans blanked unless not."""
    in_fence = None
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, start=1):
            fence = FENCE.match(line)
            if fence:
                if in_fence is None:
                    in_fence = fence.group(1)
                elif fence.group(1) == in_fence:
                    in_fence = None
                continue
            if in_fence is None:
                yield number, (CODE_SPAN.sub(lambda m: " " * len(m.group(0)), line)
                               if blank_code_spans else line)


def slug(text):
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # a link in a heading: its text
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path, cache={}):
    if path not in cache:
        seen = {}
        for _, line in prose_lines(path, blank_code_spans=False):
            heading = HEADING.match(line)
            if heading:
                base = slug(heading.group(1))
                count = seen.get(base, 0)
                seen[base] = count + 1
                seen.setdefault(base if count == 0 else f"{base}-{count}", 1)
        cache[path] = set(seen)
    return cache[path]


def check(root):
    dead = []
    for path in markdown_files(root):
        shown = os.path.relpath(path, root)
        for number, line in prose_lines(path):
            for match in LINK.finditer(line):
                target = match.group(1)
                if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
                    continue
                file_part, _, anchor = target.partition("#")
                if file_part:
                    base = root if file_part.startswith("/") else os.path.dirname(path)
                    resolved = os.path.normpath(os.path.join(base, file_part.lstrip("/")))
                else:
                    resolved = path
                if not os.path.exists(resolved):
                    dead.append(f"{shown}:{number}: dead link '{target}': no such file")
                elif anchor and resolved.endswith(".md") and anchor.lower() not in anchors(resolved):
                    dead.append(f"{shown}:{number}: dead link '{target}': no heading #{anchor}")
    return dead


def main(argv):
    if len(argv) != 2 or not os.path.isdir(argv[1]):
        print("usage: check_links.py ROOT", file=sys.stderr)
        return 2
    dead = check(os.path.abspath(argv[1]))
    for line in dead:
        print(line)
    print(f"check_links: {len(dead)} dead link(s)")
    return 1 if dead else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
