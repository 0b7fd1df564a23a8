#!/usr/bin/env python3
"""Worst-case stack depth of hda_fsw from GCC's -fcallgraph-info=su files (.ci).

usage: stack_report.py [--limit BYTES] [--root main] CI_FILE...

Reads every node (function, static frame size from -fstack-usage, "dynamic"
qualifiers) and every call edge; resolves the indirect calls listed in
INDIRECT below (a call through a function pointer whose possible targets are
known from the code); then
  - FAILS if the call graph has a cycle (recursion, direct or mutual), anywhere
    in the files given, reachable or not;
  - FAILS if a function has an unbounded dynamic frame (alloca / VLA), or an
    indirect call not listed in INDIRECT;
  - prints the worst-case path from --root and FAILS if its depth plus the
    allowance for external (libc / libm) calls exceeds --limit.
External functions (no frame size in the graph: libc, libm, compiler built-ins)
are charged EXTERNAL_ALLOWANCE bytes once, at the deepest point: glibc's string
and math routines use a few hundred bytes; the allowance is generous.
"""
import argparse
import re
import sys
from collections import defaultdict

EXTERNAL_ALLOWANCE = 4096

# source file of the caller -> possible targets of the indirect calls made by its
# functions (inlining moves a call site between functions of the same file, never
# across files). The function pointers of the code: the ISO-TP send callback
# (t->send = the application's can_send) and the application's output callback
# (s_app.out = the POSIX port's out_fd).
# A "file:function" key (the function's name without a gcc clone suffix such as .isra.0) takes
# precedence over its file's key: fsw.c makes each kind of indirect call in one never-inlined
# wrapper (link_*, cmd_call), so that the call graph has no false cycle through them.
APP = "fsw/src/app/fsw.c"
INDIRECT = {
    "fsw/src/link/isotp.c": [APP + ":can_send"],
    APP: ["fsw/src/port/posix/main.c:out_fd"],
    APP + ":link_rx_byte": [APP + ":serial_rx_byte", APP + ":can_rx_byte"],
    APP + ":link_poll": [APP + ":serial_poll", APP + ":can_poll"],
    APP + ":link_send": [APP + ":serial_send", APP + ":can_send_pkt"],
    APP + ":link_room": [APP + ":serial_room", APP + ":can_room"],
    APP + ":link_busy": [APP + ":serial_busy", APP + ":can_busy"],
    APP + ":cmd_call": [APP + ":" + f for f in ("cmd_configure", "cmd_reset", "cmd_frame", "cmd_finish", "cmd_haa",
                                                "cmd_load_dem", "cmd_map_request", "cmd_status", "cmd_shutdown")],
}
# The signal handler (on_signal) can interrupt any function: its frame is
# added to the worst case.
SIGNAL_HANDLERS = ["fsw/src/port/posix/main.c:on_signal"]

FILE = re.compile(r'\\n([^\\:"]+\.c):\d+:\d+')
NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
SIZE = re.compile(r'\\n(\d+) bytes \(([^)]*)\)')


def parse(files):
    frames, quals, edges, known, files_of = {}, {}, defaultdict(set), set(), {}
    for path in files:
        with open(path) as f:
            for line in f:
                m = NODE.search(line)
                if m:
                    title, label = m.groups()
                    s = SIZE.search(label)
                    fm = FILE.search(label)
                    if fm:
                        files_of[title] = fm.group(1)
                    if s:
                        frames[title] = int(s.group(1))
                        quals[title] = s.group(2)
                        known.add(title)
                    continue
                m = EDGE.search(line)
                if m:
                    edges[m.group(1)].add(m.group(2))
    return frames, quals, edges, known, files_of


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=int, default=65536)
    ap.add_argument("--root", default="main")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    frames, quals, edges, known, files_of = parse(a.files)
    fail = False
    # resolve indirect calls
    for src in list(edges):
        if "__indirect_call" in edges[src]:
            edges[src].discard("__indirect_call")
            f = files_of.get(src)
            fn_key = "%s:%s" % (f, src.split(":")[-1].split(".")[0])
            if fn_key in INDIRECT:
                edges[src].update(INDIRECT[fn_key])
                continue
            if f not in INDIRECT:
                print("stack: FAIL unresolved indirect call in %s (%s): add its targets to INDIRECT" % (src, f))
                fail = True
                continue
            edges[src].update(INDIRECT[f])
    for fn, q in sorted(quals.items()):
        if "dynamic" in q and "bounded" not in q:
            print("stack: FAIL %s has an unbounded dynamic frame (%s)" % (fn, q))
            fail = True
    # cycles anywhere: iterative DFS with colours
    WHITE, GREY, BLACK = 0, 1, 2
    colour = defaultdict(int)
    cycles = []
    for start in sorted(known):
        if colour[start] != WHITE:
            continue
        stack = [(start, iter(sorted(edges.get(start, ()))))]
        path = [start]
        colour[start] = GREY
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                colour[node] = BLACK
                stack.pop()
                path.pop()
                continue
            if colour[nxt] == GREY:
                cycles.append(path[path.index(nxt):] + [nxt])
            elif colour[nxt] == WHITE:
                colour[nxt] = GREY
                stack.append((nxt, iter(sorted(edges.get(nxt, ())))))
                path.append(nxt)
    for c in cycles:
        print("stack: FAIL recursion: " + " -> ".join(c))
        fail = True
    if cycles:
        return 1
    # worst case from the root (graph is a DAG now): memoised longest path
    memo = {}

    def depth(fn):
        if fn in memo:
            return memo[fn]
        own = frames.get(fn, 0)
        best, best_path, ext = 0, [], fn not in known
        for callee in edges.get(fn, ()):
            d, p, e = depth(callee)
            if d > best or (d == best and e and not ext):
                best, best_path, ext = d, p, e
        memo[fn] = (own + best, [fn] + best_path, ext or fn not in known)
        return memo[fn]

    if a.root not in known:
        print("stack: FAIL root %s not in the call graph" % a.root)
        return 1
    d, p, ext = depth(a.root)
    sig = max((frames.get(h, 0) for h in SIGNAL_HANDLERS), default=0)
    total = d + EXTERNAL_ALLOWANCE + sig
    reach = set()
    todo = [a.root]
    while todo:
        n = todo.pop()
        if n in reach:
            continue
        reach.add(n)
        todo.extend(edges.get(n, ()))
    externals = sorted(n for n in reach if n not in known)
    print("stack: %d functions in the graph, %d reachable from %s, no recursion" % (len(known), len(reach & known), a.root))
    print("stack: worst-case path from %s (%d bytes of frames):" % (a.root, d))
    for fn in p:
        print("    %6s  %s" % (frames.get(fn, "ext"), fn))
    print("stack: external callees reachable (allowance %d bytes): %s" % (EXTERNAL_ALLOWANCE, " ".join(externals)))
    print("stack: worst case = %d (frames) + %d (external allowance) + %d (signal handler) = %d bytes; limit %d"
          % (d, EXTERNAL_ALLOWANCE, sig, total, a.limit))
    if total > a.limit:
        print("stack: FAIL worst case %d bytes exceeds %d" % (total, a.limit))
        fail = True
    big = sorted(((v, k) for k, v in frames.items()), reverse=True)[:8]
    print("stack: largest frames: " + ", ".join("%s %d" % (k, v) for v, k in big))
    return 1 if fail else 0


if __name__ == "__main__":
    sys.exit(main())
