"""Run the reliability campaign (tests/fuzz at a large size) and tabulate its outcomes.

    python tools/campaign.py                 # 2,000 examples per campaign, table printed
    python tools/campaign.py --examples 500 --write benchmarks/README.md

Each fuzz test records its outcomes (exit codes, paths built or refused, invariants
held); the table lists the cases tried per campaign and their outcomes, and with
``--write`` replaces the table between the campaign markers of that file. The exit
status is pytest's: 0 when every case kept its invariant.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- campaign:begin -->", "<!-- campaign:end -->"


def table(counts: dict[str, dict[str, int]], examples: int, seconds: float, status: int) -> str:
    lines = [f"Campaign of {time.strftime('%Y-%m-%d')}: `python tools/campaign.py --examples {examples}` "
             f"({seconds:.0f} s, pytest exit status {status}).", "",
             "| campaign | cases | outcomes |", "|---|---:|---|"]
    for name in sorted(counts):
        outcomes = counts[name]
        cases = sum(outcomes.values())
        lines.append(f"| {name} | {cases:,} | " + ", ".join(f"{k}: {v:,}" for k, v in sorted(outcomes.items())) + " |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=int, default=2000, help="examples per campaign (default %(default)s)")
    ap.add_argument("--write", default=None, help="a Markdown file whose campaign table to replace")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "campaign.json"
        start = time.perf_counter()
        status = subprocess.call([sys.executable, "-m", "pytest", str(ROOT / "tests" / "fuzz"), "-q", "-p",
                                  "no:cacheprovider", f"--fuzz-examples={args.examples}"],
                                 cwd=ROOT, env={**os.environ, "SHAREWALK_CAMPAIGN_OUT": str(out)})
        seconds = time.perf_counter() - start
        counts = json.loads(out.read_text()) if out.exists() else {}
    text = table(counts, args.examples, seconds, status)
    sys.stdout.write(text)
    if args.write:
        target = Path(args.write)
        doc = target.read_text(encoding="utf-8")
        if BEGIN in doc and END in doc:
            head, rest = doc.split(BEGIN, 1)
            doc = head + BEGIN + "\n" + text + END + rest.split(END, 1)[1]
        else:
            doc = doc.rstrip("\n") + "\n\n## Reliability campaign\n\n" + BEGIN + "\n" + text + END + "\n"
        target.write_text(doc, encoding="utf-8")
    return status


if __name__ == "__main__":
    sys.exit(main())
