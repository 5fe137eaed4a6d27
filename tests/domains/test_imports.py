"""``robosr.domains`` stays light: Fast Downward and pyarrow are imported only when used."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("torch", "transformers", "pyarrow", "datasets", "matplotlib", "unified_planning", "up_fast_downward")


def test_domains_import_no_heavy_dependency() -> None:
    code = ("import sys, json\n"
            "for m in ('robosr.domains', 'robosr.domains.pddl', 'robosr.domains.env', 'robosr.data.domain',"
            " 'robosr.data.sources.domain', 'robosr.agents.domain', 'robosr.prompts.domain',"
            " 'robosr.cli.domains'):\n    __import__(m)\n"
            f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == []
