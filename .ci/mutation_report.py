"""Score a mutmut run per module, against the accepted equivalent mutants (``make mutation``).

Reads what ``mutmut run`` left in ``mutants/`` (mutmut 3.8, pinned in the ``mutation`` extra), sets aside
the survivors that ``tests/mutation_equivalents.yaml`` lists as equivalent (the same change, with the
reason it changes nothing a user could see), and prints, per module, the mutants, the killed ones and the
score: killed / (mutants - equivalent), over the mutants run. Timeouts and crashes count as killed (the
tests stopped them); "no tests" counts as a survivor (nothing covers that line). Writes ``mutants/report.md`` with every
survivor's diff, and exits 1 when a module is below ``--target`` (0.9).

``--accept NAME... --reason TEXT`` appends those survivors (mutmut's names, as in the report) to the
equivalents file with the reason, keyed by their change, after the run; review the diff before committing.
"""

import argparse
import sys
from pathlib import Path

import yaml
from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code

KILLED = {"killed", "timeout", "segfault", "caught by type check"}
EQUIVALENTS = Path("tests/mutation_equivalents.yaml")


def change_of(diff: str) -> str:
    """A mutant's change, as its removed and added lines (stripped), independent of line numbers."""
    lines = [line for line in diff.splitlines() if line[:1] in "+-" and not line.startswith(("+++", "---"))]
    return "\n".join(line[0] + " " + line[1:].strip() for line in lines)


def load_equivalents(path: Path) -> dict[tuple[str, str], str]:
    """(module, change) -> reason."""
    if not path.is_file():
        return {}
    entries = yaml.safe_load(path.read_text()) or []
    return {(e["module"], e["change"].strip()): e["reason"] for e in entries}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", type=float, default=0.9, help="least score per module (default 0.9)")
    parser.add_argument("--accept", nargs="+", metavar="NAME", help="survivors to list as equivalent")
    parser.add_argument("--reason", help="why the --accept ones change nothing a user could see")
    parser.add_argument("--equivalents", type=Path, default=EQUIVALENTS, help=f"the list (default {EQUIVALENTS})")
    args = parser.parse_args(argv)
    from mutmut.configuration import config

    if args.accept:
        if not args.reason:
            parser.error("--accept needs --reason")
        return accept(args.accept, args.reason, config().only_mutate, args.equivalents)

    equivalents = load_equivalents(args.equivalents)
    used = set()
    rows, survivors, modules_run = [], [], set()
    for pattern in config().only_mutate:
        path = Path(pattern)
        data = SourceFileMutationData(path=path)
        data.load()
        counts = {"total": 0, "killed": 0, "equivalent": 0, "survived": 0, "not checked": 0}
        for name, code in data.exit_code_by_key.items():
            status = status_by_exit_code[code]
            counts["total"] += 1
            if status in KILLED:
                counts["killed"] += 1
                continue
            if status == "not checked":
                counts["not checked"] += 1
                continue
            diff = get_diff_for_mutant(name, path=path)
            key = (str(path), change_of(diff))
            if key in equivalents:
                counts["equivalent"] += 1
                used.add(key)
                continue
            counts["survived"] += 1
            survivors.append((str(path), name, status, diff))
        # Mutants not run yet (an interrupted run) are left out of the score and shown apart.
        live = counts["total"] - counts["equivalent"] - counts["not checked"]
        score = counts["killed"] / live if live else 1.0
        rows.append((str(path), counts, score))
        if counts["not checked"] < counts["total"]:
            modules_run.add(str(path))

    print(f"{'module':46} {'mutants':>7} {'killed':>7} {'equiv.':>7} {'survived':>8} {'not run':>7} {'score':>6}")
    for path, c, score in rows:
        flag = "" if score >= args.target else "  < target"
        print(
            f"{path:46} {c['total']:7d} {c['killed']:7d} {c['equivalent']:7d} {c['survived']:8d}"
            f" {c['not checked']:7d} {score:6.1%}{flag}"
        )
    # Listed equivalents of the modules run that no survivor matched: the code changed under them.
    stale = sorted(key for key in set(equivalents) - used if key[0] in modules_run)
    lines = ["# Surviving mutants", ""]
    for _, name, status, diff in survivors:
        lines += [f"## {name} ({status})", "", "```diff", diff, "```", ""]
    if stale:
        lines += ["# Equivalents listed that no survivor matched (code changed: review them)", ""]
        lines += [f"- {module}: `{change}`" for module, change in stale]
    Path("mutants").mkdir(exist_ok=True)
    Path("mutants/report.md").write_text("\n".join(lines) + "\n")
    print(f"{len(survivors)} survivors (diffs in mutants/report.md); {len(used)} equivalents matched", end="")
    print(f", {len(stale)} listed but not matched" if stale else "")
    low = [path for path, _, score in rows if score < args.target]
    if low:
        print(f"below {args.target:.0%}: {', '.join(low)}")
        return 1
    return 0


def accept(names: list[str], reason: str, modules: list[str], path: Path) -> int:
    """Appends the named survivors' changes to the equivalents file with the reason."""
    known = load_equivalents(path)
    entries = []
    for name in names:
        module = next((m for m in modules if name.startswith(m.removesuffix(".py").replace("/", ".") + ".")), None)
        if module is None:
            print(f"{name}: not a mutant of a module in [tool.mutmut] only_mutate", file=sys.stderr)
            return 2
        change = change_of(get_diff_for_mutant(name, path=Path(module)))
        if (module, change) not in known:
            known[(module, change)] = reason
            entries.append({"module": module, "change": change + "\n", "reason": reason})
    if entries:
        with path.open("a") as f:
            f.write(yaml.safe_dump(entries, sort_keys=False, allow_unicode=True, width=1000))
    print(f"{len(entries)} added to {path} ({len(names) - len(entries)} already listed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
