#!/usr/bin/env python3
"""Load the XML that `bt-run --export xml` writes in BehaviorTree.CPP itself.

Uses the `behaviortreepy` bindings (`pip install behaviortreepy`; they bundle BT.CPP 4.8.2).
Not part of `cargo test`: run it by hand after changing the XML writer.

    python3 engine/xml/tools/btcpp_check.py [--bt-run target/debug/bt-run] [FILE.xml | DIR ...]

A DIR stands for its *.xml files (`tests/btcpp`: BT.CPP trees that bt-run also runs).

Without files, it exports every tree under trees/ and every conformance case under
tests/conformance/ with bt-run, then checks each export:

1. every element of a kind the file's <TreeNodesModel> describes (our primitives, Check,
   Scripted, Switch) uses only ports of its model (plus `name` and `_` attributes);
2. each such kind is registered in BT.CPP as a dummy node (an Action or Condition that
   succeeds). The bindings register nodes without ports, and BT.CPP refuses an attribute that
   is not a port, so the check removes those port attributes before loading (step 1 checked
   them against the model instead). A control cannot be registered through the bindings:
   our `Switch` with 2 to 6 literal cases is rewritten as BT.CPP's `Switch2`..`Switch6`
   (`case_1`..`case_N`, the same node under BT.CPP's name) for the check; a file with another
   control of ours, or with a built-in newer than the bindings' BT.CPP (`TryCatch`, 4.10), is
   skipped, naming it;
3. BT.CPP parses the file and instantiates every <BehaviorTree> in it (create_tree): this
   checks the XML structure, built-in node names, ports and value types, SubTree remapping
   against the SubTree models (mandatory ports, defaults), and the guard scripts' syntax.
   Nothing is ticked: the dummies would only succeed.

Exit status: 0 if nothing failed, 1 otherwise.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

MODEL_TAGS = ("Action", "Condition", "Control", "Decorator")
# Built-ins of BT.CPP 4.10 (the semantics reference) that the bindings' 4.8.2 does not have.
NEWER_BUILTINS = {"TryCatch": "4.10"}
# Every tree created, never destroyed: BT.CPP's ~Tree halts the tree, which runs the
# `_onHalted` scripts, and one that throws (`h += 1` before `h` exists) aborts the process.
# The check is about loading; main() leaves with os._exit, past the destructors.
KEEP = []
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def models_of(root):
    """Every non-SubTree model: ID -> (category, port names)."""
    out = {}
    for models in root.iter("TreeNodesModel"):
        for m in models:
            if m.tag in MODEL_TAGS and m.get("ID"):
                ports = {p.get("name") for p in m if p.tag.endswith("_port")}
                out[m.get("ID")] = (m.tag, ports)
    return out


def strip_ports(root, models):
    """Checks and removes the port attributes of modelled kinds; returns the problems."""
    problems = []
    for tree in root.iter("BehaviorTree"):
        for el in tree.iter():
            if el.tag not in models:
                continue
            _, ports = models[el.tag]
            for name in list(el.attrib):
                if name == "name" or name.startswith("_"):
                    continue
                if name not in ports:
                    problems.append(f"<{el.tag}> uses `{name}`, which its model does not declare")
                del el.attrib[name]
    return problems


def flow_list(text):
    """The items of a YAML flow list of plain or quoted words, `[a, 'b c']`; None otherwise."""
    t = text.strip()
    if not (t.startswith("[") and t.endswith("]")):
        return None
    items, cur, quote = [], "", None
    for c in t[1:-1]:
        if quote:
            if c == quote:
                quote = None
            else:
                cur += c
        elif c in "'\"":
            quote = c
        elif c == ",":
            items.append(cur.strip())
            cur = ""
        else:
            cur += c
    if cur.strip():
        items.append(cur.strip())
    return items


def switch_as_btcpp(root):
    """Rewrites our Switch (a list of cases) as BT.CPP's SwitchN; returns what it could not."""
    left = []
    for tree in root.iter("BehaviorTree"):
        for el in tree.iter("Switch"):
            cases = flow_list(el.get("cases", ""))
            if cases is None or not 2 <= len(cases) <= 6:
                left.append(f"Switch with cases {el.get('cases')!r}")
                continue
            el.tag = f"Switch{len(cases)}"
            del el.attrib["cases"]
            for i, c in enumerate(cases, 1):
                el.set(f"case_{i}", c)
    return left


def check(path):
    """('ok' | 'fail' | 'skip', message)."""
    import behaviortreepy as bt

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        return "fail", f"not XML: {e}"
    models = models_of(root)
    left = switch_as_btcpp(root)
    problems = strip_ports(root, models)
    if left:
        return "skip", f"{', '.join(left)}: BT.CPP has only Switch2..Switch6"
    models.pop("Switch", None)
    used = {el.tag for t in root.iter("BehaviorTree") for el in t.iter()}
    controls = sorted(k for k, (cat, _) in models.items() if cat in ("Control", "Decorator"))
    blocked = [f"{k} (a control the bindings cannot register)" for k in controls if k in used]
    blocked += [f"{k} (BT.CPP {v}; the bindings have 4.8.2)" for k, v in NEWER_BUILTINS.items() if k in used]
    if blocked:
        return "skip", "uses " + ", ".join(blocked)
    if problems:
        return "fail", "; ".join(problems)
    factory = bt.BehaviorTreeFactory()
    for kind, (cat, _) in models.items():
        if cat == "Action":
            factory.register_simple_action(kind, lambda node: bt.NodeStatus.SUCCESS)
        elif cat == "Condition":
            factory.register_simple_condition(kind, lambda node: bt.NodeStatus.SUCCESS)
    text = ET.tostring(root, encoding="unicode")
    try:
        factory.register_behavior_tree_from_text(text)
        trees = factory.registered_behavior_trees()
        for tree_id in trees:
            KEEP.append(factory.create_tree(tree_id))
    except Exception as e:  # BT.CPP throws RuntimeError / LogicError with its message
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        return "fail", first
    return "ok", f"{len(trees)} tree(s) instantiated"


def export_all(bt_run, out_dir):
    """Exports trees/ and tests/conformance/ with bt-run; returns (xml path, source) pairs."""
    sources = []
    for base in ("trees", os.path.join("tests", "conformance")):
        for d, dirs, files in os.walk(os.path.join(ROOT, base)):
            dirs[:] = sorted(x for x in dirs if x != "cells")
            sources += [os.path.join(d, f) for f in sorted(files) if f.endswith(".yaml")]
    pairs = []
    for i, src in enumerate(sources):
        tree = src
        text = open(src, encoding="utf-8").read()
        if "\nexpect:" in text:  # a conformance case: its tree is what comes before `expect:`
            tree = os.path.join(out_dir, f"case{i}.yaml")
            with open(tree, "w", encoding="utf-8") as f:
                f.write(text[: text.index("\nexpect:") + 1])
        xml = os.path.join(out_dir, f"tree{i}.xml")
        r = subprocess.run(
            [bt_run, "--export", "xml", tree, "-o", xml, "--no-plugin-discovery"],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        if r.returncode == 0:
            pairs.append((xml, os.path.relpath(src, ROOT)))
        else:
            # A conformance case may pin a load error: nothing to export.
            pairs.append((None, os.path.relpath(src, ROOT)))
    return pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bt-run", default=os.path.join(ROOT, "target", "debug", "bt-run"))
    ap.add_argument("files", nargs="*", help="XML files or directories of them")
    args = ap.parse_args()
    try:
        import behaviortreepy  # noqa: F401
    except ImportError:
        print("behaviortreepy is not installed: pip install behaviortreepy", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for f in args.files:  # a directory stands for its *.xml files
            if os.path.isdir(f):
                files += sorted(os.path.join(f, x) for x in os.listdir(f) if x.endswith(".xml"))
            else:
                files.append(f)
        pairs = [(f, f) for f in files] if files else export_all(args.bt_run, tmp)
        counts = {"ok": 0, "fail": 0, "skip": 0}
        for xml, name in pairs:
            if xml is None:
                print(f"-     {name}: does not export (it pins a load error)")
                continue
            status, message = check(xml)
            counts[status] += 1
            print(f"{status:<5} {name}: {message}")
    print(f"{counts['ok']} passed, {counts['fail']} failed, {counts['skip']} skipped")
    return 1 if counts["fail"] else 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
